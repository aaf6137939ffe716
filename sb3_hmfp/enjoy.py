"""
rl-zoo's ``enjoy`` command with HMFP registered: ``python -m sb3_hmfp.enjoy --algo hmfp --env Pendulum-v1 -f logs``.

Every ``rl_zoo3.enjoy`` flag works; ``--no-render`` prints each episode's return and, at the end, the
mean return over the episodes finished within ``-n`` steps.
"""

import sys

from sb3_hmfp.checks import require_zoo


def main(argv: list[str] | None = None) -> None:
    require_zoo("python -m sb3_hmfp.enjoy")
    from sb3_hmfp.zoo.cli import command_line, prepare_enjoy_args

    argv = command_line(prepare_enjoy_args, argv)
    from rl_zoo3.enjoy import enjoy

    sys.argv = ["sb3_hmfp.enjoy", *argv]
    enjoy()


if __name__ == "__main__":
    main()
