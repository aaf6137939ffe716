# BipedalWalkerHardcore-v3: hardcore_history_trust_region.yml (the shipped Hardcore entry with rl-zoo's
# HistoryWrapper of horizon 2 and the trust region toward a target KL of 0.02) with 3-step Q targets
# (off_policy_n_steps: 3, SB3's NStepReplayBuffer): each critic update carries the reward of crossing an obstacle
# three steps back instead of one. The only change. Run at 1M steps by:
#   bash benchmarks/hardcore_screen.sh history-trust-region-n-step-3 0
# Result: benchmarks/results/BipedalWalkerHardcore-v3-history-trust-region-n-step-3 (see benchmarks/NOTES.md).
BipedalWalkerHardcore-v3:
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  env_wrapper:
    - rl_zoo3.wrappers.HistoryWrapper:
        horizon: 2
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
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  off_policy_kl_coef: 10.0
  off_policy_target_kl: 0.02
  off_policy_n_steps: 3
