# HMFP hyperparameters in rl-baselines3-zoo's format (read by `python -m sb3_hmfp.walker`, and by
# rl-zoo's ExperimentManager through the zoo integration). Each entry's comment says where its values come from and
# which result shows them; their history is in docs/changelog.md.

# 5 PPO epochs and 256 off-policy updates of batch 512 per 2048-step rollout, under a trust region on the DPG step
# (target KL 0.02), with rl-zoo's off-policy walker critic settings (Q target discounted by 0.98, tau 0.02), acting
# with a Polyak average of the policy (averaged_policy_tau 0.1); 3 seeds at 500k, every seed >= 300 over 100 episodes:
# benchmarks/results/BipedalWalker-v3-trust-region-batch-512-zoo-critic-averaged-policy (IQM 308.5 [300.2, 319.7]).
BipedalWalker-v3:
  n_timesteps: !!float 5e5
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
  off_policy_batch_size: 512
  n_off_policy_updates: 256
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.02
  off_policy_gamma: 0.98
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  dpg_kl_coef: 10.0
  dpg_target_kl: 0.02
  averaged_policy_tau: 0.1

# The paper's learning rates (actor 1e-3, critic 2e-3), PPO's defaults otherwise, hand-set shorter rollouts and more
# off-policy updates; 3 seeds at 30k: benchmarks/results/Pendulum-v1 (IQM -142.7 [-162.1, -121.2]).
Pendulum-v1:
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 256
  batch_size: 64
  gamma: 0.98
  learning_rate: !!float 1e-3
  critic_learning_rate: !!float 2e-3
  learning_starts: 1000
  n_off_policy_updates: 256
  off_policy_batch_size: 128

# Hand-set, not swept: walker values (384 updates of 256, 5 PPO epochs, tau 0.005) with a 1M buffer, rl-zoo's PPO
# Hardcore entropy (0.001), TQC's distributional critic (25 quantiles a network, none dropped from the target) and
# acting with a Polyak average of the policy (averaged_policy_tau 0.1); 3 seeds at 1M:
# benchmarks/results/BipedalWalkerHardcore-v3-quantile-critic-averaged-policy-drop-0 (IQM 128.0 [84.3, 206.8]; best
# models 11.7, 115.5, 235.6: 2 of 3 seeds >= +100).
# With TQC's 2 quantiles dropped per network: benchmarks/results/BipedalWalkerHardcore-v3-quantile-critic-averaged-policy
# (IQM 72.7 [41.3, 91.8]); with 1: benchmarks/results/archive/BipedalWalkerHardcore-v3-quantile-critic-averaged-policy-drop-1
# (IQM 87.6 [73.0, 98.3]); with TD3's critic: benchmarks/results/archive/BipedalWalkerHardcore-v3-td3-critic (best
# model -26.1 at 2.0M).
BipedalWalkerHardcore-v3:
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
  top_quantiles_to_drop_per_net: 0
  averaged_policy_tau: 0.1
  policy_kwargs: "dict(log_std_init=-0.5, n_quantiles=25, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"

# Hand-set from rl-zoo's PPO entry (8 envs x 256 steps, GAE lambda 0.98, entropy 0.01) with 5 PPO epochs, TD3's critic
# options, 768 off-policy updates of 256 per 2048-step rollout and acting with a Polyak average of the policy
# (averaged_policy_tau 0.1); 3 seeds at 300k: benchmarks/results/LunarLanderContinuous-v3-768-updates-averaged-policy
# (IQM 264.1 [260.6, 266.9], every seed >= 260).
LunarLanderContinuous-v3:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 8
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 300000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 768
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]))"
  averaged_policy_tau: 0.1

# rl-zoo's PPO entry for the env (gamma 0.9999, gae_lambda 0.9, clip 0.1, its entropy and value coefficients, normalised
# observations and rewards) with gSDE noise held over each 64-step rollout and sized to reach the action bounds
# (log_std_init -1), on 4 envs, TD3's critic options and 64 off-policy updates of 256 per rollout; 3 seeds at 100k:
# benchmarks/results/MountainCarContinuous-v0-gsde-wide-noise (IQM 94.0 [93.7, 94.4], every seed >= 93.7).
MountainCarContinuous-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: true
  n_envs: 4
  n_steps: 64
  batch_size: 64
  n_epochs: 4
  gamma: 0.9999
  gae_lambda: 0.9
  learning_rate: !!float 3e-4
  ent_coef: 0.00429
  clip_range: 0.1
  max_grad_norm: 5
  vf_coef: 0.19
  use_sde: True
  critic_learning_rate: !!float 1e-3
  buffer_size: 100000
  learning_starts: 1000
  off_policy_batch_size: 256
  n_off_policy_updates: 64
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]))"

# MuJoCo (v5 envs). The walker's entry with the critic settings of rl-zoo's TD3 and SAC entries for MuJoCo (Q target
# discounted by 0.99, a 1M-sample buffer, 10k learning starts, a 256-256 critic), 256-256 policy and value networks
# and a narrower Gaussian (log_std_init -1); observations normalised for PPO's part, rewards not. Not swept; 3 seeds
# at 1M: benchmarks/results/HalfCheetah-v5, IQM 9,037.3 (7,824.7, 10,376.2, 8,911.1; PPO with rl-zoo's entry 5,457.5).
HalfCheetah-v5: &mujoco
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
  buffer_size: 1000000
  learning_starts: 10000
  off_policy_batch_size: 512
  n_off_policy_updates: 256
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.02
  off_policy_gamma: 0.99
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[256, 256], vf=[256, 256], qf=[256, 256]))"
  dpg_kl_coef: 10.0
  dpg_target_kl: 0.02
  averaged_policy_tau: 0.1

# Hopper: the HalfCheetah-v5 entry without the trust region on the DPG step. A screen, 2 seeds at 300k: 3,191.3 and
# 3,261.0 without it, 2,892.3 and 420.5 with it (benchmarks/results/archive/Hopper-v5-no-trust-region and
# benchmarks/results/Hopper-v5-halfcheetah-entry); at 1M, 3 seeds: IQM 3,494.3 (3,447.0, 3,524.4, 3,511.5), PPO with
# rl-zoo's entry 1,010.3 (benchmarks/results/Hopper-v5).
Hopper-v5:
  <<: *mujoco
  dpg_kl_coef: 0.0
  dpg_target_kl: null

# Walker2d and Ant: the HalfCheetah-v5 entry, unchanged (rl-zoo's TD3 and SAC also train the four with one entry). A
# screen, 2 seeds at 300k: Walker2d 1,461.6 and 829.8, Ant 1,611.0 and 1,205.5 (benchmarks/results/<env>-halfcheetah-
# entry); Ant at 1M, 3 seeds: IQM 3,039.2 (3,298.6, 2,691.5, 3,127.3), PPO with rl-zoo's entry 284.8
# (benchmarks/results/Ant-v5); Walker2d at 1M, 3 seeds: IQM 4,592.4 (4,816.6, 4,775.3, 4,185.2), PPO with rl-zoo's
# entry 3,413.6 (benchmarks/results/Walker2d-v5).
Walker2d-v5: *mujoco
Ant-v5: *mujoco
