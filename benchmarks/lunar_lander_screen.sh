#!/usr/bin/env bash
# Does HMFP land LunarLanderContinuous-v3 (100-episode mean >= 250) on every seed within 300k env steps? HMFP with
# benchmarks/configs/lunar_lander_<variant>.yml (dashes in the variant for underscores in the file name), 300k steps,
# evaluated every 20k steps, into benchmarks/results/LunarLanderContinuous-v3-<variant>; one run at a time over the
# seeds given (two of these commands run side by side).
# Usage, from the repository root:  bash benchmarks/lunar_lander_screen.sh VARIANT SEED...
# e.g. `bash benchmarks/lunar_lander_screen.sh td3-critic 0 1`. Started again, it resumes unfinished runs and skips
# finished ones.
set -euo pipefail
. "$(dirname "$0")/variant_screen.sh"
variant_screen LunarLanderContinuous-v3 lunar_lander 300000 20000 60 "$@"
