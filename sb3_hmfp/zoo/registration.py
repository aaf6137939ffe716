"""Register HMFP with rl-zoo's algorithm, sampler and converter tables."""

from rl_zoo3 import hyperparams_opt, utils

from sb3_hmfp import HMFP
from sb3_hmfp.zoo.sampler import convert_hmfp_params, sample_hmfp_params

ALGO_NAME = "hmfp"


def register() -> None:
    """Make ``--algo hmfp`` known to rl-zoo (idempotent)."""
    utils.ALGOS[ALGO_NAME] = HMFP
    hyperparams_opt.HYPERPARAMS_SAMPLER[ALGO_NAME] = sample_hmfp_params
    hyperparams_opt.HYPERPARAMS_CONVERTER[ALGO_NAME] = convert_hmfp_params
