"""
Quickstart: train HMFP on Pendulum-v1, evaluate it, save it, load it back and predict.

    python examples/quickstart.py

Budget: ``HMFP_EXAMPLE_TIMESTEPS`` env steps (default 20,000: about a minute on one CPU core, enough
to swing the pendulum up and hold it), ``HMFP_EXAMPLE_EPISODES`` evaluation episodes (default 10). The
model is saved to ``$HMFP_EXAMPLE_OUTPUT/quickstart/hmfp_pendulum.zip`` (default folder ``runs/examples``).
"""

import os
import pathlib

from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_hmfp import HMFP

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
EPISODES = int(os.environ.get("HMFP_EXAMPLE_EPISODES", 10))
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / "quickstart"


def main() -> None:
    env = make_vec_env("Pendulum-v1", n_envs=4, seed=0)
    # The Pendulum-v1 entry of hyperparams/hmfp.yml: after every 4 x 256-step PPO rollout,
    # 256 DDPG updates of the Q-critic and of the same actor, on batches from the replay buffer.
    model = HMFP(
        "MlpPolicy",
        env,
        n_steps=256,
        gamma=0.98,
        learning_rate=1e-3,
        critic_learning_rate=2e-3,
        learning_starts=1000,
        n_off_policy_updates=256,
        off_policy_batch_size=128,
        seed=0,
        verbose=1,
    )
    model.learn(total_timesteps=TIMESTEPS, progress_bar=False)

    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=1000)
    mean_reward, std_reward = evaluate_policy(model, eval_env, n_eval_episodes=EPISODES, deterministic=True)
    print(f"Evaluation after {model.num_timesteps} steps: mean reward {mean_reward:.1f} +/- {std_reward:.1f}")

    OUTPUT.mkdir(parents=True, exist_ok=True)
    model.save(OUTPUT / "hmfp_pendulum")
    del model

    model = HMFP.load(OUTPUT / "hmfp_pendulum", env=eval_env)
    obs = eval_env.reset()
    action, _ = model.predict(obs, deterministic=True)
    print(f"Loaded {OUTPUT / 'hmfp_pendulum.zip'}; action for the first observation: {action[0]}")


if __name__ == "__main__":
    main()
