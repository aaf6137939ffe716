"""HMFP learns: it clearly beats a random policy on Pendulum-v1 within a small budget."""

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_hmfp import HMFP
from sb3_hmfp.config import load_entry, to_hmfp_kwargs


@pytest.mark.slow
def test_hmfp_beats_random_on_pendulum():
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=123)
    rng = np.random.default_rng(0)
    random_returns = []
    for _ in range(10):
        eval_env.reset()
        done, episode_return = False, 0.0
        while not done:
            _, reward, dones, _ = eval_env.step(rng.uniform(-2, 2, size=(1, 1)))
            episode_return, done = episode_return + reward[0], dones[0]
        random_returns.append(episode_return)
    random_mean = float(np.mean(random_returns))  # about -1200

    entry = load_entry("Pendulum-v1")
    model = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=entry["n_envs"], seed=0), seed=0, **to_hmfp_kwargs(entry))
    model.learn(16_384)
    mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
    assert random_mean < -900
    assert mean > -400 and mean > random_mean + 600, (mean, random_mean)
