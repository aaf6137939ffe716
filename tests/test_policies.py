"""HMFP's policy: its networks, optimisers and layer norm, the policy saved alone; set_env and the save options."""

import numpy as np
import torch as th
from models import filled_model, off_policy_phase
from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.policies import HMFPPolicy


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
    model.save(tmp_path / "included.zip", include=["_n_critic_updates"])
    assert HMFP.load(tmp_path / "included.zip").learning_starts == 7


def test_the_off_policy_optimisers_take_ppos_optimiser_settings():
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    policy = HMFP("MlpPolicy", env, n_steps=64, batch_size=64).policy
    optimisers = [policy.optimizer, policy.critic.optimizer, policy.actor_optimizer]
    assert [o.defaults["eps"] for o in optimisers] == [1e-5] * 3  # SB3's ActorCriticPolicy default, documented
    tuned = HMFP("MlpPolicy", env, n_steps=64, batch_size=64, policy_kwargs=dict(optimizer_kwargs=dict(eps=1e-8)))
    policy = tuned.policy
    assert [o.defaults["eps"] for o in (policy.optimizer, policy.critic.optimizer, policy.actor_optimizer)] == [1e-8] * 3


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
    off_policy_phase(model, updates=2)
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


def test_gsde_explores_with_noise_held_over_the_rollout_and_a_function_of_the_state():
    """
    gSDE (``use_sde``), MountainCarContinuous-v0's exploration: the noise is ``latent(s) · W`` with the matrix ``W``
    drawn at the rollout's start, so within a rollout the same state gets the same perturbed action (a consistent,
    state-dependent push, where independent Gaussian noise averages out), a new rollout draws another ``W``, and
    ``log_std_init`` sets its size. The deterministic action, which the evaluations and the DPG step use, has none.
    """
    log_std_init = -1.0
    model = HMFP(
        "MlpPolicy",
        "MountainCarContinuous-v0",
        use_sde=True,
        n_steps=64,
        batch_size=64,
        policy_kwargs=dict(log_std_init=log_std_init, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[32])),
        seed=0,
    )
    policy = model.policy
    model.observation_space.seed(0)
    observations = th.as_tensor(np.stack([model.observation_space.sample() for _ in range(32)]))
    policy.reset_noise(1)
    with th.no_grad():
        first, again = policy(observations)[0], policy(observations)[0]
        policy.reset_noise(1)
        redrawn = policy(observations)[0]
        mean = policy.get_distribution(observations).mode()
        noises = []
        for _ in range(2000):
            policy.reset_noise(1)
            noises.append(policy(observations)[0] - mean)
        latent = policy.mlp_extractor.forward_actor(policy.extract_features(observations)[0])  # gSDE's latent_sde
    assert th.equal(first, again)  # held: one state, one action, until the noise is drawn again
    assert not th.allclose(first, redrawn)
    # Over many draws of W ~ N(0, exp(log_std_init)^2), the push on state s has std exp(log_std_init) * |latent(s)|
    measured = th.stack(noises).std(dim=0).squeeze(-1)
    expected = np.exp(log_std_init) * latent.norm(dim=1)
    np.testing.assert_allclose(measured.numpy(), expected.numpy(), rtol=0.1)
    assert float(expected.max() / expected.min()) > 1.2  # a function of the state: pushes of different sizes
    assert float(expected.min()) > 0.3  # wide: the perturbed actions reach far across the [-1, 1] range
    np.testing.assert_array_equal(model.predict(observations.numpy(), deterministic=True)[0], mean.clamp(-1, 1).numpy())
