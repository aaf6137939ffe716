"""
HMFP with SB3's usual tooling: ``VecNormalize``, ``EvalCallback`` + ``CheckpointCallback``, TensorBoard,
and the normalisation statistics saved next to the model and loaded back for evaluation.

    python examples/callbacks_tensorboard_vecnormalize.py
    tensorboard --logdir runs/examples/callbacks/tb

The hyperparameters are read from the project's own config (``hyperparams/hmfp.yml``, entry
``Pendulum-v1``), as ``python -m sb3_hmfp.train`` and ``python -m sb3_hmfp.walker`` read them.
Budget: ``HMFP_EXAMPLE_TIMESTEPS`` (default 20,000), ``HMFP_EXAMPLE_EPISODES`` (default 10); output in
``$HMFP_EXAMPLE_OUTPUT/callbacks`` (default ``runs/examples/callbacks``): ``tb/``, ``checkpoints/``
(model and statistics), ``eval/`` (``evaluations.npz``, ``best_model.zip``), ``model.zip``, ``vecnormalize.pkl``.
"""

import os
import pathlib

from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize

from sb3_hmfp import HMFP
from sb3_hmfp.config import load_entry, to_hmfp_kwargs

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
EPISODES = int(os.environ.get("HMFP_EXAMPLE_EPISODES", 10))
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / "callbacks"


def main() -> None:
    entry = load_entry("Pendulum-v1")
    n_envs = entry["n_envs"]
    env = VecNormalize(make_vec_env("Pendulum-v1", n_envs=n_envs, seed=0), norm_obs=True, norm_reward=True)
    # Evaluation on raw rewards, with statistics frozen (EvalCallback copies the training ones in before each evaluation).
    eval_env = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=1000), training=False, norm_reward=False)

    callbacks = [
        # Frequencies count calls to env.step, i.e. n_envs env steps each: 5 evaluations and 2 checkpoints a run.
        EvalCallback(
            eval_env,
            eval_freq=max(TIMESTEPS // (5 * n_envs), 1),
            n_eval_episodes=EPISODES,
            log_path=str(OUTPUT / "eval"),
            best_model_save_path=str(OUTPUT / "eval"),
        ),
        CheckpointCallback(max(TIMESTEPS // (2 * n_envs), 1), str(OUTPUT / "checkpoints"), "hmfp", save_vecnormalize=True),
    ]
    model = HMFP(entry["policy"], env, tensorboard_log=str(OUTPUT / "tb"), seed=0, verbose=1, **to_hmfp_kwargs(entry))
    model.learn(TIMESTEPS, callback=callbacks, tb_log_name="hmfp_pendulum")
    model.save(OUTPUT / "model")
    env.save(str(OUTPUT / "vecnormalize.pkl"))  # the observation/reward statistics are not in the model zip
    env.close()

    # Later, or in another process: a fresh env wrapped with the saved statistics, frozen.
    eval_env = VecNormalize.load(str(OUTPUT / "vecnormalize.pkl"), make_vec_env("Pendulum-v1", n_envs=1, seed=2000))
    eval_env.training, eval_env.norm_reward = False, False
    model = HMFP.load(OUTPUT / "model", env=eval_env)
    mean_reward, std_reward = evaluate_policy(model, eval_env, n_eval_episodes=EPISODES, deterministic=True)
    print(f"Reloaded model with its VecNormalize statistics: mean reward {mean_reward:.1f} +/- {std_reward:.1f}")


if __name__ == "__main__":
    main()
