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
    seen_updates, seen_target_kls, seen_layer_norm, seen_averages, seen_q_gammas = set(), set(), set(), set(), set()
    seen_critics = set()
    for _ in range(40):
        trial = study.ask()
        params = sample_hmfp_params(trial, n_actions=1, n_envs=n_envs, additional_args={})
        assert params["batch_size"] <= params["n_steps"] * n_envs
        model = HMFP("MlpPolicy", env, **params)  # raises on any impossible hyperparameter
        assert convert_hmfp_params(trial.params) == params  # what rl-zoo's --trial-id rebuilds
        seen_updates.add(params["n_off_policy_updates"])
        seen_target_kls.add(params.get("dpg_target_kl"))
        seen_layer_norm.add(params["policy_kwargs"].get("critic_layer_norm", False))
        seen_averages.add(params.get("averaged_policy_tau"))
        seen_q_gammas.add(params["off_policy_gamma"])
        seen_critics.add((model.policy.n_quantiles, params.get("top_quantiles_to_drop_per_net")))
        assert ("dpg_kl_coef" in params) == (params.get("dpg_target_kl") is not None)
        study.tell(trial, 0.0)
    assert 0 in seen_updates and len(seen_updates) > 2  # plain PPO is part of the space
    assert seen_target_kls == {None, 0.01, 0.02, 0.05} and seen_layer_norm == {False, True}
    assert seen_averages == {None, 0.05, 0.1, 0.2} and seen_q_gammas == {None, 0.98}
    assert seen_critics == {(None, None), (25, 0), (25, 2), (25, 5)}  # the drop is sampled for quantile critics only


def test_trials_of_a_space_without_the_trust_region_convert_as_before():
    """A study made before the space had the trust region and LayerNorm critics keeps its trials' meaning."""
    old = {
        "n_steps_pow": 8, "batch_size_pow": 6, "n_epochs": 5, "one_minus_gamma": 0.01, "one_minus_gae_lambda": 0.05,
        "clip_range": 0.2, "ent_coef": 1e-8, "learning_rate": 3e-4, "actor_learning_rate": 1e-4,
        "critic_learning_rate": 1e-3, "net_arch": "medium", "activation_fn": "tanh", "n_off_policy_updates": 256,
        "off_policy_batch_size_pow": 8, "tau": 0.005, "learning_starts": 1000, "n_critics": 2, "policy_delay": 2,
        "target_policy_noise": 0.2, "dpg_weight": 1.0,
    }  # fmt: skip
    params = convert_hmfp_params(old)
    assert "dpg_kl_coef" not in params and "critic_layer_norm" not in params["policy_kwargs"]
    assert "averaged_policy_tau" not in params and "off_policy_gamma" not in params
    assert "n_quantiles" not in params["policy_kwargs"] and "top_quantiles_to_drop_per_net" not in params
    quantiles = convert_hmfp_params(dict(old, n_quantiles=25, top_quantiles_to_drop_per_net=2))
    assert quantiles["policy_kwargs"]["n_quantiles"] == 25 and quantiles["top_quantiles_to_drop_per_net"] == 2
    assert "n_quantiles" not in convert_hmfp_params(dict(old, n_quantiles=0))["policy_kwargs"]
    assert convert_hmfp_params(dict(old, averaged_policy_tau=0.1))["averaged_policy_tau"] == 0.1
    assert "averaged_policy_tau" not in convert_hmfp_params(dict(old, averaged_policy_tau=0.0))
    trust_region = convert_hmfp_params(dict(old, dpg_target_kl=0.02, critic_layer_norm=True))
    assert trust_region["dpg_kl_coef"] == 10.0 and trust_region["dpg_target_kl"] == 0.02
    assert trust_region["policy_kwargs"]["critic_layer_norm"] is True


def test_registration_puts_hmfp_in_rl_zoo_tables():
    from rl_zoo3 import ALGOS
    from rl_zoo3.exp_manager import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    from sb3_hmfp.zoo import register

    register()
    assert ALGOS["hmfp"] is HMFP
    assert HYPERPARAMS_SAMPLER["hmfp"] is sample_hmfp_params and HYPERPARAMS_CONVERTER["hmfp"] is convert_hmfp_params
