"""The critic variants: DDPG's and TD3's scalar Q-networks, TQC's quantiles; each one's Q target, loss and actor objective."""

import pytest
import torch as th
from models import actor_step, critic_step, filled_model, off_policy_phase, snapshot

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.critics import QuantileQ, ScalarQ, critic_variant


def test_twin_critic_target_is_the_minimum_of_the_two_target_qs(monkeypatch):
    model = filled_model(n_critics=2)
    batch = model.replay_buffer.sample(32)
    low, high = th.full((32, 1), -3.0), th.full((32, 1), 5.0)
    monkeypatch.setattr(model.policy.critic_target, "forward", lambda obs, actions: (high, low))
    target = batch.rewards + (1 - batch.dones) * model.gamma * low  # the smaller of the two
    with th.no_grad():
        expected = sum(th.nn.functional.mse_loss(q, target) for q in model.policy.critic(batch.observations, batch.actions))
    assert critic_step(model, batch) == pytest.approx(expected.item(), rel=1e-6)


@pytest.mark.parametrize("off_policy_gamma", [None, 0.5])
def test_the_q_target_discounts_by_off_policy_gamma_or_else_gamma(monkeypatch, off_policy_gamma):
    model = filled_model(gamma=0.9, off_policy_gamma=off_policy_gamma)
    batch = model.replay_buffer.sample(32)
    next_q = th.full((32, 1), 4.0)
    monkeypatch.setattr(model.policy.critic_target, "forward", lambda obs, actions: (next_q,))
    discount = 0.9 if off_policy_gamma is None else 0.5
    target = batch.rewards + (1 - batch.dones) * discount * next_q
    with th.no_grad():
        expected = th.nn.functional.mse_loss(model.policy.critic(batch.observations, batch.actions)[0], target)
    assert critic_step(model, batch) == pytest.approx(expected.item(), rel=1e-6)
    assert model.q_gamma == discount


def test_target_policy_noise_is_clipped_and_the_action_kept_in_bounds(monkeypatch):
    model = filled_model(target_policy_noise=100.0, target_noise_clip=0.1)
    batch = model.replay_buffer.sample(64)
    seen = []
    forward = model.policy.critic_target.forward
    monkeypatch.setattr(
        model.policy.critic_target, "forward", lambda obs, actions: seen.append(actions) or forward(obs, actions)
    )
    critic_step(model, batch)
    clean = model.policy.target_critic_action(batch.next_observations)
    noisy = seen[0]
    assert (noisy - clean).abs().max() <= 0.1 + 1e-6  # huge noise, clipped to target_noise_clip
    assert (noisy - clean).abs().max() > 0.05  # and it was there
    assert noisy.abs().max() <= 1.0


def quantile_model(**kwargs) -> HMFP:
    """A filled model with a distributional critic: twin networks of 5 quantiles each."""
    kwargs.setdefault("policy_kwargs", dict(n_quantiles=5, net_arch=dict(pi=[16], vf=[16], qf=[32])))
    return filled_model(n_critics=2, **kwargs)


@pytest.mark.parametrize(
    "drop, kept",
    # Network 0's quantiles 0..4, network 1's 10..14, pooled and sorted: dropping 2 per network drops the 2 x 2 = 4
    # highest of the pool (11, 12, 13, 14); dropping none (the Hardcore entry's) keeps all 10.
    [(2, [0.0, 1.0, 2.0, 3.0, 4.0, 10.0]), (0, [0.0, 1.0, 2.0, 3.0, 4.0, 10.0, 11.0, 12.0, 13.0, 14.0])],
)
def test_quantile_critic_target_pools_the_networks_quantiles_and_drops_the_highest(monkeypatch, drop, kept):
    model = quantile_model(top_quantiles_to_drop_per_net=drop, gamma=0.9)
    batch = model.replay_buffer.sample(4)
    next_quantiles = th.stack([th.arange(5.0), th.arange(10.0, 15.0)]).expand(4, 2, 5)
    monkeypatch.setattr(model.policy.critic_target, "forward", lambda obs, actions: next_quantiles)
    kept = th.tensor(kept).expand(4, len(kept))
    target = batch.rewards + (1 - batch.dones) * 0.9 * kept
    with th.no_grad():
        current = model.policy.critic(batch.observations, batch.actions)
        assert current.shape == (4, 2, 5)
        # The quantile Huber loss of each current quantile against every kept target quantile, by hand.
        taus = (th.arange(5.0) + 0.5) / 5
        error = target.unsqueeze(1).unsqueeze(2) - current.unsqueeze(3)  # (batch, nets, quantiles, targets)
        huber = th.where(error.abs() <= 1, 0.5 * error**2, error.abs() - 0.5)
        expected = ((taus.view(1, 1, 5, 1) - (error < 0).float()).abs() * huber).mean()
    assert critic_step(model, batch) == pytest.approx(expected.item(), rel=1e-5)


def test_quantile_critic_actor_step_ascends_the_mean_of_every_networks_quantiles(monkeypatch):
    model = quantile_model()
    batch = model.replay_buffer.sample(16)
    observations = batch.observations
    action = model.policy.critic_action(observations)
    with th.no_grad():
        expected = model.policy.critic(observations, action).mean().item()
    assert actor_step(model, batch)["train/actor_q"] == pytest.approx(expected, rel=1e-5)


def test_quantile_critic_trains_saves_and_loads(tmp_path):
    model = quantile_model(policy_kwargs=dict(n_quantiles=5, critic_layer_norm=True, net_arch=dict(qf=[32])))
    assert model.policy.critic.quantiles_total == 10
    assert [m.normalized_shape for m in model.policy.critic.q_networks[0] if isinstance(m, th.nn.LayerNorm)] == [(32,)]
    before = snapshot(model.policy.critic.parameters())
    off_policy_phase(model, updates=2)
    assert any(not th.equal(old, new) for old, new in zip(before, model.policy.critic.parameters(), strict=True))
    model.save(tmp_path / "model.zip")
    loaded = HMFP.load(tmp_path / "model.zip")
    assert loaded.policy.n_quantiles == 5 and loaded.top_quantiles_to_drop_per_net == 2
    observations = model.replay_buffer.sample(8).observations
    actions = th.zeros((8, 1))
    assert th.equal(loaded.policy.critic(observations, actions), model.policy.critic(observations, actions))


def test_each_critic_variant_is_chosen_by_the_policys_quantiles():
    assert isinstance(critic_variant(None, 2), ScalarQ)
    assert isinstance(critic_variant(5, 2), QuantileQ) and critic_variant(5, 2).top_quantiles_to_drop_per_net == 2
    with pytest.raises(ValueError, match="would drop every one of each network's n_quantiles=5 quantiles"):
        critic_variant(5, 5)
