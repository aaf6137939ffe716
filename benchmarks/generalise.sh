#!/usr/bin/env bash
# Do the walker's settings generalise? (issue on the walker target): the walker's settings on Pendulum-v1 and
# LunarLanderContinuous-v3 (benchmarks/configs/generalise.yml), 3 seeds each at the budgets of the committed
# results they are compared with, one run at a time, leaving the other core free
# (benchmarks/results/Pendulum-v1-td3 and benchmarks/results/LunarLanderContinuous-v3-reuse).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
python -m sb3_hmfp.benchmark --env Pendulum-v1 --algos hmfp --seeds 0 1 2 --n-timesteps 30000 --eval-freq 2500 \
    --n-jobs 1 --hmfp-config benchmarks/configs/generalise.yml --output benchmarks/results/Pendulum-v1-td3
python -m sb3_hmfp.benchmark --env LunarLanderContinuous-v3 --algos hmfp --seeds 0 1 2 --n-timesteps 100000 \
    --eval-freq 20000 --n-jobs 1 --hmfp-config benchmarks/configs/generalise.yml \
    --output benchmarks/results/LunarLanderContinuous-v3-reuse
