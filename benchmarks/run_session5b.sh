#!/usr/bin/env bash
# Session 5's second walker candidate (issue on the walker target): benchmarks/configs/walker_epochs5.yml
# (session 3's config with 5 PPO epochs instead of 10), seeds 0 and 1 side by side at 1M steps; seed 2 when
# time allows (`bash benchmarks/run_session5b.sh 2`).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
[ "$#" -gt 0 ] || set -- 0 1
python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
    --eval-freq 40000 --n-jobs "$#" --hmfp-config benchmarks/configs/walker_epochs5.yml \
    --output benchmarks/results/BipedalWalker-v3-epochs5 --refresh 300
