# BipedalWalker-v3, 5 PPO epochs with 256 off-policy updates per 2048-step rollout: walker_reuse.yml
# (384 updates, 5 PPO epochs) with the 256 updates of the 10-epoch entry (benchmarks/results/BipedalWalker-v3-epochs10,
# IQM 286.4), so 5 epochs instead of 10 is the only change from that entry: which of walker_reuse.yml's two
# changes mattered, at less cost (the 384 updates are most of a run's time). The same values as
# hyperparams/hmfp.yml's walker entry. Run by:
#   bash benchmarks/walker_epochs5.sh   (seeds 0 and 1 side by side; `bash benchmarks/walker_epochs5.sh 2`: seed 2)
# Result: benchmarks/results/BipedalWalker-v3-epochs5 (IQM 307.4 [300.6, 313.6]).
BipedalWalker-v3:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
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
