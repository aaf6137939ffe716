# Does HMFP land LunarLanderContinuous-v3 on every seed within 300k env steps? hmfp.yml's Lunar entry with a narrower
# Gaussian: log_std_init -1 (sigma 0.37 of the [-1, 1] action range instead of 1) and no entropy bonus (ent_coef 0,
# so PPO is free to narrow it further), acting with a Polyak average of the policy's weights (averaged_policy_tau
# 0.1). With sigma 1, nearly every training episode of the entry hovers to the 1000-step limit: the lander never
# settles. Run by `bash benchmarks/lunar_lander_screen.sh low-noise-averaged-policy SEED...`.
LunarLanderContinuous-v3:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 8
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.98
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 300000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]))"
  averaged_policy_tau: 0.1
