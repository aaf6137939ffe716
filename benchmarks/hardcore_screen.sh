#!/usr/bin/env bash
# Does a change of HMFP's Hardcore entry get past the stall near -25 (benchmarks/results/BipedalWalkerHardcore-v3)?
# HMFP on BipedalWalkerHardcore-v3 with the variant's config (benchmarks/configs/hardcore_<variant>.yml, dashes in
# the variant for underscores in the file name), 1M steps, evaluated every 100k steps as the shipped entry's own
# run; one run at a time over the seeds given (two of these commands run side by side, one torch thread each).
# Usage, from the repository root:  bash benchmarks/hardcore_screen.sh VARIANT SEED...
# Started again, it resumes unfinished runs from their last checkpoint and skips finished ones.
set -euo pipefail
[ "$#" -ge 2 ] || { echo "usage: $0 VARIANT SEED... (VARIANT: benchmarks/configs/hardcore_<variant>.yml, dashes for underscores)" >&2; exit 2; }
variant=$1; shift
config="benchmarks/configs/hardcore_${variant//-/_}.yml"
[ -f "$config" ] || { echo "$0: no config $config for the variant '$variant'" >&2; exit 2; }
python -m sb3_hmfp.benchmark --env BipedalWalkerHardcore-v3 --algos hmfp --seeds "$@" --n-timesteps 1000000 \
    --eval-freq 100000 --n-jobs 1 --hmfp-config "$config" \
    --output "benchmarks/results/BipedalWalkerHardcore-v3-$variant" --refresh 600
