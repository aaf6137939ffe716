#!/usr/bin/env bash
# HMFP on BipedalWalkerHardcore-v3 (issue on the walker target): hyperparams/hmfp.yml's Hardcore entry at its 10M
# budget, one run per seed given (default: seed 0), checkpointed every 100k steps. It is meant to be stopped
# and started again: started again, it resumes from the last checkpoint (model, replay buffer,
# VecNormalize statistics) and skips finished runs; report.md shows unfinished runs' curves so far.
# Usage, from the repository root:  bash benchmarks/run_hardcore.sh [SEED ...]
set -euo pipefail
seeds=("${@:-0}")
python -m sb3_hmfp.benchmark --env BipedalWalkerHardcore-v3 --algos hmfp --seeds "${seeds[@]}" \
    --n-timesteps 10000000 --eval-freq 100000 --n-jobs "${#seeds[@]}" \
    --output benchmarks/results/BipedalWalkerHardcore-v3 --refresh 600
