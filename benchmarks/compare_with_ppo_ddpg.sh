#!/usr/bin/env bash
# HMFP beside SB3's PPO and DDPG (rl-zoo's configs) at equal env steps, 3 seeds, one queue per core:
#   lunar:  LunarLanderContinuous-v3, HMFP and PPO at 100k steps, DDPG at 50k
#           (benchmarks/results/LunarLanderContinuous-v3);
#   walker: BipedalWalker-v3, HMFP and PPO at 200k steps, extended to 1M, and DDPG at 40k
#           (benchmarks/results/BipedalWalker-v3).
# DDPG costs ~40-60 env steps/s here once learning starts, so it runs a smaller budget in the same folder and
# the report compares all algorithms at the step count every run reached. Each command resumes its runs
# (a larger budget extends them from their checkpoints) and skips finished ones.
# Usage, from anywhere:  bash benchmarks/compare_with_ppo_ddpg.sh lunar|walker
set -euo pipefail
cd "$(dirname "$0")/.."
queue=${1:?usage: compare_with_ppo_ddpg.sh lunar|walker}
if [ "$queue" = lunar ]; then
    python -m sb3_hmfp.benchmark --env LunarLanderContinuous-v3 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 100000 \
        --eval-freq 20000 --n-jobs 1 --output benchmarks/results/LunarLanderContinuous-v3
    python -m sb3_hmfp.benchmark --env LunarLanderContinuous-v3 --algos ddpg --seeds 0 1 2 --n-timesteps 50000 \
        --eval-freq 20000 --n-jobs 1 --output benchmarks/results/LunarLanderContinuous-v3
else
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 200000 \
        --eval-freq 40000 --n-jobs 1 --output benchmarks/results/BipedalWalker-v3
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 1000000 \
        --eval-freq 40000 --n-jobs 2 --output benchmarks/results/BipedalWalker-v3
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos ddpg --seeds 0 1 2 --n-timesteps 40000 \
        --eval-freq 40000 --n-jobs 1 --output benchmarks/results/BipedalWalker-v3
fi
