#!/usr/bin/env bash
# Does a trust region on the DPG step, or LayerNorm in the Q-networks, make the walker solve sooner and keep its
# gait? HMFP on BipedalWalker-v3 with the shipped walker entry plus one change each
# (benchmarks/configs/walker_trust_region.yml: off_policy_kl_coef 10 adapted toward off_policy_target_kl 0.02;
# benchmarks/configs/walker_critic_layer_norm.yml: critic_layer_norm=True), 500k steps, evaluated every 40k steps as
# the shipped entry's own result (benchmarks/results/BipedalWalker-v3-epochs5), against which each is read.
# The two variants run side by side, one run each at a time, over the seeds given (default: 1, the shipped entry's
# slow seed, then 0). Run from the repository root; started again, it resumes unfinished runs and skips finished ones.
set -euo pipefail
[ "$#" -gt 0 ] || set -- 1 0
for variant in trust-region critic-layer-norm; do
    python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 500000 \
        --eval-freq 40000 --n-jobs 1 --hmfp-config "benchmarks/configs/walker_${variant//-/_}.yml" \
        --output "benchmarks/results/BipedalWalker-v3-$variant" --refresh 300 &
done
wait
