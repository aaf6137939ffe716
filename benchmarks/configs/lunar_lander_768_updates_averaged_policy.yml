# Does HMFP land LunarLanderContinuous-v3 on every seed within 300k env steps? hmfp.yml's Lunar entry with twice the
# off-policy updates (768 of 256 per 2048-step rollout, 0.375 per env step), acting with a Polyak average of the
# policy's weights (averaged_policy_tau 0.1). Run by
# the command of docs/results.md's LunarLanderContinuous-v3 section.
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
