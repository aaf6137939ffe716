"""HMFP.train's loop (paper steps 5-12): the off-policy updates, their options, and the PPO step beside them."""

import copy

import numpy as np
import pytest
import torch as th
from models import PPO_PARAMS, actor_step, critic_step, filled_model, off_policy_phase, snapshot
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_hmfp import HMFP


@pytest.mark.parametrize("policy_delay", [1, 2])
def test_targets_move_by_exactly_the_polyak_step(policy_delay):
    model = filled_model(tau=0.3, policy_delay=policy_delay)
    model.n_off_policy_updates = policy_delay
    policy = model.policy
    critic_target_before = snapshot(policy.critic_target.parameters())
    actor_target_before = snapshot(policy.actor_target.parameters())
    off_policy_phase(model)
    pairs = [
        (critic_target_before, policy.critic.parameters(), policy.critic_target.parameters()),
        (actor_target_before, policy.deterministic_actor_parameters(), policy.actor_target.parameters()),
    ]
    for before, online, target in pairs:
        for old, new_online, new_target in zip(before, online, target, strict=True):
            th.testing.assert_close(new_target, 0.7 * old + 0.3 * new_online, rtol=0, atol=1e-6)
    # The targets moved at all (the online networks differ from them after one update).
    assert not all(th.equal(a, b) for a, b in zip(critic_target_before, policy.critic_target.parameters()))


def test_targets_wait_for_the_policy_delay():
    model = filled_model(tau=0.3, policy_delay=2)
    model.n_off_policy_updates = 1
    critic_target_before = snapshot(model.policy.critic_target.parameters())
    actor_before = snapshot(model.policy.deterministic_actor_parameters())
    off_policy_phase(model)
    for old, new in zip(critic_target_before, model.policy.critic_target.parameters()):
        assert th.equal(old, new)
    for old, new in zip(actor_before, model.policy.deterministic_actor_parameters()):
        assert th.equal(old, new)


def test_actor_step_changes_the_ppo_actor_and_raises_q_on_its_batch():
    model = filled_model(actor_learning_rate=1e-4)
    policy = model.policy
    batch = model.replay_buffer.sample(64)
    with th.no_grad():
        q_before = policy.critic.q1_forward(batch.observations, policy.critic_action(batch.observations)).mean()
    action_net_before = policy.action_net.weight.detach().clone()
    value_net_before = policy.value_net.weight.detach().clone()
    log_std_before = policy.log_std.detach().clone()
    actor_step(model, batch)
    with th.no_grad():
        q_after = policy.critic.q1_forward(batch.observations, policy.critic_action(batch.observations)).mean()
    assert q_after > q_before
    # The very network PPO samples from moved; the value head and the exploration std did not.
    assert not th.equal(policy.action_net.weight, action_net_before)
    assert th.equal(policy.value_net.weight, value_net_before)
    assert th.equal(policy.log_std, log_std_before)


def test_actor_step_differentiates_through_the_critic_without_training_it_and_restores_frozen_flags(monkeypatch):
    model = filled_model()
    policy = model.policy
    frozen = policy.critic.q_networks[0][0].bias
    frozen.requires_grad_(False)  # a user's choice, which the actor step must leave as it was
    seen = []
    actor_q = model.critic_update.actor_q
    monkeypatch.setattr(
        model.critic_update,
        "actor_q",
        lambda critic, obs, actions: (
            seen.append([p.requires_grad for p in critic.parameters()]) or actor_q(critic, obs, actions)
        ),
    )
    actor_before = snapshot(policy.action_net.parameters())
    actor_step(model, model.replay_buffer.sample(64))
    # Q_phi is differentiated through, not trained: no weight of it needs a gradient in the actor's objective.
    assert seen == [[False] * len(list(policy.critic.parameters()))]
    assert not all(th.equal(a, b) for a, b in zip(actor_before, policy.action_net.parameters()))
    assert not frozen.requires_grad
    assert all(p.requires_grad for p in policy.critic.parameters() if p is not frozen)


def test_critic_step_lowers_the_td_error_on_its_batch():
    model = filled_model(critic_learning_rate=1e-3)
    batch = model.replay_buffer.sample(64)

    def td_error() -> float:
        with th.no_grad():
            next_q = model.policy.critic_target(
                batch.next_observations, model.policy.target_critic_action(batch.next_observations)
            )
            target = batch.rewards + (1 - batch.dones) * model.gamma * next_q[0]
            return float(((model.policy.critic(batch.observations, batch.actions)[0] - target) ** 2).mean())

    before = td_error()
    critic_step(model, batch)
    assert td_error() < before


def test_off_policy_updates_wait_for_learning_starts():
    model = filled_model(learning_starts=10_000)
    model.n_off_policy_updates = 8
    critic_before = snapshot(model.policy.critic.parameters())
    off_policy_phase(model)
    assert model._n_critic_updates == 0
    assert all(th.equal(a, b) for a, b in zip(critic_before, model.policy.critic.parameters()))


def _ppo_twin(hmfp: HMFP) -> PPO:
    """An SB3 PPO with HMFP's PPO hyperparameters, weights and rollout data."""
    ppo = PPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2, seed=0), **PPO_PARAMS)
    missing, unexpected = ppo.policy.load_state_dict(hmfp.policy.state_dict(), strict=False)
    assert not missing and all(k.split(".")[0] in ("critic", "critic_target", "actor_target") for k in unexpected)
    ppo.rollout_buffer = copy.deepcopy(hmfp.rollout_buffer)
    ppo.set_logger(configure(None, []))
    return ppo


@pytest.mark.parametrize("n_off_policy_updates, same", [(0, True), (4, False)])
def test_without_off_policy_updates_the_step_is_sb3_ppo(n_off_policy_updates, same):
    hmfp = filled_model(n_off_policy_updates=0)
    hmfp.policy.optimizer = type(hmfp.policy.optimizer)(
        hmfp.policy.optimizer.param_groups[0]["params"], lr=1e-3, eps=1e-5
    )  # fresh Adam, as the twin's
    ppo = _ppo_twin(hmfp)
    hmfp.n_off_policy_updates = n_off_policy_updates
    for model in (hmfp, ppo):
        model._current_progress_remaining = 1.0
        np.random.seed(123)
        th.manual_seed(123)
        model.train()
    hmfp_params = dict(hmfp.policy.named_parameters())
    equal = [th.equal(hmfp_params[name], param) for name, param in ppo.policy.named_parameters()]
    assert all(equal) == same
    if same:
        assert (
            hmfp.logger.name_to_value["train/policy_gradient_loss"] == ppo.logger.name_to_value["train/policy_gradient_loss"]
        )


def test_the_ppo_step_after_off_policy_updates_is_sb3_ppos_step():
    # PPO clips the gradient norm over every policy parameter, the critic's included: gradients the
    # off-policy updates leave behind would shrink PPO's next minibatch steps.
    hmfp = filled_model(n_off_policy_updates=4)
    hmfp._current_progress_remaining = 1.0
    off_policy_phase(hmfp)
    assert hmfp._n_critic_updates >= 4
    assert all(p.grad is None or not p.grad.any() for p in hmfp.policy.critic.parameters())
    hmfp.policy.optimizer = type(hmfp.policy.optimizer)(hmfp.policy.optimizer.param_groups[0]["params"], lr=1e-3, eps=1e-5)
    ppo = _ppo_twin(hmfp)
    for model, step in ((hmfp, lambda: PPO.train(hmfp)), (ppo, ppo.train)):
        model._current_progress_remaining = 1.0
        np.random.seed(123)
        th.manual_seed(123)
        step()
    hmfp_params = dict(hmfp.policy.named_parameters())
    assert all(th.equal(hmfp_params[name], param) for name, param in ppo.policy.named_parameters())


class BatchNormExtractor(BaseFeaturesExtractor):
    """Features with batch norm, whose running statistics the targets must follow."""

    def __init__(self, observation_space):
        super().__init__(observation_space, features_dim=8)
        self.net = nn.Sequential(nn.Linear(observation_space.shape[0], 8), nn.BatchNorm1d(8))

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


@pytest.mark.parametrize("reloaded", [False, True])
def test_targets_copy_batch_norm_statistics(reloaded, tmp_path):
    model = filled_model(n_off_policy_updates=2, policy_kwargs=dict(features_extractor_class=BatchNormExtractor))
    if reloaded:  # the statistics the targets copy must be the loaded model's own tensors
        model.save(tmp_path / "model.zip")
        model = HMFP.load(tmp_path / "model.zip", env=model.get_env(), custom_objects={"replay_buffer": None})
        model.replay_buffer = filled_model(n_off_policy_updates=0).replay_buffer
        model.set_logger(configure(None, []))
    model._current_progress_remaining = 1.0
    if not reloaded:  # (a loaded model has no rollout; the off-policy forward passes move the statistics too)
        PPO.train(model)
    model.n_off_policy_updates = 2
    off_policy_phase(model)
    pairs = [
        (model.policy.critic.features_extractor, model.policy.critic_target.features_extractor),
        (model.policy.pi_features_extractor, model.policy.actor_target.features_extractor),
    ]
    for online, target in pairs:
        online_bn, target_bn = online.net[1], target.net[1]
        assert online_bn.running_mean.abs().sum() > 0
        assert th.equal(online_bn.running_mean, target_bn.running_mean)
        assert th.equal(online_bn.running_var, target_bn.running_var)


def test_ppo_optimizer_covers_exactly_the_actor_and_value_head():
    policy = filled_model().policy
    ppo_params = {id(p) for group in policy.optimizer.param_groups for p in group["params"]}
    critic_params = {id(p) for p in policy.critic.parameters()}
    assert not ppo_params & critic_params
    assert ppo_params == {id(p) for name, p in policy.named_parameters() if not name.startswith(("critic", "actor_target"))}


def test_twin_critics_and_target_smoothing_run():
    model = filled_model(n_critics=2, target_policy_noise=0.2, target_noise_clip=0.5, policy_delay=2)
    model.n_off_policy_updates = 4
    off_policy_phase(model)
    assert len(model.policy.critic.q_networks) == 2
    assert model._n_critic_updates == 4


def total_grad_norm(parameters) -> float:
    return float(th.norm(th.stack([p.grad.norm() for p in parameters if p.grad is not None])))


def test_off_policy_max_grad_norm_clips_both_steps(monkeypatch):
    def norms_at_each_step(model) -> dict[str, list[float]]:
        norms: dict[str, list[float]] = {}
        for name, optimizer, parameters in (
            ("critic", model.policy.critic.optimizer, lambda: model.policy.critic.parameters()),
            ("actor", model.policy.actor_optimizer, model.policy.deterministic_actor_parameters),
        ):
            step = optimizer.step

            def recording_step(*args, name=name, step=step, parameters=parameters, **kwargs):
                norms.setdefault(name, []).append(total_grad_norm(parameters()))
                return step(*args, **kwargs)

            monkeypatch.setattr(optimizer, "step", recording_step)
        off_policy_phase(model, updates=2)
        return norms

    clipped = norms_at_each_step(filled_model(off_policy_max_grad_norm=1e-3))
    assert len(clipped["critic"]) == 2 and len(clipped["actor"]) == 2
    assert max(clipped["critic"] + clipped["actor"]) <= 1e-3 * (1 + 1e-4)
    unclipped = norms_at_each_step(filled_model())
    assert min(unclipped["critic"]) > 1e-3  # so the bound above did something


def test_learning_rate_schedules_reach_the_off_policy_optimisers():
    model = filled_model(
        actor_learning_rate=lambda progress: 1e-3 * progress, critic_learning_rate=lambda progress: 4e-3 * progress
    )
    model._current_progress_remaining = 0.25
    off_policy_phase(model, updates=2)
    assert model.policy.actor_optimizer.param_groups[0]["lr"] == pytest.approx(2.5e-4)
    assert model.policy.critic.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)


@pytest.mark.parametrize("mu_bound", ["tanh", "none"])
def test_mu_bound_decides_the_action_the_actor_step_asks_q_about(mu_bound, monkeypatch):
    model = filled_model(mu_bound=mu_bound)
    batch = model.replay_buffer.sample(32)
    observations = batch.observations
    # Push the actor's mean out of bounds, so that the bounds make a difference.
    with th.no_grad():
        model.policy.action_net.bias.fill_(5.0)
    seen = []
    q1 = model.policy.critic.q1_forward
    monkeypatch.setattr(
        model.policy.critic, "q1_forward", lambda obs, actions: seen.append(actions.detach()) or q1(obs, actions)
    )
    actor_step(model, batch)
    with th.no_grad():
        scaled = model.policy._mean_to_critic_scale(model.policy._online_deterministic_actor()(observations))
    # (the step moved the actor a little since; compare with a tolerance)
    expected = th.tanh(scaled) if mu_bound == "tanh" else scaled
    assert th.allclose(seen[0], expected, atol=0.05)
    assert bool(seen[0].abs().max() > 1.0) == (mu_bound == "none")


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
    off_policy_phase(model, updates=2)
    assert record == {"critic": {True}, "critic_target": {False}, "actor_target": {False}, "actor": {True}}
