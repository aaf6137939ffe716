# Does acting with an average of the policy's weights stop the walker's falls? BipedalWalker-v3: 256 off-policy updates
# of batch 512 per 2048-step rollout under the trust region toward a target KL of 0.02, the Q target discounted by
# 0.98, tau 0.02, and the deployed policy a Polyak average of the policy's weights, stepped by 0.1 after each
# rollout's updates (averaged_policy_tau). hyperparams/hmfp.yml's BipedalWalker-v3 entry is this entry at 500k steps.
# Run at 500k steps by the command of docs/results.md's BipedalWalker-v3 section; result:
# benchmarks/results/BipedalWalker-v3-trust-region-batch-512-zoo-critic-averaged-policy.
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
  off_policy_batch_size: 512
  n_off_policy_updates: 256
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.02
  off_policy_gamma: 0.98
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
  off_policy_kl_coef: 10.0
  off_policy_target_kl: 0.02
  averaged_policy_tau: 0.1
