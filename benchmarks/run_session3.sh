#!/usr/bin/env bash
# Session 3's long runs, two at a time on the 2-core machine (one torch thread each):
#  1. the walker config of hyperparams/hmfp.yml with the session-2 fixes, 3 seeds at 1M steps (issue on the
#     walker target), seeds 0 and 1 side by side, then seed 2;
#  2. the paper-faithful replication (issue on the paper's tables), hyperparams/hmfp_paper.yml, the paper's
#     2000 training episodes (capped at 3.2M steps): seed 0 beside walker seed 2, then seed 2;
#  3. the same on BipedalWalkerHardcore-v3, seed 0, after paper seed 0.
# (As run in session 3, paper seeds were "0 1" and seed 1 was stopped before it began, by hand, for the
# Hardcore run: seed 0's 2000 walker episodes took 1.33M steps, so three seeds and Hardcore did not look
# like fitting; seed 2's took only 0.30M.)
# Run from the repository root; each command resumes its runs if started again.
set -uo pipefail
walker() {
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
        --eval-freq 40000 --n-jobs "$#" --output benchmarks/results/BipedalWalker-v3-fixed --refresh 300
}
paper() {
    local env=$1
    shift
    python -m sb3_hmfp.benchmark --env "$env" --algos hmfp --seeds "$@" --n-timesteps 3200000 \
        --max-episodes 2000 --eval-freq 100000 --n-jobs 1 --hmfp-config hyperparams/hmfp_paper.yml \
        --output "benchmarks/results/paper-$env" --refresh 300
}
walker 0 1
(paper BipedalWalker-v3 0 && paper BipedalWalkerHardcore-v3 0) &
walker 2
paper BipedalWalker-v3 2
wait
