"""Small deterministic environments whose every transition a test can predict."""

import importlib.util

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class CounterEnv(gym.Env):
    """
    Observation: the step counter ``t`` (float, shape (1,)). Reward: ``reward`` at every step.
    Terminates when ``t == terminate_at`` (if set); wrap it in ``TimeLimit`` to truncate.
    Actions live in [-2, 2]; every action the env receives is appended to ``received_actions``.
    """

    def __init__(self, terminate_at: int | None = None, reward: float = 1.0, action_high: float = 2.0):
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Box(-action_high, action_high, shape=(1,), dtype=np.float32)
        self.terminate_at = terminate_at
        self.reward = reward
        self.received_actions: list[np.ndarray] = []
        self.t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.array([self.t], dtype=np.float32), {}

    def step(self, action):
        self.received_actions.append(np.array(action, dtype=np.float32))
        self.t += 1
        terminated = self.terminate_at is not None and self.t >= self.terminate_at
        return np.array([self.t], dtype=np.float32), self.reward, terminated, False, {}


class DictObsWrapper(gym.ObservationWrapper):
    """Splits a Box observation into a Dict with the observation and a constant extra key."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.observation_space = spaces.Dict(
            {"state": env.observation_space, "extra": spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)}
        )

    def observation(self, observation):
        return {"state": observation, "extra": np.zeros(2, dtype=np.float32)}


def counter_env(max_episode_steps: int = 5, terminate_at: int | None = None, **kwargs) -> gym.Env:
    """A ``CounterEnv`` truncated by ``TimeLimit`` after ``max_episode_steps``."""
    return gym.wrappers.TimeLimit(CounterEnv(terminate_at=terminate_at, **kwargs), max_episode_steps=max_episode_steps)


def needs_missing_mujoco(env_id: str) -> bool:
    """Whether ``env_id`` is a MuJoCo env and the ``mujoco`` extra is not installed (Python 3.10's test extras)."""
    return importlib.util.find_spec("mujoco") is None and "mujoco" in str(gym.spec(env_id).entry_point)
