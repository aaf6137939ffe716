# BipedalWalker-v3, more off-policy reuse: the 10-epoch walker entry (benchmarks/results/BipedalWalker-v3-epochs10)
# with 384 instead of 256 critic updates per 2048-step rollout (0.1875 per env step), paid for by half of PPO's
# epochs (5 instead of 10). Why: the gait was found between 360k and 840k steps across six seeds of the
# 10-epoch entry; the off-policy half is what makes HMFP walk (PPO alone: 110 at 1M), so compute moves from
# PPO's epochs to critic updates. Run by:
#   bash benchmarks/walker_reuse.sh   (seeds 0 and 1 side by side, then seed 2 alone on the machine)
# Result: benchmarks/NOTES.md, "How many off-policy updates and PPO epochs for the walker?": every seed >= 300,
# 74.5-81.0 wall-clock minutes a run (benchmarks/results/BipedalWalker-v3-reuse).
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
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"
