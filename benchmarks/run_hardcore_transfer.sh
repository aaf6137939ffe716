#!/usr/bin/env bash
# HMFP on BipedalWalkerHardcore-v3 started from the shipped BipedalWalker-v3 agent (its weights and VecNormalize
# statistics, sb3_hmfp/data/walker), not from scratch: does a walker that already walks learn the obstacles
# faster? The paper does not say whether its Hardcore agent started from its walker; this measures it.
# Hyperparameters: hyperparams/hmfp.yml's Hardcore entry (rl-zoo loads them over the saved model's; the
# network sizes are the same); an empty 1M replay buffer. rl-zoo's EvalCallback evaluates it every 100k steps
# (10 deterministic episodes, evaluations.npz, best_model.zip) and its checkpoint callback saves the model
# every 100k steps under OUTPUT/hmfp/. Stop it with Ctrl-C (SIGINT): rl-zoo then saves the last model, its
# VecNormalize statistics and the replay buffer, from which `-i` can continue it (the periodic checkpoints
# hold the model only).
# Usage, from the repository root:  bash benchmarks/run_hardcore_transfer.sh [STEPS] [OUTPUT]
set -euo pipefail
steps=${1:-2000000}
output=${2:-runs/hardcore_transfer}
init="$output/init"
# rl-zoo's `-i` reads the statistics from MODEL_DIR/ENV_ID/vecnormalize.pkl: the walker's, filed under Hardcore's name
mkdir -p "$init/BipedalWalkerHardcore-v3"
cp sb3_hmfp/data/walker/hmfp_walker.zip "$init/model.zip"
cp sb3_hmfp/data/walker/vecnormalize.pkl "$init/BipedalWalkerHardcore-v3/vecnormalize.pkl"
python -m sb3_hmfp.train --algo hmfp --env BipedalWalkerHardcore-v3 -i "$init/model.zip" -n "$steps" \
    --eval-freq 100000 --eval-episodes 10 --save-freq 100000 --save-replay-buffer --seed 0 \
    --log-interval -1 -f "$output"
