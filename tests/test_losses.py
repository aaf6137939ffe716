"""The losses and target updates of the off-policy step: Polyak averaging, the quantile Huber loss, the KL, frozen critics."""

import platform

import pytest
import torch as th
from sb3_contrib.common.utils import quantile_huber_loss as sb3_contrib_loss
from stable_baselines3.common.utils import polyak_update

from sb3_hmfp.hmfp.losses import (
    _pairwise_buffers,
    frozen_parameters,
    gaussian_mean_kl,
    polyak_update_foreach,
    quantile_huber_loss,
)


def test_polyak_update_foreach_is_sb3s_polyak_update():
    online = [th.randn(3, 4), th.randn(5)]
    target = [th.randn(3, 4), th.randn(5)]
    expected = [t.clone() for t in target]
    polyak_update(online, expected, 0.05)
    polyak_update_foreach(online, target, 0.05)
    for a, b in zip(target, expected):
        th.testing.assert_close(a, b, rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="2 parameters but 1 targets"):
        polyak_update_foreach(online, target[:1], 0.05)


@pytest.mark.parametrize("target_nets", [1, 2])
def test_quantile_huber_loss_is_sb3_contribs_in_value_and_gradient(target_nets):
    generator = th.Generator().manual_seed(0)
    current = (2 * th.randn(16, 2, 5, generator=generator, dtype=th.float64)).requires_grad_()
    target = 2 * th.randn(16, target_nets, 7, generator=generator, dtype=th.float64)  # |delta| on both sides of 1
    expected = sb3_contrib_loss(current, target, sum_over_quantiles=False)
    (expected_grad,) = th.autograd.grad(expected, current)
    inputs = current.detach().clone(), target.clone()
    loss = quantile_huber_loss(current, target)
    (grad,) = th.autograd.grad(3.0 * loss, current)
    # sb3-contrib's midpoints tau are float32 whatever the quantiles' dtype: equal to its rounding.
    assert loss.item() == pytest.approx(expected.item(), rel=1e-7)
    assert th.allclose(grad, 3.0 * expected_grad, rtol=1e-6, atol=1e-9)
    assert th.equal(current, inputs[0]) and th.equal(target, inputs[1])  # computed without writing into its inputs
    with pytest.raises(ValueError, match="must not require a gradient"):
        quantile_huber_loss(current, target.requires_grad_())


def test_quantile_huber_loss_keeps_its_pairwise_buffers_and_each_result_its_own():
    generator = th.Generator().manual_seed(0)
    # Batch 256, 2 x 25 quantiles, 46 kept targets: fresh pairwise temporaries of this size would be mapped and
    # faulted in anew at every call with glibc's allocator.
    current = th.randn(256, 2, 25, generator=generator).requires_grad_()
    target = 3 * th.randn(256, 1, 46, generator=generator)
    shape, float32, cpu = th.Size([256, 2, 25, 46]), th.float32, th.device("cpu")
    assert all(a is b for a, b in zip(_pairwise_buffers(shape, float32, cpu), _pairwise_buffers(shape, float32, cpu)))
    if platform.system() == "Linux" and platform.libc_ver()[0] == "glibc":
        import resource

        for _ in range(3):
            quantile_huber_loss(current, target).backward()
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(20):
            quantile_huber_loss(current, target).backward()
        assert (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 20 < 100
    # Losses differentiated after later calls of the same shape wrote into the same buffers, and after a call of
    # another shape: each value and gradient is still its own.
    small = th.randn(4, 2, 3, generator=generator).requires_grad_()
    small_target = th.randn(4, 2, 5, generator=generator)
    first = quantile_huber_loss(current, target)
    quantile_huber_loss(current, 2 * target)
    second = quantile_huber_loss(small, small_target)
    quantile_huber_loss(small, -small_target)
    for quantiles, targets, loss in ((current, target, first), (small, small_target, second)):
        expected = sb3_contrib_loss(quantiles, targets, sum_over_quantiles=False)
        (grad,), (expected_grad,) = th.autograd.grad(loss, quantiles), th.autograd.grad(expected, quantiles)
        assert loss.item() == pytest.approx(expected.item(), rel=1e-5)
        assert th.allclose(grad, expected_grad, rtol=1e-4, atol=1e-9)


def test_quantile_huber_loss_after_a_call_in_inference_mode_and_with_infinite_differences():
    # Buffers first made under inference mode are still written to outside it (a diagnostic, then training).
    with th.inference_mode():
        quantile_huber_loss(th.randn(4, 2, 3), th.randn(4, 1, 5))
    current = th.randn(4, 2, 3).requires_grad_()
    quantile_huber_loss(current, th.randn(4, 1, 5)).backward()
    assert current.grad is not None and th.isfinite(current.grad).all()
    # An infinite difference gives an infinite loss, as sb3-contrib's does, not inf - inf.
    inf = float("inf")
    assert quantile_huber_loss(th.tensor([[[inf, 0.0]]]), th.tensor([[[0.0, 1.0]]])).item() == inf
    assert quantile_huber_loss(th.tensor([[[-inf, 0.0]]]), th.tensor([[[0.0, 1.0]]])).item() == inf


def test_frozen_parameters_give_no_weight_gradient_and_restore_each_flag():
    module = th.nn.Sequential(th.nn.Linear(3, 4), th.nn.Linear(4, 1))
    module[0].bias.requires_grad_(False)  # a user's choice, restored as it was
    inputs = th.randn(5, 3, requires_grad=True)
    with frozen_parameters(module):
        module(inputs).sum().backward()
    assert all(parameter.grad is None for parameter in module.parameters())
    assert inputs.grad is not None  # differentiated through
    assert [parameter.requires_grad for parameter in module.parameters()] == [True, False, True, True]


def test_gaussian_mean_kl_is_the_kl_of_two_gaussians_of_one_std():
    mean = th.tensor([[0.5, -1.0], [0.0, 2.0]], requires_grad=True)
    reference = th.tensor([[0.0, 0.0], [1.0, 2.0]])
    log_std = th.tensor([0.0, 0.6931472], requires_grad=True)  # std 1 and 2
    kl = gaussian_mean_kl(mean, reference, log_std)
    expected = th.distributions.kl_divergence(
        th.distributions.Normal(reference, th.exp(log_std.detach())),
        th.distributions.Normal(mean.detach(), th.exp(log_std.detach())),
    )
    assert kl.item() == pytest.approx(expected.sum(dim=1).mean().item(), rel=1e-6)
    kl.backward()
    assert log_std.grad is None and th.allclose(mean.grad, (mean.detach() - reference) / th.exp(2 * log_std.detach()) / 2)
