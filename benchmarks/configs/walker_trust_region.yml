# BipedalWalker-v3: the shipped walker entry (hyperparams/hmfp.yml) plus a trust region on the DPG step,
# off_policy_kl_coef: 10 adapted toward off_policy_target_kl: 0.02 (the actor loss gains coef * KL from the policy that
# PPO's epochs left, same std; 0.02 is the scale of PPO's own approximate KL per update), the only
# change. Screened at 500k steps on seeds 0-2 by:
#   bash benchmarks/walker_stability_screen.sh trust-region 1 0 2
# Result: benchmarks/results/BipedalWalker-v3-trust-region (see benchmarks/NOTES.md).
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
  off_policy_kl_coef: 10.0
  off_policy_target_kl: 0.02
