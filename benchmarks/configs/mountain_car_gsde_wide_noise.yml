# Does HMFP reach MountainCarContinuous-v0's flag (>= 90) on every seed within 100k env steps? rl-zoo's PPO entry for
# the env (gSDE exploration, gamma 0.9999, gae_lambda 0.9, clip 0.1, its entropy and value coefficients, normalised
# observations and rewards) on 4 envs of 64-step rollouts, with TD3's critic options and 64 off-policy updates of 256
# per 256-step rollout; wider noise (log_std_init -1: the actions' gSDE noise near the bounds). Run
# by the command of docs/results.md's MountainCarContinuous-v0 section.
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
