# BipedalWalker-v3, learning rates decayed to 0: the 10-epoch walker entry (benchmarks/results/BipedalWalker-v3-epochs10)
# with PPO's and the off-policy actor's learning rates decayed linearly to 0 over the budget (rl-zoo's lin_
# schedules), so that a gait found by ~800k steps is frozen rather than lost. Run by:
#   python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds 1 --n-timesteps 1000000 \
#       --eval-freq 40000 --n-jobs 1 --hmfp-config benchmarks/configs/walker_lin.yml \
#       --output benchmarks/results/BipedalWalker-v3-lin
# Result: benchmarks/NOTES.md, "Do learning rates decayed to 0 keep the walker's gait to the end?".
BipedalWalker-v3:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.0
  learning_rate: lin_3e-4
  actor_learning_rate: lin_1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 300000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 256
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
