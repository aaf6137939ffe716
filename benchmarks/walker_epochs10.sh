#!/usr/bin/env bash
# HMFP on BipedalWalker-v3 with 10 PPO epochs and 256 off-policy updates per 2048-step rollout, 3 seeds at 1M
# steps (issue on the walker target): seeds 0 and 1 side by side on the 2 cores, then seed 2
# (benchmarks/results/BipedalWalker-v3-epochs10). These are the values of hyperparams/hmfp.yml's walker
# entry as of commit dbbde90 (then hyperparams/hmfp.yml; the entry has 5 PPO epochs now), so run these commands
# in a checkout of dbbde90 to reproduce the folder (its seeds 0 and 1 ran at dbbde90, seed 2 at f450b0e).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
walker() {
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
        --eval-freq 40000 --n-jobs "$#" --output benchmarks/results/BipedalWalker-v3-epochs10 --refresh 300
}
walker 0 1
walker 2
