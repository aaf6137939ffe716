"""The HMFP search space: every sampled config is valid, and rl-zoo's converter rebuilds it from a stored trial."""

import optuna
import pytest
from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP
from sb3_hmfp.zoo.sampler import convert_hmfp_params, sample_hmfp_params


@pytest.mark.parametrize("n_envs", [1, 4])
def test_every_sampled_config_is_valid(n_envs):
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=n_envs))
    env = make_vec_env("Pendulum-v1", n_envs=n_envs)
    seen_updates = set()
    for _ in range(40):
        trial = study.ask()
        params = sample_hmfp_params(trial, n_actions=1, n_envs=n_envs, additional_args={})
        assert params["batch_size"] <= params["n_steps"] * n_envs
        HMFP("MlpPolicy", env, **params)  # raises on any impossible hyperparameter
        assert convert_hmfp_params(trial.params) == params  # what rl-zoo's --trial-id rebuilds
        seen_updates.add(params["n_off_policy_updates"])
        study.tell(trial, 0.0)
    assert 0 in seen_updates and len(seen_updates) > 2  # plain PPO is part of the space


def test_registration_puts_hmfp_in_rl_zoo_tables():
    from rl_zoo3 import ALGOS
    from rl_zoo3.exp_manager import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    from sb3_hmfp.zoo import register

    register()
    assert ALGOS["hmfp"] is HMFP
    assert HYPERPARAMS_SAMPLER["hmfp"] is sample_hmfp_params and HYPERPARAMS_CONVERTER["hmfp"] is convert_hmfp_params
