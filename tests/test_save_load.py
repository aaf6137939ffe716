"""Save/load completeness, replay-buffer persistence, resuming, determinism, and loading the wrong file."""

import json
import pathlib
import zipfile

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_hmfp
from sb3_hmfp import HMFP

TINY = dict(
    n_steps=32,
    batch_size=32,
    n_epochs=2,
    n_off_policy_updates=8,
    learning_starts=0,
    off_policy_batch_size=16,
    buffer_size=1000,
)


def trained(seed: int = 0, **kwargs) -> HMFP:
    model = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2, seed=seed), seed=seed, **dict(TINY, **kwargs))
    model.learn(256)
    return model


def assert_same_state(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], dict):
            assert_same_state(a[key], b[key])
        elif isinstance(a[key], th.Tensor):
            assert th.equal(a[key], b[key]), key
        else:
            assert a[key] == b[key], key


def test_round_trip_restores_networks_optimisers_and_hyperparameters(tmp_path):
    model = trained(n_critics=2, tau=0.02, target_policy_noise=0.1, critic_learning_rate=5e-4, mu_bound="tanh")
    model.save(tmp_path / "model")
    loaded = HMFP.load(tmp_path / "model", env=make_vec_env("Pendulum-v1", n_envs=2))
    assert_same_state(model.policy.state_dict(), loaded.policy.state_dict())
    for name in ["optimizer", "actor_optimizer"]:
        assert_same_state(getattr(model.policy, name).state_dict(), getattr(loaded.policy, name).state_dict())
    assert_same_state(model.policy.critic.optimizer.state_dict(), loaded.policy.critic.optimizer.state_dict())
    assert loaded.policy.critic_target is not loaded.policy.critic
    for name in [
        "tau",
        "n_critics",
        "target_policy_noise",
        "critic_learning_rate",
        "mu_bound",
        "n_off_policy_updates",
        "off_policy_batch_size",
        "buffer_size",
        "_n_critic_updates",
        "num_timesteps",
    ]:
        assert getattr(loaded, name) == getattr(model, name), name
    assert len(loaded.policy.critic.q_networks) == 2


def test_loaded_model_predicts_exactly_what_the_saved_one_did(tmp_path):
    model = trained()
    observations = np.random.default_rng(0).uniform(-1, 1, size=(20, 3)).astype(np.float32)
    expected, _ = model.predict(observations, deterministic=True)
    model.save(tmp_path / "model")
    loaded = HMFP.load(tmp_path / "model")
    actual, _ = loaded.predict(observations, deterministic=True)
    np.testing.assert_array_equal(actual, expected)


def test_replay_buffer_saves_apart_and_loads_back(tmp_path):
    model = trained()
    model.save_replay_buffer(tmp_path / "buffer")
    fresh = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2), **TINY)
    assert fresh.replay_buffer.size() == 0
    fresh.load_replay_buffer(tmp_path / "buffer")
    assert fresh.replay_buffer.size() == model.replay_buffer.size() == 128
    np.testing.assert_array_equal(fresh.replay_buffer.observations, model.replay_buffer.observations)
    np.testing.assert_array_equal(fresh.replay_buffer.timeouts, model.replay_buffer.timeouts)


def test_resume_continues_counters_and_training(tmp_path):
    model = trained()
    model.save(tmp_path / "model")
    model.save_replay_buffer(tmp_path / "buffer")
    loaded = HMFP.load(tmp_path / "model", env=make_vec_env("Pendulum-v1", n_envs=2))
    loaded.load_replay_buffer(tmp_path / "buffer")
    loaded.learn(128, reset_num_timesteps=False)
    assert loaded.num_timesteps == 256 + 128
    assert loaded._n_critic_updates == model._n_critic_updates + 2 * TINY["n_off_policy_updates"]
    assert loaded.replay_buffer.size() == 128 + 64


def test_same_seed_same_run_twice():
    first, second = trained(seed=3), trained(seed=3)
    assert_same_state(first.policy.state_dict(), second.policy.state_dict())
    np.testing.assert_array_equal(first.replay_buffer.actions, second.replay_buffer.actions)
    other = trained(seed=4)
    assert not th.equal(first.policy.action_net.weight, other.policy.action_net.weight)


def test_loading_a_ppo_model_says_it_is_not_hmfp(tmp_path):
    PPO("MlpPolicy", "Pendulum-v1", n_steps=64).save(tmp_path / "ppo")
    with pytest.raises(ValueError, match="is not an HMFP model.*ActorCriticPolicy"):
        HMFP.load(tmp_path / "ppo")


def test_loading_a_file_that_is_no_model_fails_clearly(tmp_path):
    path = tmp_path / "notes.zip"
    path.write_text("not a model")
    with pytest.raises(ValueError, match="zip"):
        HMFP.load(path)


def test_renamed_parameters_still_work_for_one_release_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning) as warned:
        model = HMFP(
            "MlpPolicy",
            "Pendulum-v1",
            n_steps=64,
            off_policy_actor_weight=0.5,
            off_policy_kl_coef=2.0,
            off_policy_target_kl=0.03,
        )
    assert sorted(str(w.message).split(" is renamed ")[0] for w in warned) == [
        "HMFP: off_policy_actor_weight",
        "HMFP: off_policy_kl_coef",
        "HMFP: off_policy_target_kl",
    ]
    assert (model.dpg_weight, model.dpg_kl_coef, model.dpg_target_kl) == (0.5, 2.0, 0.03)
    with pytest.raises(TypeError, match="unexpected keyword argument 'off_policy_kl_coeff'"):
        HMFP("MlpPolicy", "Pendulum-v1", off_policy_kl_coeff=2.0)


def test_models_saved_before_the_renames_load_with_their_values(tmp_path):
    # The shipped walker was saved before the renames: its trust region's adapted coefficient and its critic-update
    # counter are stored under their earlier names.
    shipped = pathlib.Path(sb3_hmfp.__file__).parent / "data" / "walker" / "hmfp_walker.zip"
    with zipfile.ZipFile(shipped) as archive:
        data = json.loads(archive.read("data"))
    assert "off_policy_kl_coef" in data and "_n_off_policy_updates" in data
    model = HMFP.load(shipped)
    assert model.dpg_kl_coef == data["off_policy_kl_coef"] > 0
    assert model.dpg_target_kl == data["off_policy_target_kl"]
    assert model._n_critic_updates == data["_n_off_policy_updates"] > 0
    assert not hasattr(model, "off_policy_kl_coef") and not hasattr(model, "_n_off_policy_updates")
    model.save(tmp_path / "resaved.zip")  # saved again, under the current names only
    with zipfile.ZipFile(tmp_path / "resaved.zip") as archive:
        resaved = json.loads(archive.read("data"))
    assert resaved["dpg_kl_coef"] == data["off_policy_kl_coef"] and "off_policy_kl_coef" not in resaved
