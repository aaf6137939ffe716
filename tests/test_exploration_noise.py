"""benchmarks/exploration_noise.py measures the std of a saved model's action distribution along its trajectory."""

import math
import pathlib

import numpy as np
import pytest
from benchmark_scripts import load_benchmark_script

from sb3_hmfp.pretrained import AGENT_DIR


def _script():
    return load_benchmark_script("exploration_noise")


def test_a_gaussian_policys_noise_is_its_log_std_at_every_state():
    from sb3_hmfp import HMFP

    result = _script().main(["--steps", "20"])
    log_std = HMFP.load(AGENT_DIR / "hmfp_walker.zip", device="cpu").policy.log_std.detach().numpy()
    assert not result["use_sde"]
    assert result["median_std_per_action"] == pytest.approx(np.exp(log_std).tolist(), rel=1e-5)


def _save_gsde_model(path: pathlib.Path, log_std_shift: float):
    import torch as th
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from sb3_hmfp import HMFP

    env = VecNormalize(make_vec_env("BipedalWalker-v3", n_envs=1, seed=0), norm_reward=False)
    model = HMFP("MlpPolicy", env, n_steps=64, use_sde=True, policy_kwargs=dict(log_std_init=-2.0), seed=0)
    with th.no_grad():
        model.policy.log_std.add_(log_std_shift)
    model.save(path / "model.zip")
    env.save(str(path / "stats.pkl"))
    return ["--model", str(path / "model.zip"), "--stats", str(path / "stats.pkl"), "--steps", "30"]


def test_gsde_noise_varies_with_the_state_and_scales_with_exp_log_std(tmp_path):
    script = _script()
    (tmp_path / "a").mkdir(), (tmp_path / "b").mkdir()
    base = script.main(_save_gsde_model(tmp_path / "a", 0.0) + ["--output", str(tmp_path / "noise.json")])
    doubled = script.main(_save_gsde_model(tmp_path / "b", math.log(2.0)))
    assert base["use_sde"]
    low, high = base["std_percentiles_5_95"]
    assert low < high  # a function of the state's latent features, not one number
    assert doubled["median_std"] == pytest.approx(2 * base["median_std"], rel=1e-4)
    assert (tmp_path / "noise.json").is_file()


def test_a_model_without_its_statistics_is_refused(capsys):
    with pytest.raises(SystemExit):
        _script().main(["--model", str(AGENT_DIR / "hmfp_walker.zip")])
    assert "--model and --stats go together" in capsys.readouterr().err
