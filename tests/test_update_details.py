"""What each option of the off-policy update computes, and the SB3 plumbing around it (save/load variants, set_env, modes)."""

import copy
import platform

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import polyak_update
from test_updates import filled_model, snapshot

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.hmfp import polyak_update_foreach
from sb3_hmfp.hmfp.policies import HMFPPolicy


def test_twin_critic_target_is_the_minimum_of_the_two_target_qs(monkeypatch):
    model = filled_model(n_critics=2)
    batch = model.replay_buffer.sample(32)
    low, high = th.full((32, 1), -3.0), th.full((32, 1), 5.0)
    monkeypatch.setattr(model.policy.critic_target, "forward", lambda obs, actions: (high, low))
    target = batch.rewards + (1 - batch.dones) * model.gamma * low  # the smaller of the two
    with th.no_grad():
        expected = sum(th.nn.functional.mse_loss(q, target) for q in model.policy.critic(batch.observations, batch.actions))
    assert model._update_critic(batch) == pytest.approx(expected.item(), rel=1e-6)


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
    assert model._update_critic(batch) == pytest.approx(expected.item(), rel=1e-6)
    assert model.q_gamma == discount


def test_target_policy_noise_is_clipped_and_the_action_kept_in_bounds(monkeypatch):
    model = filled_model(target_policy_noise=100.0, target_noise_clip=0.1)
    batch = model.replay_buffer.sample(64)
    seen = []
    forward = model.policy.critic_target.forward
    monkeypatch.setattr(
        model.policy.critic_target, "forward", lambda obs, actions: seen.append(actions) or forward(obs, actions)
    )
    model._update_critic(batch)
    clean = model.policy.target_critic_action(batch.next_observations)
    noisy = seen[0]
    assert (noisy - clean).abs().max() <= 0.1 + 1e-6  # huge noise, clipped to target_noise_clip
    assert (noisy - clean).abs().max() > 0.05  # and it was there
    assert noisy.abs().max() <= 1.0


def total_grad_norm(parameters) -> float:
    return float(th.norm(th.stack([p.grad.norm() for p in parameters if p.grad is not None])))


def test_off_policy_max_grad_norm_clips_both_steps():
    model = filled_model(off_policy_max_grad_norm=1e-3)
    batch = model.replay_buffer.sample(32)
    model._update_critic(batch)
    assert total_grad_norm(model.policy.critic.parameters()) <= 1e-3 * (1 + 1e-4)
    model._update_actor(batch.observations)
    assert total_grad_norm(model.policy.deterministic_actor_parameters()) <= 1e-3 * (1 + 1e-4)
    unclipped = filled_model()
    unclipped._update_critic(unclipped.replay_buffer.sample(32))
    assert total_grad_norm(unclipped.policy.critic.parameters()) > 1e-3  # so the bound above did something


def test_learning_rate_schedules_reach_the_off_policy_optimisers():
    model = filled_model(
        actor_learning_rate=lambda progress: 1e-3 * progress, critic_learning_rate=lambda progress: 4e-3 * progress
    )
    model.n_off_policy_updates = 2
    model._current_progress_remaining = 0.25
    model._train_off_policy()
    assert model.policy.actor_optimizer.param_groups[0]["lr"] == pytest.approx(2.5e-4)
    assert model.policy.critic.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)


@pytest.mark.parametrize("mu_bound", ["tanh", "none"])
def test_mu_bound_decides_the_action_the_actor_step_asks_q_about(mu_bound, monkeypatch):
    model = filled_model(mu_bound=mu_bound)
    observations = model.replay_buffer.sample(32).observations
    # Push the actor's mean out of bounds, so that the bounds make a difference.
    with th.no_grad():
        model.policy.action_net.bias.fill_(5.0)
    seen = []
    q1 = model.policy.critic.q1_forward
    monkeypatch.setattr(
        model.policy.critic, "q1_forward", lambda obs, actions: seen.append(actions.detach()) or q1(obs, actions)
    )
    model._update_actor(observations)
    with th.no_grad():
        scaled = model.policy._mean_to_critic_scale(model.policy._online_deterministic_actor()(observations))
    # (the step moved the actor a little since; compare with a tolerance)
    expected = th.tanh(scaled) if mu_bound == "tanh" else scaled
    assert th.allclose(seen[0], expected, atol=0.05)
    assert bool(seen[0].abs().max() > 1.0) == (mu_bound == "none")


def test_policy_alone_saves_and_loads(tmp_path):
    model = filled_model(n_critics=2)
    model.policy.save(tmp_path / "policy.pth")
    policy = HMFPPolicy.load(tmp_path / "policy.pth")
    observations = np.stack([model.observation_space.sample() for _ in range(4)])
    np.testing.assert_allclose(
        policy.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )
    assert len(policy.critic.q_networks) == 2
    for online, loaded in zip(model.policy.critic_target.parameters(), policy.critic_target.parameters()):
        assert th.equal(online, loaded)


def test_set_env_keeps_the_replay_buffer_and_trains_on():
    model = filled_model(n_off_policy_updates=2)
    stored = model.replay_buffer.size()
    model.set_env(make_vec_env("Pendulum-v1", n_envs=2, seed=7))
    model.learn(128, reset_num_timesteps=False)
    assert model.replay_buffer.size() == stored + 64  # the old transitions are kept, the new env's added


def test_save_exclude_and_include(tmp_path):
    model = filled_model(learning_starts=7)
    model.save(tmp_path / "excluded.zip", exclude=["learning_starts"])
    assert HMFP.load(tmp_path / "excluded.zip").learning_starts == 1000  # the constructor's default
    model.save(tmp_path / "included.zip", include=["_n_off_policy_updates"])
    assert HMFP.load(tmp_path / "included.zip").learning_starts == 7


class ModeRecorder(th.nn.Module):
    """A dropout layer that records, per module that owns it, whether it ran in training mode."""

    def __init__(self, name: str, record: dict):
        super().__init__()
        self.name, self.record, self.dropout = name, record, th.nn.Dropout(0.1)

    def forward(self, x):
        self.record.setdefault(self.name, set()).add(self.training)
        return self.dropout(x)


def test_online_networks_train_and_targets_evaluate_in_the_off_policy_update():
    model = filled_model(n_off_policy_updates=0)
    record: dict = {}
    model.policy.critic.q_networks[0].insert(0, ModeRecorder("critic", record))
    model.policy.critic_target.q_networks[0].insert(0, ModeRecorder("critic_target", record))
    model.policy.actor_target.policy_net.insert(0, ModeRecorder("actor_target", record))
    model.policy.mlp_extractor.policy_net.insert(0, ModeRecorder("actor", record))
    model.policy.set_training_mode(False)
    model.n_off_policy_updates = 2
    model._train_off_policy()
    assert record == {"critic": {True}, "critic_target": {False}, "actor_target": {False}, "actor": {True}}


def test_the_off_policy_optimisers_take_ppos_optimiser_settings():
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    policy = HMFP("MlpPolicy", env, n_steps=64, batch_size=64).policy
    optimisers = [policy.optimizer, policy.critic.optimizer, policy.actor_optimizer]
    assert [o.defaults["eps"] for o in optimisers] == [1e-5] * 3  # SB3's ActorCriticPolicy default, documented
    tuned = HMFP("MlpPolicy", env, n_steps=64, batch_size=64, policy_kwargs=dict(optimizer_kwargs=dict(eps=1e-8)))
    policy = tuned.policy
    assert [o.defaults["eps"] for o in (policy.optimizer, policy.critic.optimizer, policy.actor_optimizer)] == [1e-8] * 3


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


def test_trust_region_gradient_is_the_kl_to_the_reference_policy():
    model = filled_model(off_policy_kl_coef=1.0)
    policy = model.policy
    observations = model.replay_buffer.sample(32).observations
    reference = copy.deepcopy(policy._online_deterministic_actor()).requires_grad_(False)
    with th.no_grad():
        for parameter in policy.action_net.parameters():
            parameter.add_(0.3)  # the actor has moved away from the reference
        mean, reference_mean = policy._online_deterministic_actor()(observations), reference(observations)
        expected = (((mean - reference_mean) ** 2) / (2 * th.exp(2 * policy.log_std))).sum(dim=1).mean()
    _, _, kl = model._update_actor(observations, reference)
    assert kl == pytest.approx(expected.item(), rel=1e-5) and kl > 0
    assert model._update_actor(observations, None)[2] == 0.0


def actor_drift(kl_coef: float) -> float:
    """How far the actor's mean moves in one off-policy phase of 40 updates, from one and the same start."""
    th.manual_seed(0)
    model = filled_model(off_policy_kl_coef=kl_coef, actor_learning_rate=3e-3)
    model.n_off_policy_updates = 40
    observations = model.replay_buffer.sample(256).observations
    with th.no_grad():
        before = model.policy._online_deterministic_actor()(observations)
    model._train_off_policy()
    with th.no_grad():
        return float((model.policy._online_deterministic_actor()(observations) - before).abs().mean())


def test_trust_region_keeps_the_off_policy_phase_near_the_policy_it_began_from():
    free, held = actor_drift(0.0), actor_drift(100.0)
    assert held < 0.5 * free, (free, held)


def test_trust_region_is_logged_and_refused_with_gsde():
    model = filled_model(off_policy_kl_coef=0.5)
    model.n_off_policy_updates = 2
    model._train_off_policy()
    assert model.logger.name_to_value["train/off_policy_kl"] >= 0
    with pytest.raises(ValueError, match="off_policy_kl_coef needs a state-independent log_std"):
        HMFP("MlpPolicy", "Pendulum-v1", use_sde=True, off_policy_kl_coef=0.1)
    with pytest.raises(ValueError, match="off_policy_kl_coef must be a finite number >= 0"):
        HMFP("MlpPolicy", "Pendulum-v1", off_policy_kl_coef=-1.0)


def test_layer_norm_critic_normalises_each_hidden_layer_and_survives_save_load(tmp_path):
    kwargs = dict(critic_layer_norm=True, net_arch=dict(pi=[16], vf=[16], qf=[32, 24]))
    model = filled_model(n_critics=2, policy_kwargs=kwargs)
    for critic in (model.policy.critic, model.policy.critic_target):
        for q_net in critic.q_networks:
            norms = [m.normalized_shape for m in q_net if isinstance(m, th.nn.LayerNorm)]
            assert norms == [(32,), (24,)]  # after each hidden layer, none after the output
    normalised = {
        id(p) for q in model.policy.critic.q_networks for m in q if isinstance(m, th.nn.LayerNorm) for p in m.parameters()
    }
    assert normalised <= {id(p) for group in model.policy.critic.optimizer.param_groups for p in group["params"]}
    model.n_off_policy_updates = 2
    model._train_off_policy()
    model.save(tmp_path / "model.zip")
    loaded = HMFP.load(tmp_path / "model.zip")
    assert loaded.policy.critic_layer_norm
    observations = model.replay_buffer.sample(8).observations
    actions = th.zeros((8, 1))
    assert th.allclose(
        loaded.policy.critic.q1_forward(observations, actions), model.policy.critic.q1_forward(observations, actions)
    )
    plain = filled_model(policy_kwargs=dict(net_arch=dict(pi=[16], vf=[16], qf=[32])))
    assert not any(isinstance(m, th.nn.LayerNorm) for m in plain.policy.critic.modules())


@pytest.mark.parametrize("target_kl, factor", [(1e-12, 2.0), (1e6, 0.5)])
def test_adaptive_trust_region_moves_its_coefficient_toward_the_target_kl(target_kl, factor):
    model = filled_model(off_policy_kl_coef=1.0, off_policy_target_kl=target_kl)
    model.n_off_policy_updates = 2
    model._train_off_policy()
    assert model.off_policy_kl_coef == factor  # above 1.5 x target: doubled; below target / 1.5: halved
    assert model.logger.name_to_value["train/off_policy_kl_coef"] == factor
    with pytest.raises(ValueError, match="give off_policy_kl_coef > 0 as its start value"):
        HMFP("MlpPolicy", "Pendulum-v1", off_policy_target_kl=0.01)


def test_adaptive_trust_region_keeps_its_coefficient_within_bounds():
    from sb3_hmfp.hmfp.hmfp import KL_COEF_BOUNDS

    model = filled_model(off_policy_kl_coef=KL_COEF_BOUNDS[0], off_policy_target_kl=1e6)  # always far below target
    model.n_off_policy_updates = 2
    for _ in range(3):
        model._train_off_policy()
    assert model.off_policy_kl_coef == KL_COEF_BOUNDS[0]  # never halved to 0, where the trust region would stop


def averaging_model(**kwargs) -> HMFP:
    params = dict(n_steps=64, batch_size=16, n_epochs=2, n_off_policy_updates=4, learning_starts=0, off_policy_batch_size=32)
    params.update(kwargs)
    return HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2, seed=0), buffer_size=1000, seed=0, **params)


def test_averaged_policy_is_the_polyak_average_of_the_policy_after_each_rollout():
    model = averaging_model(averaged_policy_tau=0.25)
    initial = snapshot(model.averaged_policy.parameters())
    model.learn(128)  # one rollout: the first step copies the trained policy
    after_one = snapshot(model.policy.parameters())
    assert model._n_averaged_policy_updates == 1
    for averaged, online in zip(model.averaged_policy.parameters(), after_one, strict=True):
        assert th.equal(averaged, online)
    assert not all(th.equal(a, b) for a, b in zip(after_one, initial, strict=True))  # the policy did train
    model.learn(128, reset_num_timesteps=False)  # the second: a quarter of the way to the policy
    for averaged, first, second in zip(model.averaged_policy.parameters(), after_one, model.policy.parameters(), strict=True):
        th.testing.assert_close(averaged, 0.75 * first + 0.25 * second)
    assert not all(th.equal(a, b) for a, b in zip(model.averaged_policy.parameters(), model.policy.parameters(), strict=True))


def test_averaging_leaves_training_unchanged():
    plain = averaging_model().learn(256)  # each seeds the global RNGs at its set-up: made and trained in turn
    averaging = averaging_model(averaged_policy_tau=0.1).learn(256)
    for a, b in zip(plain.policy.parameters(), averaging.policy.parameters(), strict=True):
        assert th.equal(a, b)


def test_predict_acts_with_the_averaged_policy_once_it_has_been_updated():
    model = averaging_model(averaged_policy_tau=0.5)
    observations = np.stack([model.observation_space.sample() for _ in range(5)])
    with th.no_grad():
        model.averaged_policy.action_net.bias.add_(0.7)  # an average that differs from the policy
    # Before any update (also just after from_ppo), predict is the policy's.
    np.testing.assert_array_equal(
        model.predict(observations, deterministic=True)[0], model.policy.predict(observations, deterministic=True)[0]
    )
    model.learn(256)
    averaged_action = model.averaged_policy.predict(observations, deterministic=True)[0]
    np.testing.assert_array_equal(model.predict(observations, deterministic=True)[0], averaged_action)
    assert not np.allclose(model.policy.predict(observations, deterministic=True)[0], averaged_action)


def test_averaged_policy_survives_save_and_load(tmp_path):
    model = averaging_model(averaged_policy_tau=0.5)
    model.learn(256)
    model.save(tmp_path / "model")
    loaded = HMFP.load(tmp_path / "model")
    assert loaded.averaged_policy is not None and loaded._n_averaged_policy_updates == 2
    for saved, restored in zip(model.averaged_policy.parameters(), loaded.averaged_policy.parameters(), strict=True):
        assert th.equal(saved, restored)
    observations = np.stack([model.observation_space.sample() for _ in range(5)])
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )
    plain = averaging_model()
    plain.save(tmp_path / "plain")
    assert HMFP.load(tmp_path / "plain").averaged_policy is None


def test_averaging_can_be_turned_on_or_off_when_a_model_is_loaded(tmp_path):
    # rl-zoo's --trained-agent loads a checkpoint with the yml's hyperparameters, which may have gained or lost the
    # average since the checkpoint was saved.
    plain = averaging_model()
    plain.learn(128)
    plain.save(tmp_path / "plain")
    averaging = HMFP.load(tmp_path / "plain", env=make_vec_env("Pendulum-v1", n_envs=2), averaged_policy_tau=0.5)
    assert averaging.averaged_policy is not None and averaging._n_averaged_policy_updates == 0
    observations = np.stack([plain.observation_space.sample() for _ in range(5)])
    np.testing.assert_array_equal(  # the loaded policy acts until the first update starts the average from it
        averaging.predict(observations, deterministic=True)[0], plain.predict(observations, deterministic=True)[0]
    )
    averaging.learn(128, reset_num_timesteps=False)
    assert averaging._n_averaged_policy_updates == 1
    for averaged, online in zip(averaging.averaged_policy.parameters(), averaging.policy.parameters(), strict=True):
        assert th.equal(averaged, online)
    averaging.save(tmp_path / "averaging")
    unaveraged = HMFP.load(tmp_path / "averaging", averaged_policy_tau=None)
    assert unaveraged.averaged_policy is None
    np.testing.assert_array_equal(
        unaveraged.predict(observations, deterministic=True)[0],
        averaging.policy.predict(observations, deterministic=True)[0],
    )


def quantile_model(**kwargs) -> HMFP:
    """A filled model with a distributional critic: twin networks of 5 quantiles each."""
    kwargs.setdefault("policy_kwargs", dict(n_quantiles=5, net_arch=dict(pi=[16], vf=[16], qf=[32])))
    return filled_model(n_critics=2, **kwargs)


def test_quantile_critic_target_pools_the_networks_quantiles_and_drops_the_highest(monkeypatch):
    model = quantile_model(top_quantiles_to_drop_per_net=2, gamma=0.9)
    batch = model.replay_buffer.sample(4)
    # Network 0's quantiles 0..4, network 1's 10..14: pooled and sorted, the 2 x 2 = 4 highest of the pool (11, 12,
    # 13, 14) are dropped, so 0, 1, 2, 3, 4, 10 remain.
    next_quantiles = th.stack([th.arange(5.0), th.arange(10.0, 15.0)]).expand(4, 2, 5)
    monkeypatch.setattr(model.policy.critic_target, "forward", lambda obs, actions: next_quantiles)
    kept = th.tensor([0.0, 1.0, 2.0, 3.0, 4.0, 10.0]).expand(4, 6)
    target = batch.rewards + (1 - batch.dones) * 0.9 * kept
    with th.no_grad():
        current = model.policy.critic(batch.observations, batch.actions)
        assert current.shape == (4, 2, 5)
        # The quantile Huber loss of each current quantile against every kept target quantile, by hand.
        taus = (th.arange(5.0) + 0.5) / 5
        error = target.unsqueeze(1).unsqueeze(2) - current.unsqueeze(3)  # (batch, nets, quantiles, targets)
        huber = th.where(error.abs() <= 1, 0.5 * error**2, error.abs() - 0.5)
        expected = ((taus.view(1, 1, 5, 1) - (error < 0).float()).abs() * huber).mean()
    assert model._update_critic(batch) == pytest.approx(expected.item(), rel=1e-5)


def test_quantile_critic_actor_step_ascends_the_mean_of_every_networks_quantiles(monkeypatch):
    model = quantile_model()
    observations = model.replay_buffer.sample(16).observations
    action = model.policy.critic_action(observations)
    with th.no_grad():
        expected = model.policy.critic(observations, action).mean().item()
    _, actor_q, _ = model._update_actor(observations)
    assert actor_q == pytest.approx(expected, rel=1e-5)
    assert all(p.grad is None for p in model.policy.critic.parameters())  # the critic is only differentiated through


def test_quantile_critic_trains_saves_and_loads(tmp_path):
    model = quantile_model(policy_kwargs=dict(n_quantiles=5, critic_layer_norm=True, net_arch=dict(qf=[32])))
    assert model.policy.critic.quantiles_total == 10
    assert [m.normalized_shape for m in model.policy.critic.q_networks[0] if isinstance(m, th.nn.LayerNorm)] == [(32,)]
    before = snapshot(model.policy.critic.parameters())
    model.n_off_policy_updates = 2
    model._train_off_policy()
    assert any(not th.equal(old, new) for old, new in zip(before, model.policy.critic.parameters(), strict=True))
    model.save(tmp_path / "model.zip")
    loaded = HMFP.load(tmp_path / "model.zip")
    assert loaded.policy.n_quantiles == 5 and loaded.top_quantiles_to_drop_per_net == 2
    observations = model.replay_buffer.sample(8).observations
    actions = th.zeros((8, 1))
    assert th.equal(loaded.policy.critic(observations, actions), model.policy.critic(observations, actions))


@pytest.mark.parametrize("target_nets", [1, 2])
def test_quantile_huber_loss_is_sb3_contribs_in_value_and_gradient(target_nets):
    from sb3_contrib.common.utils import quantile_huber_loss as sb3_contrib_loss

    from sb3_hmfp.hmfp.hmfp import quantile_huber_loss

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
    from sb3_contrib.common.utils import quantile_huber_loss as sb3_contrib_loss

    from sb3_hmfp.hmfp.hmfp import _pairwise_buffers, quantile_huber_loss

    generator = th.Generator().manual_seed(0)
    # The Hardcore screen's shapes: fresh pairwise temporaries of this size were mapped and faulted in anew at every
    # call (~1,800 page faults with glibc's allocator), two thirds of the loss's CPU time.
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
    from sb3_hmfp.hmfp.hmfp import quantile_huber_loss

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
