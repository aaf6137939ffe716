"""The trained walker shipped with the package loads with no training, walks, and can be drawn headless."""

import numpy as np

from sb3_hmfp.pretrained import AGENT_DIR, evaluate, main, record_frames


def test_shipped_agent_is_small_and_complete():
    files = {path.name: path.stat().st_size for path in AGENT_DIR.iterdir()}
    assert {"hmfp_walker.zip", "vecnormalize.pkl"} <= files.keys()
    assert sum(files.values()) < 5 * 2**20  # a few MB at most


def test_shipped_agent_walks():
    mean, _ = evaluate(episodes=1, seed=0)
    assert mean > 200  # a walker that falls scores about -100


def test_frames_render_headless(tmp_path):
    frames = record_frames(max_steps=12, every=6)
    assert len(frames) == 2 and frames[0].shape == (400, 600, 3) and frames[0].dtype == np.uint8
    main(["--episodes", "0", "--frames", str(tmp_path / "strip.png")])
    assert (tmp_path / "strip.png").stat().st_size > 1000
