# The paper's appendix values (replication, issue on the paper's tables; docs/replication.md). Keys not listed take
# HMFP's defaults: the paper's value where it gives one, SB3's PPO/DDPG default where it does not. Run with
# --max-episodes 2000, the paper's budget (at most 3.2M steps at the 1600-step time limit).

# The appendix's BipedalWalker-v3 values; seeds 0 and 2 at 2000 episodes: benchmarks/results/paper-BipedalWalker-v3
# (best 100-episode training averages -75.8 and -102.6; paper -87.0).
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

# The same values on Hardcore; seed 0 at 2000 episodes: benchmarks/results/paper-BipedalWalkerHardcore-v3
# (best 100-episode training average -104.3; paper +98.3).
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
