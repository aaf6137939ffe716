# The one body of the screen scripts (walker_stability_screen.sh, hardcore_screen.sh, hardcore_within_3m.sh,
# lunar_lander_screen.sh, mountain_car_screen.sh):
#   variant_screen ENV_ID CONFIG_PREFIX N_TIMESTEPS EVAL_FREQ REFRESH VARIANT SEED...
# runs HMFP on ENV_ID with benchmarks/configs/<CONFIG_PREFIX>_<variant>.yml (dashes in the variant for underscores
# in the file name) into benchmarks/results/<ENV_ID>-<VARIANT>, one run at a time over the seeds given; started
# again, it resumes unfinished runs from their last checkpoint and skips finished ones. A missing VARIANT or SEED,
# or a variant without its config, gets one line naming the calling script and exit status 2.
variant_screen() {
    local env_id=$1 prefix=$2 n_timesteps=$3 eval_freq=$4 refresh=$5
    shift 5
    [ "$#" -ge 2 ] || { echo "usage: $0 VARIANT SEED... (VARIANT: benchmarks/configs/${prefix}_<variant>.yml, dashes for underscores)" >&2; exit 2; }
    local variant=$1
    shift
    local config="benchmarks/configs/${prefix}_${variant//-/_}.yml"
    [ -f "$config" ] || { echo "$0: no config $config for the variant '$variant'" >&2; exit 2; }
    python -m sb3_hmfp.benchmark --env "$env_id" --algos hmfp --seeds "$@" --n-timesteps "$n_timesteps" \
        --eval-freq "$eval_freq" --n-jobs 1 --hmfp-config "$config" \
        --output "benchmarks/results/$env_id-$variant" --refresh "$refresh"
}
