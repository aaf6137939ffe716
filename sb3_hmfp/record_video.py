"""
rl-zoo's ``record_video`` with HMFP registered, headless (Box2D and classic-control envs render to
``rgb_array``): ``python -m sb3_hmfp.record_video --algo hmfp --env BipedalWalker-v3 -f logs -n 1000``.
"""

import os
import runpy
import sys

from sb3_hmfp.checks import require_zoo


def main(argv: list[str] | None = None) -> None:
    require_zoo("python -m sb3_hmfp.record_video")
    from sb3_hmfp.zoo.cli import command_line, prepare_enjoy_args

    argv = command_line(prepare_enjoy_args, argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # no display needed
    sys.argv = ["sb3_hmfp.record_video", *argv]
    runpy.run_module("rl_zoo3.record_video", run_name="__main__")


if __name__ == "__main__":
    main()
