"""
The trust region on HMFP's DPG step: a KL penalty that keeps the off-policy actor steps near the policy PPO's clipped
epochs left, with a coefficient adapted toward a target KL as PPO's adaptive KL penalty does.
"""

import copy
from typing import Any

import torch as th

from sb3_hmfp.hmfp.losses import gaussian_mean_kl

#: The range the adaptive coefficient stays in, so that it neither vanishes nor overflows.
KL_COEF_BOUNDS = (1e-8, 1e8)


class DPGTrustRegion:
    """
    One off-policy phase's trust region: ``KL(pi_ref(.|s) || pi_theta(.|s))`` over a replay batch, where ``pi_ref`` is
    the actor as the phase began, frozen, and both Gaussians have the policy's current ``log_std``.

    :param actor: the online deterministic actor mu_theta (its reference copy is taken now)
    """

    def __init__(self, actor: th.nn.Module):
        self.reference = copy.deepcopy(actor).requires_grad_(False)

    def kl(self, observations: Any, mean: th.Tensor, log_std: th.Tensor) -> th.Tensor:
        """The batch's mean KL from the reference to the Gaussian of mean ``mean`` (with gradient to ``mean``)."""
        with th.no_grad():
            reference_mean = self.reference(observations)
        return gaussian_mean_kl(mean, reference_mean, log_std)


def adapted_kl_coef(kl_coef: float, mean_kl: float, target_kl: float | None) -> float:
    """
    The coefficient for the next phase: doubled when the phase's mean KL exceeded 1.5 times the target, halved when
    it stayed under the target / 1.5, within ``KL_COEF_BOUNDS``; unchanged without a target.

    :param kl_coef: this phase's coefficient
    :param mean_kl: this phase's mean KL
    :param target_kl: the target (None: a fixed coefficient)
    """
    if target_kl is None:
        return kl_coef
    if mean_kl > 1.5 * target_kl:
        return min(kl_coef * 2.0, KL_COEF_BOUNDS[1])
    if mean_kl < target_kl / 1.5:
        return max(kl_coef / 2.0, KL_COEF_BOUNDS[0])
    return kl_coef
