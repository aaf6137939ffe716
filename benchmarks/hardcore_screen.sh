#!/usr/bin/env bash
# Does a change of HMFP's Hardcore entry get past the stall near -25 (benchmarks/results/BipedalWalkerHardcore-v3)?
# HMFP on BipedalWalkerHardcore-v3 with the variant's config (benchmarks/configs/hardcore_<variant>.yml, dashes in
# the variant for underscores in the file name), 1M steps, evaluated every 100k steps as the shipped entry's own
# run; one run at a time over the seeds given (two of these commands run side by side, one torch thread each).
# Usage, from the repository root:  bash benchmarks/hardcore_screen.sh VARIANT SEED...
# Started again, it resumes unfinished runs from their last checkpoint and skips finished ones.
set -euo pipefail
. "$(dirname "$0")/variant_screen.sh"
variant_screen BipedalWalkerHardcore-v3 hardcore 1000000 100000 600 "$@"
