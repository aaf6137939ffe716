"""
Gymnasium wrappers for an entry's ``train_env_wrapper``: wrappers that change what the agent learns from and so
belong on the training envs only, never on the envs that evaluate it (:class:`sb3_hmfp.zoo.experiment.ZooExperiment`
keeps them off those).
"""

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
