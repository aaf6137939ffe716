"""Small HMFP models for the tests, and ways to run one part of ``HMFP.train`` on them."""

from typing import Any
from unittest import mock

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP

#: PPO's half of the small models of ``filled_model``.
PPO_PARAMS = dict(n_steps=64, batch_size=16, n_epochs=3, learning_rate=1e-3, gamma=0.99, clip_range=0.2, seed=0)

#: A small HMFP configuration: rollouts of 64 steps, 4 off-policy updates of 32 once 64 transitions are stored.
SMALL = dict(n_steps=64, batch_size=32, n_epochs=2, learning_starts=64, off_policy_batch_size=32, n_off_policy_updates=4)


def filled_model(**kwargs: Any) -> HMFP:
    """An HMFP model on Pendulum whose replay buffer holds one rollout (no off-policy update done yet)."""
    params = dict(PPO_PARAMS, n_off_policy_updates=0, learning_starts=0, off_policy_batch_size=32, buffer_size=1000)
    params.update(kwargs)
    model = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2, seed=0), **params)
    model.learn(64 * 2)
    return model


def snapshot(parameters) -> list[th.Tensor]:
    return [p.detach().clone() for p in parameters]


def off_policy_phase(model: HMFP, updates: int | None = None, batch: Any = None) -> dict[str, Any]:
    """
    ``HMFP.train`` without PPO's epochs: its off-policy phase (and the averaged policy's step) alone.

    :param updates: the phase's number of updates (None: the model's ``n_off_policy_updates``)
    :param batch: a replay batch every update samples (None: the buffer's own samples)
    :return: what the phase logged
    """
    if updates is not None:
        model.n_off_policy_updates = updates
    model._current_progress_remaining = getattr(model, "_current_progress_remaining", 1.0)
    with mock.patch.object(PPO, "train", lambda self: None):
        if batch is None:
            model.train()
        else:
            with mock.patch.object(model.replay_buffer, "sample", lambda *args, **kwargs: batch):
                model.train()
    return dict(model.logger.name_to_value)


def critic_step(model: HMFP, batch: Any) -> float:
    """One critic update on ``batch``, without the actor's or the targets' step: the loss it minimised."""
    delay = model.policy_delay
    model.policy_delay = 10**9
    try:
        return off_policy_phase(model, updates=1, batch=batch)["train/critic_loss"]
    finally:
        model.policy_delay = delay


def actor_step(model: HMFP, batch: Any) -> dict[str, Any]:
    """One update on ``batch`` whose critic step changes nothing (a learning rate of 0): the DPG step, logged."""
    schedule, delay = model.critic_lr_schedule, model.policy_delay
    model.critic_lr_schedule, model.policy_delay = (lambda _: 0.0), 1
    try:
        return off_policy_phase(model, updates=1, batch=batch)
    finally:
        model.critic_lr_schedule, model.policy_delay = schedule, delay
