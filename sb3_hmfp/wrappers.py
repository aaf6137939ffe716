"""
Gymnasium wrappers for an entry's ``train_env_wrapper``: wrappers that change what the agent learns from and so
belong on the training envs only, never on the envs that evaluate it (:class:`sb3_hmfp.zoo.experiment.ZooExperiment`
keeps them off those).
"""

from collections import deque
from typing import Any

import gymnasium as gym
from gymnasium.core import ActType, ObsType


class TerminalRewardFloor(gym.Wrapper):
    """
    Raise the reward of a terminating step to at least ``floor``: BipedalWalker's fall (a step reward of -100 on
    which the episode terminates) then costs the agent ``floor`` instead. Truncated steps (the time limit) and
    the steps before the last keep their reward. A reward shaping: the agent learns a task other than the env's,
    so it belongs on the training envs only (``train_env_wrapper``), where the monitor under it still records the
    env's own returns.

    :param env: the env to wrap
    :param floor: the least reward of a terminating step
    """

    def __init__(self, env: gym.Env, floor: float = -10.0) -> None:
        super().__init__(env)
        self.floor = float(floor)

    def step(self, action: ActType) -> tuple[ObsType, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated and reward < self.floor:
            reward = self.floor
        return obs, reward, terminated, truncated, info


class TruncateOnStall(gym.Wrapper):
    """
    Truncate an episode once its rewards over the last ``window`` steps sum to less than ``min_return``: a walker
    that stands in front of an obstacle until the time limit (BipedalWalker's reward pays forward progress) ends
    its episode there instead, and the steps it would have stood for start new episodes. The episode is truncated,
    not terminated, so the critics and the value function bootstrap from its last state: the rewards, and so the
    task the agent learns, are the env's own; what changes is which states the training samples. The info of the
    step that truncates holds ``"stalled": True``.

    It ends episodes (``ends_episodes``), so :class:`~sb3_hmfp.zoo.experiment.ZooExperiment` puts it under the
    training envs' monitor, which then records the shortened episodes.

    :param env: the env to wrap
    :param window: the number of the latest steps whose rewards are summed
    :param min_return: an episode whose last ``window`` rewards sum to less is truncated
    """

    ends_episodes = True

    def __init__(self, env: gym.Env, window: int = 300, min_return: float = 0.0) -> None:
        super().__init__(env)
        if window < 1:
            raise ValueError(f"TruncateOnStall: window={window} must be at least 1 step")
        self.window = int(window)
        self.min_return = float(min_return)
        self.rewards: deque[float] = deque(maxlen=self.window)

    def reset(self, **kwargs: Any) -> tuple[ObsType, dict]:
        self.rewards.clear()
        return self.env.reset(**kwargs)

    def step(self, action: ActType) -> tuple[ObsType, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.rewards.append(float(reward))
        if not (terminated or truncated) and len(self.rewards) == self.window and sum(self.rewards) < self.min_return:
            truncated = True
            info = {**info, "stalled": True}
        return obs, reward, terminated, truncated, info
