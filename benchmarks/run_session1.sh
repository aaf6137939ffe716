#!/usr/bin/env bash
# The benchmark commands of the first session, in the order they ran (two queues, one per core).
# Budgets: DDPG costs ~50 env steps/s here once learning starts, so it runs a smaller budget in the
# same folder and the report compares all algorithms at the step count every run reached.
set -euo pipefail
cd "$(dirname "$0")/.."
queue=${1:?usage: run_session1.sh lunar|walker}
if [ "$queue" = lunar ]; then
    python -m sb3_hmfp.benchmark --env LunarLanderContinuous-v3 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 100000 \
        --eval-freq 20000 --n-jobs 1 --output benchmarks/results/LunarLanderContinuous-v3
    python -m sb3_hmfp.benchmark --env LunarLanderContinuous-v3 --algos ddpg --seeds 0 1 2 --n-timesteps 50000 \
        --eval-freq 20000 --n-jobs 1 --output benchmarks/results/LunarLanderContinuous-v3
else
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 200000 \
        --eval-freq 40000 --n-jobs 1 --output benchmarks/results/BipedalWalker-v3
    # Not run in the first session (it did not fit): DDPG on the walker at a matched budget, e.g.
    # python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos ddpg --seeds 0 1 2 --n-timesteps 40000 \
    #     --eval-freq 40000 --n-jobs 1 --output benchmarks/results/BipedalWalker-v3
fi
