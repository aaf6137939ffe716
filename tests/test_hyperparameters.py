"""The hyperparameter checks: an impossible value, or an env HMFP cannot learn, refused at construction with one line."""

import gymnasium as gym
import numpy as np
import pytest
from envs import CounterEnv
from gymnasium import spaces

from sb3_hmfp import HMFP


class SpaceEnv(CounterEnv):
    def __init__(self, action_space: spaces.Space):
        super().__init__()
        self.action_space = action_space


@pytest.mark.parametrize(
    "action_space", [spaces.Discrete(3), spaces.MultiDiscrete([2, 3]), spaces.MultiBinary(4)], ids=lambda s: type(s).__name__
)
def test_non_box_action_space_is_refused_at_construction(action_space):
    with pytest.raises(ValueError, match=rf"needs a continuous Box action space.*{type(action_space).__name__}"):
        HMFP("MlpPolicy", SpaceEnv(action_space))


def test_discrete_env_id_is_refused():
    with pytest.raises(ValueError, match=r"Box action space.*Discrete\(2\)"):
        HMFP("MlpPolicy", "CartPole-v1")


BAD = [
    ("n_off_policy_updates", -1),
    ("learning_starts", -5),
    ("off_policy_batch_size", 0),
    ("off_policy_batch_size", 2_000_000),
    ("batch_size", 0),
    ("batch_size", 1),
    ("n_steps", 0),
    ("n_epochs", 0),
    ("buffer_size", 0),
    ("tau", 1.5),
    ("tau", -0.1),
    ("gamma", 1.01),
    ("off_policy_gamma", 1.5),
    ("off_policy_gamma", -0.02),
    ("off_policy_n_steps", 0),
    ("off_policy_n_steps", 2.5),
    ("averaged_policy_tau", 0.0),
    ("averaged_policy_tau", 1.5),
    ("gae_lambda", -0.5),
    ("clip_range", 0.0),
    ("clip_range", -0.2),
    ("clip_range_vf", 0.0),
    ("learning_rate", 0.0),
    ("critic_learning_rate", -1e-3),
    ("actor_learning_rate", 0.0),
    ("n_critics", 0),
    ("top_quantiles_to_drop_per_net", -1),
    ("policy_delay", 0),
    ("target_policy_noise", -0.1),
    ("target_noise_clip", -1.0),
    ("dpg_weight", -1.0),
    ("ent_coef", -0.01),
    ("vf_coef", -1.0),
    ("max_grad_norm", 0.0),
    ("off_policy_max_grad_norm", -1.0),
    ("target_kl", 0.0),
    ("mu_bound", "sigmoid"),
    ("n_steps", 2.5),
]


@pytest.mark.parametrize("name, value", BAD, ids=[f"{n}={v}" for n, v in BAD])
def test_impossible_hyperparameter_names_itself_and_its_value(name, value):
    with pytest.raises(ValueError, match=rf"{name} must be .*got {name}={value!r}".replace("(", r"\(").replace(")", r"\)")):
        HMFP("MlpPolicy", "Pendulum-v1", **{name: value})


def test_n_critics_given_twice_differently():
    with pytest.raises(ValueError, match="n_critics is given twice"):
        HMFP("MlpPolicy", "Pendulum-v1", n_critics=2, policy_kwargs=dict(n_critics=1))
    with pytest.raises(ValueError, match="n_critics is given twice"):
        HMFP("MlpPolicy", "Pendulum-v1", n_critics=1, policy_kwargs=dict(n_critics=2))
    # Given once, in policy_kwargs as SB3's TD3 and sb3-contrib's TQC take it: that is the number of Q-networks.
    model = HMFP("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(n_critics=2))
    assert model.n_critics == 2 and len(model.policy.critic.q_networks) == 2
    assert HMFP("MlpPolicy", "Pendulum-v1").n_critics == 1
    with pytest.raises(ValueError, match="n_critics must be an integer >= 1, got n_critics=0"):
        HMFP("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(n_critics=0))


@pytest.mark.parametrize("n_quantiles", [0, 2.5, True])
def test_impossible_n_quantiles_is_refused(n_quantiles):
    with pytest.raises(ValueError, match=rf"n_quantiles must be None .*got {n_quantiles!r}"):
        HMFP("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(n_quantiles=n_quantiles))


def test_dropping_every_quantile_is_refused():
    with pytest.raises(
        ValueError, match="top_quantiles_to_drop_per_net=5 would drop every one of each network's n_quantiles=5"
    ):
        HMFP("MlpPolicy", "Pendulum-v1", top_quantiles_to_drop_per_net=5, policy_kwargs=dict(n_quantiles=5))


def test_schedules_are_accepted():
    model = HMFP(
        "MlpPolicy",
        "Pendulum-v1",
        learning_rate=lambda p: 1e-3 * p,
        critic_learning_rate=lambda p: 2e-3 * p,
        clip_range=lambda p: 0.2 * p,
        n_steps=64,
        batch_size=32,
        n_off_policy_updates=1,
        learning_starts=0,
    )
    model.learn(128)
    assert model.policy.critic.optimizer.param_groups[0]["lr"] == pytest.approx(2e-3 * model._current_progress_remaining)
    assert np.isfinite(model.logger.name_to_value["train/critic_loss"])
    gym.make("Pendulum-v1").close()


@pytest.mark.parametrize("name, value", [("learning_rate", "0.001"), ("gamma", "0.99"), ("ent_coef", None), ("tau", True)])
def test_a_number_given_as_something_else_is_refused_by_name(name, value):
    with pytest.raises(ValueError, match=rf"HMFP: {name} must be a number.*got {name}={value!r}"):
        HMFP("MlpPolicy", "Pendulum-v1", **{name: value})


def test_a_replay_buffer_larger_than_the_memory_available_is_refused(monkeypatch):
    from sb3_hmfp.hmfp import replay

    monkeypatch.setattr(replay, "available_memory", lambda: 24 * 10**9)  # the 2-core machine's 24 GB
    with pytest.raises(ValueError, match=r"buffer_size=1000000000 needs 40.0 GB .* 24.0 GB available: give a smaller"):
        HMFP("MlpPolicy", "Pendulum-v1", buffer_size=10**9)
    # Pendulum's transition is 40 bytes (s and s' of 3 float32, 1 action, reward, done, timeout): 1M of them fit.
    assert (
        replay.replay_buffer_nbytes(10**6, gym.make("Pendulum-v1").observation_space, gym.make("Pendulum-v1").action_space)
        == 40 * 10**6
    )
    HMFP("MlpPolicy", "Pendulum-v1", buffer_size=10**6)
