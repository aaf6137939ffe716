# HMFP hyperparameters in rl-baselines3-zoo's format (read by `python -m sb3_hmfp.walker`, and by
# rl-zoo's ExperimentManager through the zoo integration). Every entry says where its values come from.

# Hand-tuned first walker config (not yet swept): PPO part from rl-zoo's PPO entry, smaller rollouts so
# that the replay buffer is refreshed often; TD3-style critic (twin Q, target smoothing) against
# overestimation; 0.125 off-policy updates per env step (0.1875 in session 4, see below).
# Reached: 306.5 +/- 0.7 (deterministic, 50 episodes) after 1M steps, seed 0, 56 min of training
# (benchmarks/results/walker_v1). 3-seed benchmark at 1M (benchmarks/results/BipedalWalker-v3, code before the
# session-2 gradient fix): 303.6, 188.5, 273.4 (100 episodes; IQM 255.2): the gait is found on every seed
# (best evals 298.8-313.6) but held on one only. Candidate with decayed rates: benchmarks/configs/walker_lin.yml.
# With the session-2 fixes, 3 seeds at 1M (benchmarks/results/BipedalWalker-v3-fixed): 260.1, 312.1, 287.0 (IQM 286.4),
# no collapse (every seed's best eval is its last), 52-54 training minutes a run with two runs on the 2 cores.
# Session 4: 384 off-policy updates per rollout instead of 256 and 5 PPO epochs instead of 10
# (benchmarks/configs/walker_reuse.yml), 3 seeds at 1M (benchmarks/results/BipedalWalker-v3-reuse): 304.1, 315.4, 315.8 (IQM 311.8 [304.1, 315.8]), every seed >= 300.
# Costs ~64 training minutes per 1M steps on the session-4 machine (AMD EPYC), ~17% more than 256 updates.
# Session 5 (the entry below): back to 256 updates, keeping the 5 epochs (benchmarks/configs/walker_epochs5.yml),
# 3 seeds at 1M (benchmarks/results/BipedalWalker-v3-epochs5): 313.6, 300.6, 308.0 (IQM 307.4 [300.6, 313.6]), every
# seed >= 300, 56.5-61.7 wall-clock minutes a run with the benchmark's evaluations (~52 training minutes).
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
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"

# Paper appendix values (actor lr 1e-3, critic lr 2e-3) with PPO's defaults for what the paper leaves
# unsaid, shorter rollouts and more off-policy updates (hand-set); quick sanity env.
# Reached: IQM -142.7 [-162.1, -121.2] (100 episodes) after 30k steps, 3 seeds (benchmarks/results/Pendulum-v1).
Pendulum-v1:
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 256
  batch_size: 64
  gamma: 0.98
  learning_rate: !!float 1e-3
  critic_learning_rate: !!float 2e-3
  learning_starts: 1000
  n_off_policy_updates: 256
  off_policy_batch_size: 128

# Hand-set (session 5, not swept): session 4's solved walker entry (benchmarks/configs/walker_reuse.yml: 384
# off-policy updates per 2048-step rollout, 5 PPO epochs, twin 256-256 critics) with a 1M buffer and rl-zoo's
# small PPO Hardcore entropy bonus (0.001); constant rates, so that a run resumed across sessions keeps its schedule. Budget: rl-zoo's PPO one (10M),
# run as far as time allows with `bash benchmarks/run_hardcore.sh` (resumable). Reached: see
# benchmarks/results/BipedalWalkerHardcore-v3 and benchmarks/NOTES.md.
BipedalWalkerHardcore-v3:
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.18
  ent_coef: 0.001
  learning_rate: !!float 3e-4
  actor_learning_rate: !!float 1e-4
  critic_learning_rate: !!float 1e-3
  buffer_size: 1000000
  learning_starts: 10000
  off_policy_batch_size: 256
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  tau: 0.005
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]))"

# Hand-set from rl-zoo's PPO entry (gae_lambda 0.98, n_epochs 4, ent_coef 0.01) with the walker's
# off-policy part; gamma 0.99 (not PPO's 0.999) for the Q target. Budget: rl-zoo's DDPG one.
# Reached: IQM 34.5 [-37.7, 109.9] (100 episodes) after 100k steps, 3 seeds (PPO: -88.5), far from the
# 200 of "solved": benchmarks/results/LunarLanderContinuous-v3. Session 5: the walker's 384 off-policy updates
# per 2048-step rollout and 5 PPO epochs (was 256 and 4): IQM 125.5 [-12.7, 215.9] at 100k (215.9, 173.2, -12.7),
# benchmarks/results/LunarLanderContinuous-v3-reuse (config benchmarks/configs/generalise.yml).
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
  n_off_policy_updates: 384
  n_critics: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]))"

# rl-zoo's tuned PPO entry (gSDE, tiny rollouts) plus 2 off-policy updates per 8-step rollout
# (0.25 per env step). Hand-set. Reached: -2.0 (5 episodes) after 20k steps, seed 0 -- NOT solved (the car
# never found the flag; PPO's entry reaches ~90 in rl-zoo): to be tuned. Run with
# `python -m sb3_hmfp.train --algo hmfp --env MountainCarContinuous-v0 --eval-freq 5000 --eval-episodes 5 --seed 0`
# (6.4 min here: 2,500 tiny PPO updates).
MountainCarContinuous-v0:
  n_timesteps: !!float 20000
  policy: 'MlpPolicy'
  normalize: true
  n_envs: 1
  n_steps: 8
  batch_size: 8
  n_epochs: 10
  gamma: 0.9999
  gae_lambda: 0.9
  learning_rate: !!float 7.77e-05
  ent_coef: 0.00429
  clip_range: 0.1
  max_grad_norm: 5
  vf_coef: 0.19
  use_sde: True
  critic_learning_rate: !!float 1e-3
  learning_starts: 1000
  off_policy_batch_size: 64
  n_off_policy_updates: 2
  policy_kwargs: "dict(log_std_init=-3.29, ortho_init=False)"
