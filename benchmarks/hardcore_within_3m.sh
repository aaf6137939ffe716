#!/usr/bin/env bash
# Does a Hardcore variant that got past the stall in its 1M screen (benchmarks/hardcore_screen.sh) reach +100 over
# 100 episodes within 3M env steps, the Hardcore target's budget? The screen's runs continued to 3M steps
# (benchmarks/configs/hardcore_<variant>.yml, dashes in the variant for underscores in the file name), into the
# screen's own folder benchmarks/results/BipedalWalkerHardcore-v3-<VARIANT>: a run finished at 1M resumes from its
# last checkpoint (on the machine that holds it: checkpoints are git-ignored, and without one the benchmark refuses
# rather than start again over the committed results), a seed without a run starts from scratch; evaluated every
# 100k steps, then 100 episodes each of the last and the best model. One run at a time over the seeds given (two
# of these commands run side by side).
# Usage, from the repository root:  bash benchmarks/hardcore_within_3m.sh VARIANT SEED...
set -euo pipefail
. "$(dirname "$0")/variant_screen.sh"
variant_screen BipedalWalkerHardcore-v3 hardcore 3000000 100000 600 "$@"
