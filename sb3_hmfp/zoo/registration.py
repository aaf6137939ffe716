"""Register HMFP with rl-zoo's algorithm, sampler and converter tables."""

from typing import Any

from rl_zoo3 import hyperparams_opt, utils

from sb3_hmfp import HMFP
from sb3_hmfp.config import parse_schedule
from sb3_hmfp.zoo.sampler import convert_hmfp_params, sample_hmfp_params

ALGO_NAME = "hmfp"

#: HMFP's own learning rates, which accept rl-zoo's ``lin_<initial value>`` schedules like ``learning_rate``.
SCHEDULE_KEYS = ("actor_learning_rate", "critic_learning_rate")


def preprocess_hmfp_schedules(hyperparams: dict[str, Any]) -> dict[str, Any]:
    """
    Turn ``lin_<x>`` strings of :data:`SCHEDULE_KEYS` into rl-zoo's linear schedules (rl-zoo itself only
    converts ``learning_rate``, ``clip_range``, ``clip_range_vf`` and ``delta_std``).

    :raises ValueError: naming the key when a string value is not ``lin_<number>``
    """
    for key in SCHEDULE_KEYS:
        value = hyperparams.get(key)
        if isinstance(value, str):
            hyperparams[key] = parse_schedule(key, value)
    return hyperparams


def register() -> None:
    """Make ``--algo hmfp`` known to rl-zoo (idempotent)."""
    utils.ALGOS[ALGO_NAME] = HMFP
    hyperparams_opt.HYPERPARAMS_SAMPLER[ALGO_NAME] = sample_hmfp_params
    hyperparams_opt.HYPERPARAMS_CONVERTER[ALGO_NAME] = convert_hmfp_params
