# Does HMFP land LunarLanderContinuous-v3 on every seed within 300k env steps? lunar_lander_ppo_gamma_averaged_policy.yml
# (PPO's GAE discounted by 0.999, the Q target by 0.99, acting with the average of the policy) with twice the
# off-policy updates: 768 of 256 per 2048-step rollout (0.375 per env step). Run by
# `bash benchmarks/lunar_lander_screen.sh ppo-gamma-averaged-policy-768-updates SEED...`.
LunarLanderContinuous-v3:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 8
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.999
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
  off_policy_gamma: 0.99
  averaged_policy_tau: 0.1
