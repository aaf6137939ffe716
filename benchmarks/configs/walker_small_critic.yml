# BipedalWalker-v3, twin 128-128 critics: walker_reuse.yml (384 off-policy updates per 2048-step rollout,
# 5 PPO epochs; every seed >= 300 at 1M but 74.5-81.0 wall-clock minutes a run) with twin 128-128 critics
# instead of 256-256. Why: the off-policy updates are ~77% of training time and compute-bound matmuls; on
# 128-128 critics one 384-update call costs 3.18 s instead of 5.86 s (-46%, benchmarks/NOTES.md, "Where does a
# walker run spend its time?"), which should bring a 1M-step run, evaluations included, under the 60-minute
# bound. Run by:
#   bash benchmarks/walker_small_critic.sh   (seeds 0 and 1 side by side, then seed 2)
# Result: benchmarks/NOTES.md, "How many off-policy updates and PPO epochs for the walker?"
# (benchmarks/results/BipedalWalker-v3-small-critic).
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
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[128, 128]))"
