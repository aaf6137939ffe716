# Does acting at half the env's rate, with the entry's critic updates per env step, carry HMFP's Hardcore walker past
# the obstacles it stands at? benchmarks/configs/hardcore_quantile_critic_averaged_policy_action_repeat_2.yml (the
# shipped Hardcore entry with env_wrapper rl_zoo3.wrappers.FrameSkip, skip 2) with one change: 768 critic updates
# per rollout of 2048 actions (4096 env steps), the entry's 384 per 2048 env steps. The rewards are the env's own;
# SB3 counts one step per action, so a budget of 1M env steps is n_timesteps 500k. Run by the benchmark command in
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
  n_off_policy_updates: 768
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  top_quantiles_to_drop_per_net: 2
  averaged_policy_tau: 0.1
  policy_kwargs: "dict(log_std_init=-0.5, n_quantiles=25, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  env_wrapper:
    - rl_zoo3.wrappers.FrameSkip:
        skip: 2
