# Do more tries at the obstacles, with the env's own reward, carry HMFP's Hardcore walker past them? The Hardcore
# config (benchmarks/configs/hardcore_quantile_critic_averaged_policy.yml, 2 quantiles dropped) with one change: a
# training episode whose last 300 rewards sum below 0 (a walker standing at an obstacle) is truncated there,
# bootstrapped, not terminated (train_env_wrapper: sb3_hmfp.wrappers.TruncateOnStall, under the training envs'
# monitor). The rewards are the env's own; evaluations run the env's full episodes. Run at 1M steps by the benchmark command in
# benchmarks/NOTES.md under that question.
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
  top_quantiles_to_drop_per_net: 2
  averaged_policy_tau: 0.1
  policy_kwargs: "dict(log_std_init=-0.5, n_quantiles=25, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  train_env_wrapper:
    - sb3_hmfp.wrappers.TruncateOnStall:
        window: 300
        min_return: 0.0
