#!/usr/bin/env bash
# HMFP on BipedalWalker-v3 with twin 128-128 critics (issue on the walker target),
# benchmarks/configs/walker_small_critic.yml, 3 seeds at 1M steps: seeds 0 and 1 side by side on the 2 cores, then
# seed 2 (with one core to itself; a run alone is no faster than two side by side on this machine)
# (benchmarks/results/BipedalWalker-v3-small-critic; seeds 0 and 1 were stopped at 760k and seed 2 not run).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
run() {
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
        --eval-freq 40000 --n-jobs "$#" --hmfp-config benchmarks/configs/walker_small_critic.yml \
        --output benchmarks/results/BipedalWalker-v3-small-critic --refresh 300
}
run 0 1
run 2
