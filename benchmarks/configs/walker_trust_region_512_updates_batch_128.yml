# BipedalWalker-v3: walker_trust_region_512_updates.yml (the shipped walker entry, a trust region toward a target KL
# of 0.02, 512 off-policy updates per 2048-step rollout) with replay batches of 128 instead of 256: as many critic
# and actor steps, each on half the samples. On the Intel Xeon an update of 128 costs ~0.75x one of 256 (the
# optimiser's and target's passes over the parameters do not shrink with the batch), so a phase costs about what
# 256 updates of 512 cost (walker_trust_region_batch_512.yml): at equal compute, the two ask whether the gait that
# 512 updates of 256 bring ~200k steps sooner comes from the number of steps or from the samples seen. The only
# change to walker_trust_region_512_updates.yml. Run at 500k steps by:
#   bash benchmarks/walker_stability_screen.sh trust-region-512-updates-batch-128 0
# Result: benchmarks/results/BipedalWalker-v3-trust-region-512-updates-batch-128 (see benchmarks/NOTES.md).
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
  off_policy_batch_size: 128
  n_off_policy_updates: 512
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  off_policy_kl_coef: 10.0
  off_policy_target_kl: 0.02
