#!/usr/bin/env bash
# Does a trust region on the DPG step, LayerNorm in the Q-networks, or a change of the update under the trust region
# (its target, the number or size of the off-policy updates, decayed rates) make the walker solve sooner and keep its
# gait? HMFP on BipedalWalker-v3 with the shipped walker entry plus the variant's changes
# (benchmarks/configs/walker_<variant>.yml, dashes in the variant for underscores in the file name),
# 500k steps, evaluated every 40k steps as the shipped entry's own result (benchmarks/results/BipedalWalker-v3-epochs5),
# against which each is read; one run at a time over the seeds given (two of these commands run side by side).
# Usage, from the repository root:  bash benchmarks/walker_stability_screen.sh VARIANT SEED...
# e.g. `bash benchmarks/walker_stability_screen.sh critic-layer-norm 1 0 2`. Started again, it resumes unfinished
# runs and skips finished ones.
set -euo pipefail
[ "$#" -ge 2 ] || { echo "usage: $0 VARIANT SEED... (VARIANT: benchmarks/configs/walker_<variant>.yml, dashes for underscores)" >&2; exit 2; }
variant=$1; shift
config="benchmarks/configs/walker_${variant//-/_}.yml"
[ -f "$config" ] || { echo "$0: no config $config for the variant '$variant'" >&2; exit 2; }
python -m sb3_hmfp.benchmark --env BipedalWalker-v3 --algos hmfp --seeds "$@" --n-timesteps 500000 \
    --eval-freq 40000 --n-jobs 1 --hmfp-config "$config" \
    --output "benchmarks/results/BipedalWalker-v3-$variant" --refresh 300
