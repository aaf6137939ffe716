#!/usr/bin/env bash
# HMFP on BipedalWalker-v3 with more off-policy reuse (issue on the walker target): 384 off-policy updates per
# 2048-step rollout and 5 PPO epochs, benchmarks/configs/walker_reuse.yml, 3 seeds at 1M steps: seeds 0 and 1
# side by side on the 2 cores, then seed 2 alone on the machine, so that its wall-clock is that of a run with
# the machine to itself (benchmarks/results/BipedalWalker-v3-reuse).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
run() {
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
        --eval-freq 40000 --n-jobs "$#" --hmfp-config benchmarks/configs/walker_reuse.yml \
        --output benchmarks/results/BipedalWalker-v3-reuse --refresh 300
}
run 0 1
run 2
