"""The trained walker shipped with the package loads with no training, walks, and can be drawn headless."""

import numpy as np
import pytest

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


def _evaluate_model_script():
    from benchmark_scripts import load_benchmark_script

    return load_benchmark_script("evaluate_model")


def test_evaluate_model_loads_the_model_and_statistics_it_is_given(tmp_path):
    import json
    import shutil

    import pytest

    script = _evaluate_model_script()
    model, stats = tmp_path / "model.zip", tmp_path / "stats.pkl"
    shutil.copy(AGENT_DIR / "hmfp_walker.zip", model)
    shutil.copy(AGENT_DIR / "vecnormalize.pkl", stats)
    given = script.main(
        [
            "--model",
            str(model),
            "--stats",
            str(stats),
            "--episodes",
            "1",
            "--seed",
            "0",
            "--output",
            str(tmp_path / "eval.json"),
        ]
    )
    assert given["mean_return"] == pytest.approx(evaluate(episodes=1, seed=0)[0])
    assert json.loads((tmp_path / "eval.json").read_text())["returns"] == given["returns"]
    # an untrained model, with its own statistics, is the one evaluated: it does not walk
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from sb3_hmfp import HMFP

    env = VecNormalize(make_vec_env("BipedalWalker-v3", n_envs=1, seed=0), norm_reward=False)
    HMFP("MlpPolicy", env, n_steps=64, seed=0).save(tmp_path / "untrained.zip")
    env.save(str(tmp_path / "untrained.pkl"))
    untrained = script.main(
        [
            "--model",
            str(tmp_path / "untrained.zip"),
            "--stats",
            str(tmp_path / "untrained.pkl"),
            "--episodes",
            "1",
            "--seed",
            "0",
        ]
    )
    assert untrained["mean_return"] < 100 < given["mean_return"]
    with pytest.raises(SystemExit):  # a model without its statistics would be evaluated on unnormalised input
        script.main(["--model", str(model), "--episodes", "1"])
    with pytest.raises(SystemExit):
        script.main(["--model", str(tmp_path / "missing.zip"), "--stats", str(stats), "--episodes", "1"])


@pytest.mark.parametrize(
    "args, message",
    [
        (["--episodes", "-3"], "error: --episodes must be 0 or more, got -3"),
        (["--episodes", "0"], "error: nothing to do: --episodes 0 evaluates nothing, and neither --frames nor --gif is given"),
        (["--episodes", "0", "--gif", "/no/such/folder/walker.gif"], "error: --gif /no/such/folder/walker.gif: the folder"),
    ],
)
def test_bad_input_is_refused_before_any_episode_runs(args, message, monkeypatch):
    from sb3_hmfp import pretrained

    def no_episode(*args, **kwargs):
        raise AssertionError("an episode ran before the input was checked")

    monkeypatch.setattr(pretrained, "evaluate", no_episode)
    monkeypatch.setattr(pretrained, "record_frames", no_episode)
    with pytest.raises(SystemExit) as stopped:
        pretrained.main(args)
    assert str(stopped.value).startswith(message)
