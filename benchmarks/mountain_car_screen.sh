#!/usr/bin/env bash
# Does HMFP reach MountainCarContinuous-v0's flag (100-episode mean >= 90) on every seed within 100k env steps? HMFP
# with benchmarks/configs/mountain_car_<variant>.yml (dashes in the variant for underscores in the file name), 100k
# steps, evaluated every 10k steps, into benchmarks/results/MountainCarContinuous-v0-<variant>; one run at a time
# over the seeds given (two of these commands run side by side).
# Usage, from the repository root:  bash benchmarks/mountain_car_screen.sh VARIANT SEED...
# e.g. `bash benchmarks/mountain_car_screen.sh gsde 0 1`. Started again, it resumes unfinished runs and skips
# finished ones.
set -euo pipefail
. "$(dirname "$0")/variant_screen.sh"
variant_screen MountainCarContinuous-v0 mountain_car 100000 10000 60 "$@"
