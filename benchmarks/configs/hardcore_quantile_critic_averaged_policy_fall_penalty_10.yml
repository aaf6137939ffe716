# Does a fall that costs -10 in place of -100 carry HMFP's Hardcore walker past the obstacles it stands at? A reward
# shaping, opt-in, never the headline: the Hardcore config (benchmarks/configs/hardcore_quantile_critic_averaged_policy.yml,
# 2 quantiles dropped) with one change, train_env_wrapper's TerminalRewardFloor, which raises the reward of a
# terminating step (the fall's -100) to -10 on the training envs only. Every evaluation, the best model and the
# training episodes' recorded returns are the env's own reward. Run at 1M steps by the benchmark command in
# benchmarks/NOTES.md under that question, seeds 1 and 2: +265.2 and +257.6 on the env's own reward, against the
# entry's +91.8 and +85.0 (benchmarks/results/BipedalWalkerHardcore-v3-quantile-critic-averaged-policy-fall-penalty-10).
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
    - sb3_hmfp.wrappers.TerminalRewardFloor:
        floor: -10.0
