# HMFP hyperparameters in rl-baselines3-zoo's format (read by `python -m sb3_hmfp.walker`, and by
# rl-zoo's ExperimentManager through the zoo integration). Every entry says where its values come from.

# Hand-tuned first walker config (not yet swept): PPO part from rl-zoo's PPO entry, smaller rollouts so
# that the replay buffer is refreshed often; TD3-style critic (twin Q, target smoothing) against
# overestimation; 0.125 off-policy updates per env step.  Results: benchmarks/NOTES.md.
BipedalWalker-v3:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  n_epochs: 10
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

# Paper appendix values with PPO's defaults for what the paper leaves unsaid; quick sanity env.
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
