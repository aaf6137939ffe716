"""
The averaged policy: a Polyak average of the policy's weights, which ``HMFP.predict`` acts with (stochastic weight
averaging in RL, Nikishin et al. 2018). Rollouts and updates stay the policy's own.
"""

import copy
from typing import Any

import torch as th

from sb3_hmfp.hmfp.losses import polyak_update_foreach
from sb3_hmfp.hmfp.policies import HMFPPolicy


def make_averaged_policy(policy: HMFPPolicy) -> HMFPPolicy:
    """A frozen copy of ``policy`` in evaluation mode, to be averaged into."""
    averaged = copy.deepcopy(policy).requires_grad_(False)
    averaged.set_training_mode(False)
    return averaged


def update_averaged_policy(policy: HMFPPolicy, averaged: HMFPPolicy, tau: float) -> None:
    """
    ``averaged <- (1 - tau) averaged + tau policy`` over every weight; buffers (batch-norm statistics) are copied.

    :param policy: the policy being trained
    :param averaged: its average, updated in place
    :param tau: the Polyak coefficient (1: a copy)
    """
    polyak_update_foreach(policy.parameters(), averaged.parameters(), tau)
    with th.no_grad():
        for online, average in zip(policy.buffers(), averaged.buffers(), strict=True):
            average.copy_(online)


def parameters_for(params: dict[str, Any], averaged: HMFPPolicy | None) -> tuple[dict[str, Any], bool]:
    """
    Saved parameters made to fit a model's own averaging: the file's average left out for a model that does not
    average; for one that averages, given parameters saved without an average, its own average kept (to be restarted).

    :param params: the parameter groups as ``get_parameters`` returns them
    :param averaged: the model's averaged policy, or None
    :return: the parameters to set, and whether the model's average must start again from its next update
    """
    params = dict(params)
    if averaged is None:
        params.pop("averaged_policy", None)
        return params, False
    if "averaged_policy" not in params:
        params["averaged_policy"] = averaged.state_dict()
        return params, True
    return params, False
