"""
HMFP's replay side (paper steps 3-4 and 8): every transition PPO's rollouts collect goes into an SB3 replay buffer
too, which the off-policy updates sample from. Here: the buffer's construction, the feeding callback and the
storage, the episode ends a reset leaves, and the checks of a loaded buffer.
"""

import copy
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, NStepReplayBuffer, ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

if TYPE_CHECKING:
    from sb3_hmfp.hmfp.hmfp import HMFP

Observation = np.ndarray | dict[str, np.ndarray]


class ReplayBufferFeeder(BaseCallback):
    """
    Paper step 4: puts every transition that PPO collects into the replay buffer too.

    It runs first at every environment step of ``collect_rollouts``, where the locals still hold the
    environment's raw reward (PPO adds its timeout bootstrap only afterwards) and the action that was
    actually applied (``clipped_actions``).
    """

    model: "HMFP"

    def _on_step(self) -> bool:
        model = self.model
        model._replay_last_obs = store_transition(
            model.replay_buffer,
            model._replay_last_obs,
            model.policy.scale_action(self.locals["clipped_actions"]),
            self.locals["new_obs"],
            self.locals["rewards"],
            self.locals["dones"],
            self.locals["infos"],
            model._vec_normalize_env,
        )
        return True


def make_replay_buffer(
    replay_buffer_class: type[ReplayBuffer] | None,
    replay_buffer_kwargs: dict[str, Any],
    buffer_size: int,
    observation_space: spaces.Space,
    action_space: spaces.Box,
    n_envs: int,
    n_steps: int,
    gamma: float,
    device: Any,
) -> ReplayBuffer:
    """
    The replay buffer, as SB3's off-policy algorithms build theirs: ``replay_buffer_class`` or, where it is None,
    ``NStepReplayBuffer`` for n-step targets, ``DictReplayBuffer`` for Dict observations, else ``ReplayBuffer``;
    time-limit truncations are kept apart from terminations.

    :param n_steps: the Q target's steps of reward (``off_policy_n_steps``)
    :param gamma: the Q target's discount, which an n-step buffer's discounts use
    """
    check_replay_buffer_fits(buffer_size, observation_space, action_space)
    kwargs = {"handle_timeout_termination": True, **replay_buffer_kwargs}
    if replay_buffer_class is None:
        if n_steps > 1:
            if isinstance(observation_space, spaces.Dict):
                raise ValueError(
                    f"HMFP: off_policy_n_steps={n_steps} needs Box observations: SB3's NStepReplayBuffer "
                    "has no Dict version (set off_policy_n_steps=1)"
                )
            replay_buffer_class = NStepReplayBuffer
            kwargs["n_steps"] = n_steps
        elif isinstance(observation_space, spaces.Dict):
            replay_buffer_class = DictReplayBuffer
        else:
            replay_buffer_class = ReplayBuffer
    if issubclass(replay_buffer_class, NStepReplayBuffer):
        kwargs.setdefault("gamma", gamma)  # its discounts enter the Q target
    return replay_buffer_class(buffer_size, observation_space, action_space, device=device, n_envs=n_envs, **kwargs)  # type: ignore[arg-type]


def replay_buffer_nbytes(buffer_size: int, observation_space: spaces.Space, action_space: spaces.Box) -> int:
    """The memory a replay buffer of SB3's takes: s and s' of each transition, its action, reward, done and timeout."""
    observation_spaces = (
        observation_space.spaces.values() if isinstance(observation_space, spaces.Dict) else [observation_space]
    )
    observation = sum(int(np.prod(space.shape)) * np.dtype(space.dtype).itemsize for space in observation_spaces)
    action = int(np.prod(action_space.shape)) * np.dtype(action_space.dtype).itemsize
    return buffer_size * (2 * observation + action + 3 * np.dtype(np.float32).itemsize)


def available_memory() -> int | None:
    """The memory this machine has available now, in bytes (psutil's, else Linux's MemAvailable; None: unknown)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except ImportError:
        pass
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def check_replay_buffer_fits(buffer_size: int, observation_space: spaces.Space, action_space: spaces.Box) -> None:
    """
    Refuse, with one line, a replay buffer larger than the memory available: SB3 only warns, and the run would fail
    once the buffer fills (or the machine would swap) hours later.
    """
    needed, available = replay_buffer_nbytes(buffer_size, observation_space, action_space), available_memory()
    if available is not None and needed > available:
        raise ValueError(
            f"HMFP: buffer_size={buffer_size} needs {needed / 1e9:.1f} GB for the replay buffer, but this machine has "
            f"{available / 1e9:.1f} GB available: give a smaller buffer_size"
        )


def first_observation(last_obs: Observation, vec_normalize_env: VecNormalize | None) -> Observation:
    """The replay side's s at the start of the env's episodes: the unnormalised observation under ``VecNormalize``."""
    return last_obs if vec_normalize_env is None else vec_normalize_env.get_original_obs()


def store_transition(
    buffer: ReplayBuffer,
    last_obs: Observation,
    buffer_actions: np.ndarray,
    new_obs: Observation,
    rewards: np.ndarray,
    dones: np.ndarray,
    infos: list[dict[str, Any]],
    vec_normalize_env: VecNormalize | None,
) -> Observation:
    """
    Store one vectorised step, as SB3's ``OffPolicyAlgorithm._store_transition`` does: the terminal observation as s'
    where an episode ended, unnormalised observations and rewards under ``VecNormalize``; ``TimeLimit.truncated`` in
    ``infos`` marks truncations. The replay side keeps its own s (``last_obs``), apart from PPO's ``_last_obs``: when a
    callback stops ``collect_rollouts`` early, PPO's is left one step behind the env.

    :param buffer: the replay buffer
    :param last_obs: s of this step, unnormalised
    :param buffer_actions: the applied actions, rescaled to [-1, 1]
    :param new_obs: observations returned by ``env.step`` (reset observations where ``dones``)
    :param rewards: the environment's rewards, before PPO's timeout bootstrap
    :param dones: episode ends (termination or truncation)
    :param infos: the step's infos (terminal observations, ``TimeLimit.truncated``)
    :param vec_normalize_env: the env's ``VecNormalize``, or None
    :return: s of the next step
    """
    if vec_normalize_env is not None:
        new_obs, rewards = vec_normalize_env.get_original_obs(), vec_normalize_env.get_original_reward()
    next_obs = copy.deepcopy(new_obs)
    for i, done in enumerate(dones):
        terminal = infos[i].get("terminal_observation") if done else None
        if terminal is None:
            continue
        # VecNormalize normalises the terminal observation; as in SB3, a Box one is unnormalised once in the buffer's dtype.
        if isinstance(next_obs, dict):
            if vec_normalize_env is not None:
                terminal = vec_normalize_env.unnormalize_obs(terminal)
            for key in next_obs:
                next_obs[key][i] = terminal[key]
        else:
            next_obs[i] = terminal
            if vec_normalize_env is not None:
                next_obs[i] = vec_normalize_env.unnormalize_obs(next_obs[i, :])
    buffer.add(last_obs, next_obs, buffer_actions, rewards, dones, infos)  # type: ignore[arg-type]
    return new_obs


def end_stored_episodes(buffer: ReplayBuffer | None) -> None:
    """
    Mark the buffer's newest transition of every env whose episode was still running as a time-limit truncation,
    before the env is reset: an n-step target then stops there and bootstraps from its s', instead of adding the
    rewards of the next episode's first steps. A one-step target is unchanged (a truncation still bootstraps).
    """
    if buffer is None or (buffer.pos == 0 and not buffer.full):
        return
    last = (buffer.pos - 1) % buffer.buffer_size
    buffer.timeouts[last] = np.logical_or(buffer.timeouts[last], 1 - buffer.dones[last])


def q_target_of(buffer: ReplayBuffer) -> str:
    """The Q target a buffer's samples give, in words: its kind, and for n-step returns their length and discount."""
    if isinstance(buffer, NStepReplayBuffer):
        return f"{type(buffer).__name__} of {buffer.n_steps}-step returns discounted by {buffer.gamma:g}"
    return f"{type(buffer).__name__} of 1-step transitions"


def loaded_buffer_problems(loaded: ReplayBuffer, model_buffer: ReplayBuffer, n_envs: int | None) -> list[str]:
    """
    What makes a loaded buffer unfit for a model, in words: other spaces or number of envs (it would load and then
    fail in ``learn``, or train on another task's transitions), or another Q target (another n-step length or
    discount, which would replace the model's target without a word).

    :param loaded: the loaded buffer
    :param model_buffer: the model's own buffer before the load
    :param n_envs: the model's number of envs (None: no env to check against)
    """

    def one_line(space: spaces.Space) -> str:
        return " ".join(repr(space).split())

    problems = []
    if loaded.observation_space != model_buffer.observation_space:
        problems.append(
            f"observation space {one_line(loaded.observation_space)} (the model's: {one_line(model_buffer.observation_space)})"
        )
    if loaded.action_space != model_buffer.action_space:
        problems.append(f"action space {one_line(loaded.action_space)} (the model's: {one_line(model_buffer.action_space)})")
    if n_envs is not None and loaded.n_envs != n_envs:
        problems.append(f"n_envs={loaded.n_envs} (the model's env has {n_envs})")
    if q_target_of(loaded) != q_target_of(model_buffer):
        problems.append(f"{q_target_of(loaded)} (the model's: {q_target_of(model_buffer)})")
    return problems
