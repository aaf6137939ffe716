# Ablation and 60-minute candidate (session 5): hyperparams/hmfp.yml's BipedalWalker-v3 entry (= walker_reuse.yml:
# 384 off-policy updates per 2048-step rollout, 5 PPO epochs; every seed >= 300 at 1M, 74.5-81.0 wall-clock
# minutes a run) with session 3's 256 updates, so 5 epochs is the only change from session 3's config
# (10 epochs, 256 updates: IQM 286.4). Answers which of session 4's two changes mattered, and costs less:
# the 384 updates are most of a run's time. Run by:
#   bash benchmarks/run_session5b.sh   (seeds 0 and 1 side by side)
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
