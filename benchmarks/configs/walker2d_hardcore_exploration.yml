# Does HMFP's Walker2d-v5 entry need more exploration to keep up with PPO? hmfp.yml's Walker2d entry (the HalfCheetah
# entry, trust region on the DPG step included) with the exploration of hmfp.yml's BipedalWalkerHardcore-v3 entry: a
# wider starting Gaussian (log_std_init -0.5 of -1.0, a standard deviation of 0.61 of 0.37) kept from collapsing by an
# entropy bonus (ent_coef 0.001 of 0), 300k steps. Run by the benchmark command in benchmarks/NOTES.md under the
# question of which change keeps HMFP up with PPO on Walker2d-v5.
Walker2d-v5:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.001
  learning_rate: 0.0003
  actor_learning_rate: 0.0001
  critic_learning_rate: 0.001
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
  policy_kwargs: dict(log_std_init=-0.5, net_arch=dict(pi=[256, 256], vf=[256, 256],
    qf=[256, 256]))
  averaged_policy_tau: 0.1
  dpg_kl_coef: 10.0
  dpg_target_kl: 0.02
