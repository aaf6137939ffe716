#!/usr/bin/env bash
# The paper-faithful replication (issue on the paper's tables): hyperparams/hmfp_paper.yml under the
# benchmark protocol with the paper's budget of 2000 training episodes (capped at 3.2M steps), two runs at a
# time on the 2-core machine (one torch thread each): BipedalWalker-v3 seed 0 then BipedalWalkerHardcore-v3
# seed 0 on one core, BipedalWalker-v3 seed 2 on the other (benchmarks/results/paper-BipedalWalker-v3 and
# benchmarks/results/paper-BipedalWalkerHardcore-v3). The walker folder holds seeds 0 and 2; its meta.json
# records the commands as they ran (`--seeds 0 1`, seed 1 stopped before it began, then `--seeds 2`).
# Run from the repository root; each command resumes its runs if started again.
set -uo pipefail
paper() {
    local env=$1
    shift
    python -m sb3_hmfp.benchmark --env "$env" --algos hmfp --seeds "$@" --n-timesteps 3200000 \
        --max-episodes 2000 --eval-freq 100000 --n-jobs 1 --hmfp-config hyperparams/hmfp_paper.yml \
        --output "benchmarks/results/paper-$env" --refresh 300
}
(paper BipedalWalker-v3 0 && paper BipedalWalkerHardcore-v3 0) &
paper BipedalWalker-v3 2
wait
