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
. "$(dirname "$0")/variant_screen.sh"
variant_screen BipedalWalker-v3 walker 500000 40000 300 "$@"
