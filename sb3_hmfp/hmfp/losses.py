"""The losses and target updates of HMFP's off-policy step: Polyak averaging, the quantile Huber loss, the Gaussians' KL."""

import contextlib
import threading
from collections.abc import Iterable, Iterator
from typing import Any

import torch as th


def polyak_update_foreach(params: Iterable[th.Tensor], target_params: Iterable[th.Tensor], tau: float) -> None:
    """
    SB3's ``polyak_update`` (``target <- (1 - tau) target + tau param``) as one ``torch._foreach_lerp_`` over all
    tensors, as PyTorch's own ``swa_utils.get_ema_multi_avg_fn`` does, instead of two in-place operations per
    tensor: the same average up to float rounding, in about a fifth of the time over the walker's critics.

    :param params: the online parameters
    :param target_params: the target parameters, in the same order, updated in place
    :param tau: the soft update coefficient, in [0, 1]
    """
    params, target_params = list(params), list(target_params)
    if len(params) != len(target_params):
        raise ValueError(f"polyak_update_foreach: {len(params)} parameters but {len(target_params)} targets")
    if params:
        with th.no_grad():
            th._foreach_lerp_(target_params, params, tau)


@contextlib.contextmanager
def frozen_parameters(module: th.nn.Module) -> Iterator[None]:
    """
    Within the block, ``module``'s weights get no gradient: it is differentiated through, not trained (sparing the
    backward pass the weight-gradient products). Each parameter's ``requires_grad`` is restored as it was.
    """
    flags = [(parameter, parameter.requires_grad) for parameter in module.parameters()]
    module.requires_grad_(False)
    try:
        yield
    finally:
        for parameter, flag in flags:
            parameter.requires_grad_(flag)


#: The quantile loss's pairwise temporaries on the CPU, kept between calls (per thread; the last shape only).
_pairwise_workspace = threading.local()
#: Above this many pairs a call allocates its own (its arithmetic outweighs the allocation; nothing large is kept).
_PAIRWISE_WORKSPACE_MAX_NUMEL = 1 << 22


def _pairwise_buffers(shape: th.Size, dtype: th.dtype, device: th.device) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """
    Three tensors of the quantile loss's pairwise shape, on the CPU the same ones from one call to the next. Fresh
    temporaries of that size (~2.4 MB each at batch 256 with 2 x 25 quantiles) are above the C allocator's threshold
    for memory mapped apart, so each call would map them again and fault in their pages. On a GPU, PyTorch's caching
    allocator already reuses memory, and a large call (above ``_PAIRWISE_WORKSPACE_MAX_NUMEL`` pairs) keeps nothing.
    """
    if device.type != "cpu" or th.Size(shape).numel() > _PAIRWISE_WORKSPACE_MAX_NUMEL:
        return tuple(th.empty(shape, dtype=dtype, device=device) for _ in range(3))  # type: ignore[return-value]
    key = (tuple(shape), dtype, device)
    cached = getattr(_pairwise_workspace, "buffers", None)
    if cached is None or cached[0] != key:
        with th.inference_mode(False):  # writable in and out of inference mode, whichever call made them
            cached = (key, tuple(th.empty(shape, dtype=dtype, device=device) for _ in range(3)))
        _pairwise_workspace.buffers = cached
    return cached[1]


class _QuantileHuberLoss(th.autograd.Function):
    """The quantile Huber loss and its gradient with respect to the current quantiles, from one pass (see below)."""

    @staticmethod
    def forward(ctx: Any, current_quantiles: th.Tensor, target_quantiles: th.Tensor) -> th.Tensor:
        n_quantiles = current_quantiles.shape[-1]
        taus = (th.arange(n_quantiles, device=current_quantiles.device, dtype=current_quantiles.dtype) + 0.5) / n_quantiles
        # delta = current - target, (batch, nets, quantiles, targets), split into its parts above and below 0: a pair
        # weighs 1 - tau where the current quantile is above the target, tau where it is below, and the Huber loss
        # and its derivative clip(delta, -1, 1) are the sums of theirs on the two parts. Sums over the targets
        # first, the weights after: no pairwise weight tensor and no comparison, in three reused buffers.
        current, target = current_quantiles.unsqueeze(-1), target_quantiles.unsqueeze(-2)
        shape = th.broadcast_shapes(current.shape, target.shape)
        delta, above, clipped = _pairwise_buffers(shape, th.result_type(current, target), current.device)
        th.sub(current, target, out=delta)
        th.clamp(delta, min=0.0, out=above)
        below = delta.clamp_(max=0.0).neg_()  # max(-delta, 0), over delta (exact, infinities included)
        th.clamp(above, max=1.0, out=clipped)
        grad_above = clipped.sum(dim=-1)
        huber_above = above.sub_(clipped, alpha=0.5).mul_(clipped).sum(dim=-1)  # Huber: c (x - c / 2)
        th.clamp(below, max=1.0, out=clipped)
        grad_below = clipped.sum(dim=-1)
        huber_below = below.sub_(clipped, alpha=0.5).mul_(clipped).sum(dim=-1)
        n_pairs = delta.numel()
        loss = ((1 - taus) * huber_above + taus * huber_below).sum() / n_pairs
        ctx.save_for_backward(((1 - taus) * grad_above - taus * grad_below).div_(n_pairs))
        return loss

    @staticmethod
    @th.autograd.function.once_differentiable
    def backward(ctx: Any, grad_output: th.Tensor) -> tuple[th.Tensor, None]:
        (grad,) = ctx.saved_tensors
        return grad_output * grad, None


def quantile_huber_loss(current_quantiles: th.Tensor, target_quantiles: th.Tensor) -> th.Tensor:
    """
    sb3-contrib's ``quantile_huber_loss(current_quantiles, target_quantiles, sum_over_quantiles=False)`` (TQC's critic
    loss: the mean over every pair of a current and a target quantile of ``|tau - 1{target < current}| *
    huber(target - current)``, with the quantile midpoints ``tau``), the same value and gradient up to float rounding,
    computed in one pass that gives the gradient from the forward pass, sums over the targets before weighting, and
    writes the pairwise numbers into three buffers kept from one call to the next on the CPU: at batch 256 with
    2 networks x 25 quantiles and 46 kept targets, about a sixth of sb3-contrib's CPU time. Only the current quantiles
    get a gradient; the targets are constants.

    :param current_quantiles: (batch, nets, quantiles)
    :param target_quantiles: (batch, 1, targets) or (batch, nets, targets), without gradient
    :return: the scalar loss
    """
    if target_quantiles.requires_grad:
        raise ValueError("quantile_huber_loss: the target quantiles must not require a gradient (they are constants)")
    if current_quantiles.ndim != 3 or target_quantiles.ndim != 3:
        raise ValueError(
            f"quantile_huber_loss: needs (batch, nets, quantiles) and (batch, 1 or nets, targets), got shapes "
            f"{tuple(current_quantiles.shape)} and {tuple(target_quantiles.shape)}"
        )
    return _QuantileHuberLoss.apply(current_quantiles, target_quantiles)


def gaussian_mean_kl(mean: th.Tensor, reference_mean: th.Tensor, log_std: th.Tensor) -> th.Tensor:
    """
    KL(N(reference_mean, sigma^2) || N(mean, sigma^2)) of two diagonal Gaussians of one std, summed over the action's
    dimensions and averaged over the batch: ``sum((mean - reference_mean)^2 / (2 sigma^2))``.

    :param mean: the current means (batch, action dim), with gradient
    :param reference_mean: the reference means, without gradient
    :param log_std: the Gaussians' shared log std (action dim); no gradient reaches it
    :return: the scalar mean KL
    """
    variance = th.exp(2 * log_std.detach())
    return (((mean - reference_mean) ** 2) / (2 * variance)).sum(dim=1).mean()
