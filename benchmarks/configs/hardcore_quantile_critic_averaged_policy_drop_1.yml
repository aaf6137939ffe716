# Does a less pessimistic quantile critic carry HMFP's Hardcore walker past the obstacles it stands at? The Hardcore
# config (benchmarks/configs/hardcore_quantile_critic_averaged_policy.yml, 2 quantiles dropped) with one change: the
# critic's target drops the top 1 of each network's 25 quantiles (top_quantiles_to_drop_per_net: 1; that config's,
# and TQC's, 2). Run at 1M steps by the benchmark command in benchmarks/NOTES.md under that question.
BipedalWalkerHardcore-v3:
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.001
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 1000000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  top_quantiles_to_drop_per_net: 1
  averaged_policy_tau: 0.1
  policy_kwargs: "dict(log_std_init=-0.5, n_quantiles=25, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
