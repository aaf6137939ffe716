# The paper's appendix values for BipedalWalker-v3 (replication, issue on the paper's tables). Everything
# not listed is HMFP's default, which is the paper's value where the paper gives one and SB3's PPO/DDPG
# default where it does not (docs/replication.md lists those choices).
# Budget: the paper trains 2000 episodes; at the 1600-step time limit that is at most 3.2M env steps.
# Run with --max-episodes 2000 (docs/replication.md). Reached, seed 0: 2000 episodes in 1,326,655 steps, best
# 100-episode training average -75.8 (paper -87.0), final deterministic return -59.2 (benchmarks/results/paper-BipedalWalker-v3);
# Hardcore, seed 0: 2000 episodes in 395,916 steps, best 100-episode average -104.3 (paper +98.3).
BipedalWalker-v3:
  n_timesteps: !!float 3.2e6
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3        # actor (alpha)
  critic_learning_rate: !!float 2e-3 # critic (beta)
  gamma: 0.99
  tau: 0.005
  off_policy_batch_size: 64
  buffer_size: 1000000
  n_off_policy_updates: 64           # off-policy updates per on-policy update
  n_epochs: 10

BipedalWalkerHardcore-v3:
  n_timesteps: !!float 3.2e6
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  critic_learning_rate: !!float 2e-3
  gamma: 0.99
  tau: 0.005
  off_policy_batch_size: 64
  buffer_size: 1000000
  n_off_policy_updates: 64
  n_epochs: 10
