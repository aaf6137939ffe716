# Do the walker's settings generalise? (issue on the walker target: "make them HMFP's documented defaults where
# they generalise; check on Pendulum-v1 and LunarLanderContinuous-v3 that they do not break".)
# Each entry is hyperparams/hmfp.yml's entry for that env with the walker's choices put in; run by
#   bash benchmarks/generalise.sh
# and compared with the committed 3-seed results of the unchanged entries (benchmarks/results/Pendulum-v1,
# benchmarks/results/LunarLanderContinuous-v3: same seeds, budgets and evaluation protocol).

# hmfp.yml's Pendulum entry (paper-default critic: one Q, no smoothing, actor every update) with TD3's
# options as the walker uses them: twin critics, actor every second update, target smoothing 0.2 / 0.5.
Pendulum-v1:
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 256
  batch_size: 64
  gamma: 0.98
  learning_rate: !!float 1e-3
  critic_learning_rate: !!float 2e-3
  learning_starts: 1000
  n_off_policy_updates: 256
  off_policy_batch_size: 128
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5

# hmfp.yml's Lunar entry as it was (already with TD3's options; 256 updates, 4 epochs) with walker_reuse.yml's
# change: 384 off-policy updates per 2048-step rollout (0.1875 per env step) and 5 PPO epochs. Since adopted as
# hmfp.yml's Lunar entry.
LunarLanderContinuous-v3:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 8
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 300000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]))"
