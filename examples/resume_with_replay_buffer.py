"""
Stop and resume HMFP training without losing its off-policy memory: ``save`` + ``save_replay_buffer``,
then ``HMFP.load`` + ``load_replay_buffer`` and ``learn(..., reset_num_timesteps=False)``.

    python examples/resume_with_replay_buffer.py

The model zip holds the policy, the Q-critic(s), both target networks, the three optimisers and the
hyperparameters; the replay buffer is saved apart, as in SB3 (without it, the resumed run would wait
for ``learning_starts`` fresh transitions and forget the old ones). Budget: ``HMFP_EXAMPLE_TIMESTEPS``
(default 20,000: half before the stop, half after); output in ``$HMFP_EXAMPLE_OUTPUT/resume``
(default ``runs/examples/resume``).
"""

import os
import pathlib

from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / "resume"


def main() -> None:
    env = make_vec_env("Pendulum-v1", n_envs=4, seed=0)
    model = HMFP("MlpPolicy", env, n_steps=256, gamma=0.98, learning_starts=1000, n_off_policy_updates=256, seed=0)
    model.learn(TIMESTEPS // 2)
    OUTPUT.mkdir(parents=True, exist_ok=True)
    model.save(OUTPUT / "hmfp_pendulum")
    model.save_replay_buffer(OUTPUT / "replay_buffer")
    stopped_at, stored = model.num_timesteps, model.replay_buffer.size() * model.n_envs
    print(f"Saved after {stopped_at} steps, replay buffer of {stored} transitions")
    del model

    # A new session: load the model with an env to train on, then its replay buffer.
    model = HMFP.load(OUTPUT / "hmfp_pendulum", env=env)
    model.load_replay_buffer(OUTPUT / "replay_buffer")
    stored = model.replay_buffer.size() * model.n_envs
    print(f"Loaded at {model.num_timesteps} steps, replay buffer of {stored} transitions")
    # reset_num_timesteps=False: the step count, schedules and TensorBoard curve go on from where they stopped.
    model.learn(TIMESTEPS // 2, reset_num_timesteps=False)
    model.save(OUTPUT / "hmfp_pendulum_resumed")
    stored = model.replay_buffer.size() * model.n_envs
    print(f"Resumed training ended at {model.num_timesteps} steps, replay buffer of {stored} transitions")


if __name__ == "__main__":
    main()
