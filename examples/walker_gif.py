"""
Draw the trained BipedalWalker-v3 agent shipped with the package: a GIF of it walking, headless.

    python examples/walker_gif.py

``sb3_hmfp.pretrained`` loads the shipped HMFP model with its frozen ``VecNormalize`` statistics
(``load_agent``), renders a deterministic episode to ``rgb_array`` frames (``record_frames``, no display
needed) and writes them as an animated GIF with Pillow (``save_gif``). The same from the command line:
``python -m sb3_hmfp.pretrained --episodes 0 --gif walker.gif``; an mp4 of a model trained with the rl-zoo
commands: ``python -m sb3_hmfp.record_video --algo hmfp --env BipedalWalker-v3 -f logs -n 1600``.
Knobs: ``HMFP_EXAMPLE_FRAMES`` (default 100 frames, one every 6 env steps: 600 steps of the episode);
the GIF goes to ``$HMFP_EXAMPLE_OUTPUT/walker.gif`` (default folder ``runs/examples``).
"""

import os
import pathlib

from sb3_hmfp.pretrained import record_frames, save_gif

FRAMES = int(os.environ.get("HMFP_EXAMPLE_FRAMES", 100))
EVERY = 6  # env steps between two frames (BipedalWalker runs at 50 steps per second)
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples"))


def main() -> None:
    frames = record_frames(max_steps=FRAMES * EVERY, every=EVERY, seed=0)
    print(f"Rendered {len(frames)} frames of {frames[0].shape[1]}x{frames[0].shape[0]} pixels")
    OUTPUT.mkdir(parents=True, exist_ok=True)
    save_gif(frames, OUTPUT / "walker.gif", scale=0.5)
    print(f"Wrote {OUTPUT / 'walker.gif'}")


if __name__ == "__main__":
    main()
