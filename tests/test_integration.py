"""HMFP inside the SB3 machinery: VecEnvs, normalisation, observation types, callbacks, logging."""

import os

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch as th
from envs import DictObsWrapper
from stable_baselines3.common.callbacks import (
    CheckpointCallback,
    EvalCallback,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import FakeImageEnv
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

from sb3_hmfp import HMFP

TINY = dict(
    n_steps=32, batch_size=32, n_epochs=1, n_off_policy_updates=4, learning_starts=0, off_policy_batch_size=16, buffer_size=500
)

PPO_KEYS = [
    "train/approx_kl",
    "train/clip_fraction",
    "train/clip_range",
    "train/entropy_loss",
    "train/explained_variance",
    "train/learning_rate",
    "train/loss",
    "train/n_updates",
    "train/policy_gradient_loss",
    "train/value_loss",
    "train/std",
]
HMFP_KEYS = [
    "train/critic_loss",
    "train/actor_q",
    "train/dpg_actor_loss",
    "train/n_critic_updates",
    "train/replay_buffer_size",
    "train/critic_learning_rate",
    "train/actor_learning_rate",
]


def pendulum_dict_env():
    return Monitor(DictObsWrapper(gym.make("Pendulum-v1")))


@pytest.mark.parametrize(
    "make_env, policy",
    [
        (lambda: "Pendulum-v1", "MlpPolicy"),
        (lambda: make_vec_env("Pendulum-v1", n_envs=3, vec_env_cls=DummyVecEnv), "MlpPolicy"),
        (lambda: make_vec_env("Pendulum-v1", n_envs=2, vec_env_cls=SubprocVecEnv), "MlpPolicy"),
        (lambda: VecNormalize(make_vec_env("Pendulum-v1", n_envs=2)), "MlpPolicy"),
        (lambda: DummyVecEnv([pendulum_dict_env, pendulum_dict_env]), "MultiInputPolicy"),
        (lambda: VecNormalize(DummyVecEnv([pendulum_dict_env]), norm_obs_keys=["state"]), "MultiInputPolicy"),
        (lambda: FakeImageEnv(action_dim=2, screen_height=36, screen_width=36, n_channels=1, discrete=False), "CnnPolicy"),
    ],
    ids=["env-id", "dummy-3", "subproc-2", "vecnormalize", "dict", "dict-vecnormalize", "image"],
)
def test_learns_on_every_env_kind(make_env, policy):
    env = make_env()
    model = HMFP(policy, env, seed=0, **TINY)
    model.learn(3 * TINY["n_steps"] * model.n_envs)
    assert model.num_timesteps == 3 * TINY["n_steps"] * model.n_envs
    assert model._n_critic_updates == 3 * TINY["n_off_policy_updates"]
    assert model.replay_buffer.size() * model.n_envs == model.num_timesteps
    model.env.close()


def test_logs_every_ppo_key_and_the_off_policy_keys(tmp_path):
    model = HMFP("MlpPolicy", "Pendulum-v1", seed=0, **TINY)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(4 * TINY["n_steps"])
    progress = pd.read_csv(tmp_path / "progress.csv")
    missing = [key for key in PPO_KEYS + HMFP_KEYS if key not in progress.columns]
    assert not missing
    assert progress["train/n_critic_updates"].dropna().iloc[-1] == 3 * TINY["n_off_policy_updates"]


def test_tensorboard_log_holds_the_off_policy_scalars(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = HMFP("MlpPolicy", "Pendulum-v1", seed=0, tensorboard_log=str(tmp_path), **TINY)
    model.learn(4 * TINY["n_steps"])
    run_dir = tmp_path / "HMFP_1"
    assert run_dir.is_dir()
    events = EventAccumulator(str(run_dir))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"train/critic_loss", "train/actor_q", "train/value_loss"} <= tags


def test_eval_checkpoint_and_progress_bar(tmp_path):
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=1)
    callbacks = [
        EvalCallback(eval_env, eval_freq=64, n_eval_episodes=1, log_path=str(tmp_path / "eval")),
        CheckpointCallback(save_freq=64, save_path=str(tmp_path / "ckpt"), save_replay_buffer=True),
    ]
    model = HMFP("MlpPolicy", "Pendulum-v1", seed=0, **TINY)
    model.learn(128, callback=callbacks, progress_bar=True)
    assert (tmp_path / "eval" / "evaluations.npz").exists()
    saved = sorted(os.listdir(tmp_path / "ckpt"))
    assert "rl_model_128_steps.zip" in saved and "rl_model_replay_buffer_128_steps.pkl" in saved
    HMFP.load(tmp_path / "ckpt" / "rl_model_128_steps.zip")


def test_stop_training_on_reward_threshold():
    stop = StopTrainingOnRewardThreshold(reward_threshold=-1e9, verbose=0)  # any return meets it
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=1)
    callback = EvalCallback(eval_env, callback_on_new_best=stop, eval_freq=64, n_eval_episodes=1)
    model = HMFP("MlpPolicy", "Pendulum-v1", seed=0, **TINY)
    model.learn(10_000, callback=callback)
    assert model.num_timesteps == 64
    # The step that stopped training was stored all the same.
    assert model.replay_buffer.size() == 64


def test_function_callback_is_still_called():
    calls = []

    def on_step(_locals, _globals):
        calls.append(1)
        return True

    model = HMFP("MlpPolicy", "Pendulum-v1", seed=0, **TINY)
    model.learn(64, callback=on_step)
    assert len(calls) == 64 and model.replay_buffer.size() == 64


@pytest.mark.parametrize("squash_output", [False, True])
def test_gsde_exploration_with_and_without_squashing(squash_output):
    model = HMFP(
        "MlpPolicy",
        "Pendulum-v1",
        use_sde=True,
        sde_sample_freq=4,
        policy_kwargs=dict(squash_output=squash_output),
        seed=0,
        **TINY,
    )
    model.learn(3 * TINY["n_steps"])
    actions = model.replay_buffer.actions[: model.replay_buffer.size()]
    assert abs(actions).max() <= 1.0  # stored in the [-1, 1] critic scale either way
    assert model._n_critic_updates == 3 * TINY["n_off_policy_updates"]
    with th.no_grad():
        mu = model.policy.critic_action(model.policy.obs_to_tensor(model.env.reset())[0])
    assert abs(mu).max() <= 1.0


def test_mujoco_env_trains_saves_loads_and_predicts(tmp_path):
    """The MuJoCo suite (``pip install "sb3-hmfp[mujoco]"``): HalfCheetah-v5 through learn, save, load and predict."""
    pytest.importorskip("mujoco", reason='the mujoco extra: pip install "sb3-hmfp[mujoco]"')
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env("HalfCheetah-v5", n_envs=2, seed=0)
    model = HMFP("MlpPolicy", env, seed=0, n_critics=2, policy_delay=2, target_policy_noise=0.2, **TINY)
    model.learn(3 * TINY["n_steps"] * 2)
    assert model._n_critic_updates > 0 and model.replay_buffer.size() > 0
    model.save(tmp_path / "cheetah.zip")
    loaded = HMFP.load(tmp_path / "cheetah.zip", env=env)
    observations = env.reset()
    actions, _ = loaded.predict(observations, deterministic=True)
    assert actions.shape == (2, 6) and np.all(np.abs(actions) <= 1.0)
    np.testing.assert_array_equal(actions, model.predict(observations, deterministic=True)[0])
