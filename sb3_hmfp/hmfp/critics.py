"""
The critic variants of HMFP's off-policy step, each owning its Q target, its loss and the actor's objective:
DDPG's and TD3's scalar Q-networks (``ScalarQ``), and TQC's quantile networks (``QuantileQ``).
"""

from typing import Any

import torch as th
from torch.nn import functional as F

from sb3_hmfp.hmfp.losses import quantile_huber_loss


class ScalarQ:
    """One Q-value per network: DDPG's critic (one network), TD3's clipped double-Q (the minimum over several)."""

    def next_q(self, critic_target: th.nn.Module, next_observations: Any, next_actions: th.Tensor) -> th.Tensor:
        """The minimum over the target networks of Q_targ(s', a'), (batch, 1)."""
        next_q = th.cat(critic_target(next_observations, next_actions), dim=1)
        next_q, _ = th.min(next_q, dim=1, keepdim=True)
        return next_q

    def loss(self, current_q: tuple[th.Tensor, ...], target_q: th.Tensor) -> th.Tensor:
        """Paper step 10: the sum over the networks of the mean squared error (Q_phi(s, a) - y)^2."""
        critic_loss = sum(F.mse_loss(q, target_q) for q in current_q)
        assert isinstance(critic_loss, th.Tensor)
        return critic_loss

    def actor_q(self, critic: th.nn.Module, observations: Any, actions: th.Tensor) -> th.Tensor:
        """What the DPG step ascends: the first network's Q(s, mu_theta(s)), (batch, 1)."""
        return critic.q1_forward(observations, actions)


class QuantileQ:
    """
    TQC's distributional critic (Kuznetsov et al. 2020; sb3-contrib's ``TQC.train``): each network outputs quantiles
    of the return, the target pools every target network's quantiles and drops the highest
    ``top_quantiles_to_drop_per_net`` per network, which controls overestimation in place of TD3's minimum.

    :param top_quantiles_to_drop_per_net: the target's quantiles dropped per network
    """

    def __init__(self, top_quantiles_to_drop_per_net: int):
        self.top_quantiles_to_drop_per_net = top_quantiles_to_drop_per_net

    def next_q(self, critic_target: th.nn.Module, next_observations: Any, next_actions: th.Tensor) -> th.Tensor:
        """Every target network's quantiles at (s', a'), pooled and sorted, the highest dropped: (batch, kept)."""
        next_q = critic_target(next_observations, next_actions)
        n_kept = next_q.shape[1] * (next_q.shape[2] - self.top_quantiles_to_drop_per_net)
        next_q, _ = th.sort(next_q.reshape(next_q.shape[0], -1))
        return next_q[:, :n_kept]

    def loss(self, current_q: th.Tensor, target_q: th.Tensor) -> th.Tensor:
        """Each network's quantiles regressed to all kept target quantiles (TQC's quantile Huber loss)."""
        return quantile_huber_loss(current_q, target_q.unsqueeze(1))

    def actor_q(self, critic: th.nn.Module, observations: Any, actions: th.Tensor) -> th.Tensor:
        """What the DPG step ascends: the mean of every network's quantiles at (s, mu_theta(s)), (batch, 1)."""
        return critic(observations, actions).mean(dim=(1, 2)).unsqueeze(1)


def critic_variant(n_quantiles: int | None, top_quantiles_to_drop_per_net: int) -> ScalarQ | QuantileQ:
    """
    The variant for a policy's critic.

    :param n_quantiles: the policy's ``n_quantiles`` (None: scalar Q-networks)
    :param top_quantiles_to_drop_per_net: the algorithm's, used by the quantile critic only
    :raises ValueError: where every quantile of each network would be dropped
    """
    if n_quantiles is None:
        return ScalarQ()
    if top_quantiles_to_drop_per_net >= n_quantiles:
        raise ValueError(
            f"HMFP: top_quantiles_to_drop_per_net={top_quantiles_to_drop_per_net} would drop every one of "
            f"each network's n_quantiles={n_quantiles} quantiles from the Q target: give fewer"
        )
    return QuantileQ(top_quantiles_to_drop_per_net)
