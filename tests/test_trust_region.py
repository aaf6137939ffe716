"""The trust region on the DPG step: its KL to the policy the phase began with, and its adaptive coefficient."""

import pytest
import torch as th
from models import filled_model, off_policy_phase

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.trust_region import KL_COEF_BOUNDS, DPGTrustRegion, adapted_kl_coef


def test_trust_region_penalty_is_the_kl_to_the_policy_the_phase_began_with():
    model = filled_model(dpg_kl_coef=1.0)
    policy = model.policy
    observations = model.replay_buffer.sample(32).observations
    trust_region = DPGTrustRegion(policy._online_deterministic_actor())
    with th.no_grad():
        assert trust_region.kl(observations, policy._online_deterministic_actor()(observations), policy.log_std).item() == 0.0
        reference_mean = policy._online_deterministic_actor()(observations)
        for parameter in policy.action_net.parameters():
            parameter.add_(0.3)  # the actor has moved away from the reference, which stays as it was
    mean = policy._online_deterministic_actor()(observations)
    kl = trust_region.kl(observations, mean, policy.log_std)
    expected = (((mean - reference_mean) ** 2) / (2 * th.exp(2 * policy.log_std))).sum(dim=1).mean()
    assert kl.item() == pytest.approx(expected.item(), rel=1e-5) and kl.item() > 0
    assert all(not parameter.requires_grad for parameter in trust_region.reference.parameters())


def actor_drift(kl_coef: float) -> float:
    """How far the actor's mean moves in one off-policy phase of 40 updates, from one and the same start."""
    th.manual_seed(0)
    model = filled_model(dpg_kl_coef=kl_coef, actor_learning_rate=3e-3)
    observations = model.replay_buffer.sample(256).observations
    with th.no_grad():
        before = model.policy._online_deterministic_actor()(observations)
    off_policy_phase(model, updates=40)
    with th.no_grad():
        return float((model.policy._online_deterministic_actor()(observations) - before).abs().mean())


def test_trust_region_keeps_the_off_policy_phase_near_the_policy_it_began_from():
    free, held = actor_drift(0.0), actor_drift(100.0)
    assert held < 0.5 * free, (free, held)


def test_trust_region_is_logged_and_refused_with_gsde():
    model = filled_model(dpg_kl_coef=0.5)
    off_policy_phase(model, updates=2)
    assert model.logger.name_to_value["train/dpg_kl"] >= 0
    with pytest.raises(ValueError, match="dpg_kl_coef needs a state-independent log_std"):
        HMFP("MlpPolicy", "Pendulum-v1", use_sde=True, dpg_kl_coef=0.1)
    with pytest.raises(ValueError, match="dpg_kl_coef must be a finite number >= 0"):
        HMFP("MlpPolicy", "Pendulum-v1", dpg_kl_coef=-1.0)


@pytest.mark.parametrize("target_kl, factor", [(1e-12, 2.0), (1e6, 0.5)])
def test_adaptive_trust_region_moves_its_coefficient_toward_the_target_kl(target_kl, factor):
    model = filled_model(dpg_kl_coef=1.0, dpg_target_kl=target_kl)
    off_policy_phase(model, updates=2)
    assert model.dpg_kl_coef == factor  # above 1.5 x target: doubled; below target / 1.5: halved
    assert model.logger.name_to_value["train/dpg_kl_coef"] == factor
    with pytest.raises(ValueError, match="give dpg_kl_coef > 0 as its start value"):
        HMFP("MlpPolicy", "Pendulum-v1", dpg_target_kl=0.01)


def test_adaptive_trust_region_keeps_its_coefficient_within_bounds():
    model = filled_model(dpg_kl_coef=KL_COEF_BOUNDS[0], dpg_target_kl=1e6)  # always far below target
    for _ in range(3):
        off_policy_phase(model, updates=2)
    assert model.dpg_kl_coef == KL_COEF_BOUNDS[0]  # never halved to 0, where the trust region would stop


def test_adapted_kl_coef_doubles_halves_or_keeps_the_coefficient():
    assert adapted_kl_coef(1.0, 0.031, 0.02) == 2.0  # above 1.5 x target
    assert adapted_kl_coef(1.0, 0.013, 0.02) == 0.5  # below target / 1.5
    assert adapted_kl_coef(1.0, 0.02, 0.02) == 1.0
    assert adapted_kl_coef(1.0, 5.0, None) == 1.0  # no target: a fixed coefficient
    assert adapted_kl_coef(KL_COEF_BOUNDS[1], 1.0, 1e-3) == KL_COEF_BOUNDS[1]
