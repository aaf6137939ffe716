#!/usr/bin/env bash
# HMFP on BipedalWalker-v3 with 5 PPO epochs and 256 off-policy updates per 2048-step rollout (issue on the
# walker target): benchmarks/configs/walker_epochs5.yml (the 10-epoch config of
# benchmarks/results/BipedalWalker-v3-epochs10 with 5 PPO epochs), 1M steps, the seeds given (default: 0 and 1,
# side by side); `bash benchmarks/walker_epochs5.sh 2` adds seed 2 (benchmarks/results/BipedalWalker-v3-epochs5).
# Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
[ "$#" -gt 0 ] || set -- 0 1
python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
    --eval-freq 40000 --n-jobs "$#" --hmfp-config benchmarks/configs/walker_epochs5.yml \
    --output benchmarks/results/BipedalWalker-v3-epochs5 --refresh 300
