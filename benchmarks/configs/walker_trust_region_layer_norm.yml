# BipedalWalker-v3: the shipped walker entry (hyperparams/hmfp.yml) with both stabilisers of the screen:
# LayerNorm in the twin Q-networks (walker_critic_layer_norm.yml) and the trust region on the DPG step
# (walker_trust_region.yml: off_policy_kl_coef 10 adapted toward off_policy_target_kl 0.02). Run by:
#   bash benchmarks/walker_stability_screen.sh trust-region-layer-norm 1 0
# Result: benchmarks/results/BipedalWalker-v3-trust-region-layer-norm (see benchmarks/NOTES.md).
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
  policy_kwargs: "dict(log_std_init=-0.5, critic_layer_norm=True, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  off_policy_kl_coef: 10.0
  off_policy_target_kl: 0.02
