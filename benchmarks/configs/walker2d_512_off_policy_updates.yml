# Does HMFP's Walker2d-v5 entry need more off-policy updates to keep up with PPO? hmfp.yml's Walker2d entry (the
# HalfCheetah entry, trust region on the DPG step included) with twice the off-policy updates: 512 of batch 512 per
# 2048-step rollout (0.25 per env step, half of rl-zoo's TD3 Walker2d entry's update-to-data ratio), 300k steps. Run
# by the benchmark command in benchmarks/NOTES.md under that question.
Walker2d-v5:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.0
  learning_rate: 0.0003
  actor_learning_rate: 0.0001
  critic_learning_rate: 0.001
  buffer_size: 1000000
  learning_starts: 10000
  off_policy_batch_size: 512
  n_off_policy_updates: 512
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.02
  off_policy_gamma: 0.99
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[256, 256], vf=[256, 256],
    qf=[256, 256]))
  averaged_policy_tau: 0.1
  dpg_kl_coef: 10.0
  dpg_target_kl: 0.02
