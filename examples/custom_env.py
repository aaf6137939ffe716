"""
HMFP on your own Gymnasium environment: a small ``gymnasium.Env`` with a continuous ``Box`` action space,
checked with SB3's ``check_env``, registered with a time limit, trained and evaluated.

    python examples/custom_env.py

HMFP needs a ``Box`` action space (its Q-critic and deterministic actor work on real-valued actions).
End episodes on a time limit through ``max_episode_steps`` (truncation), not with ``terminated=True``:
the Q target then bootstraps through the time limit. See docs/guide/custom_env.md.
Budget: ``HMFP_EXAMPLE_TIMESTEPS`` (default 20,000), ``HMFP_EXAMPLE_EPISODES`` (default 10); the model
is saved to ``$HMFP_EXAMPLE_OUTPUT/custom_env/hmfp_reach.zip`` (default folder ``runs/examples``).
"""

import os
import pathlib

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_hmfp import HMFP

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
EPISODES = int(os.environ.get("HMFP_EXAMPLE_EPISODES", 10))
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / "custom_env"


class Reach(gym.Env):
    """Move a point in the plane to the origin; the reward is minus its distance to the origin."""

    def __init__(self):
        self.observation_space = spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = self.np_random.uniform(-5.0, 5.0, size=2).astype(np.float32)
        return self.position.copy(), {}

    def step(self, action):
        self.position = np.clip(self.position + 0.5 * action, -10.0, 10.0).astype(np.float32)
        distance = float(np.linalg.norm(self.position))
        return self.position.copy(), -distance, distance < 0.1, False, {}


def main() -> None:
    check_env(Reach())  # raises on an API mistake, warns on a questionable space
    print("check_env: Reach passes SB3's environment checks")
    gym.register("Reach-v0", entry_point=Reach, max_episode_steps=100)

    # gym.make applies the registered TimeLimit (a callable: given the id, make_vec_env would ask for rgb_array rendering).
    env = make_vec_env(lambda: gym.make("Reach-v0"), n_envs=4, seed=0)
    model = HMFP("MlpPolicy", env, n_steps=256, learning_starts=1000, n_off_policy_updates=64, seed=0, verbose=1)
    model.learn(TIMESTEPS)
    eval_env = make_vec_env(lambda: gym.make("Reach-v0"), n_envs=1, seed=1000)
    mean_reward, std_reward = evaluate_policy(model, eval_env, n_eval_episodes=EPISODES, deterministic=True)
    print(f"Reach-v0 after {model.num_timesteps} steps: mean reward {mean_reward:.1f} +/- {std_reward:.1f}")
    OUTPUT.mkdir(parents=True, exist_ok=True)
    model.save(OUTPUT / "hmfp_reach")


if __name__ == "__main__":
    main()
