#!/usr/bin/env bash
# Which algorithm walks first on this machine: HMFP against rl-zoo's shipped BipedalWalker-v3 configs of PPO, DDPG,
# SAC and TQC (3 seeds each), and TD3 and CrossQ (one seed each), at 60 minutes of training wall-clock per run,
# two runs side by side with one torch thread each (benchmarks/results/BipedalWalker-v3-equal-compute).
# Every run gets the same 5M-step budget, so that the time budget is what ends it. About 18 run-hours in all:
# started again, it resumes unfinished runs from their last checkpoint and skips finished ones.
# Usage, from the repository root:  bash benchmarks/walker_equal_compute.sh
set -euo pipefail
common=(--env BipedalWalker-v3 --n-timesteps 5000000 --time-budget 60 --eval-minutes 5 --eval-freq 50000 --n-jobs 2
    --refresh 300 --output benchmarks/results/BipedalWalker-v3-equal-compute)
# The peers first: their runs do not depend on HMFP's entry. The last command, the table's own, then finds them
# finished and runs HMFP's. After a change of HMFP's shipped entry the benchmark refuses the folder's hmfp_seed* runs
# (each records the entry it trained with): move them away, and this command runs them with the new entry.
python -m sb3_hmfp.benchmark "${common[@]}" --algos ppo tqc sac ddpg --seeds 0 1 2
python -m sb3_hmfp.benchmark "${common[@]}" --algos td3 crossq --seeds 0
python -m sb3_hmfp.benchmark "${common[@]}" --algos hmfp ppo tqc sac ddpg --seeds 0 1 2
