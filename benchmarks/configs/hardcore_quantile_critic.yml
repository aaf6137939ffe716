# BipedalWalkerHardcore-v3: hmfp.yml's Hardcore entry acting with its last weights (no averaged policy), walker
# values (384 off-policy updates of 256 per 2048-step rollout, 5 PPO epochs, entropy 0.001) with TQC's distributional
# critic (each twin Q-network outputs 25 quantiles; the Q target drops the 2 highest of each network's, TQC's
# defaults, in place of TD3's minimum), the critic that sets rl-zoo's TQC (297 at 1.6M steps on Hardcore) apart from
# its SAC (110). Run at 1M steps by the benchmark
# command in benchmarks/NOTES.md (Does TQC's distributional critic get HMFP past the Hardcore stall?), 3 seeds:
# benchmarks/results/BipedalWalkerHardcore-v3-quantile-critic (IQM 66.0 [52.6, 87.3]).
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
  policy_kwargs: "dict(log_std_init=-0.5, n_quantiles=25, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
