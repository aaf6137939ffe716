"""HMFP.from_ppo: a trained PPO model continued as HMFP, with its actor, value head, optimiser, statistics and steps."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from models import SMALL, off_policy_phase
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP


def trained_ppo(env) -> PPO:
    ppo = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=2, clip_range=0.15, ent_coef=0.01, seed=0)
    return ppo.learn(256)


def test_from_ppo_carries_the_actor_value_head_optimiser_statistics_and_steps():
    from stable_baselines3.common.vec_env import VecNormalize

    ppo = trained_ppo(VecNormalize(make_vec_env("Pendulum-v1", n_envs=2, seed=0)))
    model = HMFP.from_ppo(ppo, n_off_policy_updates=4, learning_starts=64, off_policy_batch_size=32)
    assert model.get_vec_normalize_env() is ppo.get_vec_normalize_env()  # statistics go on being updated
    assert (model.n_steps, model.batch_size, model.n_epochs, model.ent_coef) == (64, 32, 2, 0.01)
    assert model.clip_range(1.0) == pytest.approx(0.15)
    assert model.num_timesteps == ppo.num_timesteps == 256
    observations = th.as_tensor(np.stack([ppo.observation_space.sample() for _ in range(8)]))
    with th.no_grad():
        assert th.equal(
            model.policy.get_distribution(observations).distribution.mean,
            ppo.policy.get_distribution(observations).distribution.mean,
        )
        assert th.equal(model.policy.predict_values(observations), ppo.policy.predict_values(observations))
        assert th.equal(model.policy.log_std, ppo.policy.log_std)
        # The target actor starts as the actor PPO trained, not as a fresh network.
        assert th.allclose(model.policy.actor_target(observations), model.policy._online_deterministic_actor()(observations))
    ppo_adam, hmfp_adam = ppo.policy.optimizer.state_dict(), model.policy.optimizer.state_dict()
    assert ppo_adam["param_groups"][0]["params"] == hmfp_adam["param_groups"][0]["params"]
    for key, state in ppo_adam["state"].items():
        assert th.equal(state["exp_avg"], hmfp_adam["state"][key]["exp_avg"])
    assert model.replay_buffer.size() == 0
    model.learn(256, reset_num_timesteps=False)
    assert model.num_timesteps == 512 and model._n_critic_updates > 0


def test_from_a_saved_ppo_with_its_statistics_file(tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize

    ppo = trained_ppo(VecNormalize(make_vec_env("Pendulum-v1", n_envs=2, seed=0)))
    ppo.save(tmp_path / "ppo.zip")
    ppo.get_vec_normalize_env().save(str(tmp_path / "vecnormalize.pkl"))
    model = HMFP.from_ppo(
        tmp_path / "ppo.zip", env=make_vec_env("Pendulum-v1", n_envs=2), vec_normalize=tmp_path / "vecnormalize.pkl", **SMALL
    )
    np.testing.assert_array_equal(model.get_vec_normalize_env().obs_rms.mean, ppo.get_vec_normalize_env().obs_rms.mean)
    model.learn(128, reset_num_timesteps=False)
    without_env = HMFP.from_ppo(tmp_path / "ppo.zip", **SMALL)  # no env yet: set it before learning
    without_env.set_env(make_vec_env("Pendulum-v1", n_envs=2))
    without_env.learn(128)


def test_from_ppo_warms_the_new_critic_up_before_it_steers_the_actor():

    ppo = trained_ppo(make_vec_env("Pendulum-v1", n_envs=2, seed=0))
    model = HMFP.from_ppo(ppo, n_off_policy_updates=4, learning_starts=64, off_policy_batch_size=32, n_epochs=1)
    assert model.critic_warmup_updates == HMFP.FROM_PPO_WARMUP_PHASES * 4
    assert HMFP.from_ppo(ppo, critic_warmup_updates=3).critic_warmup_updates == 3  # unless given

    model.learn(512, reset_num_timesteps=False)  # fills the buffer; PPO's epochs and the critic train
    actor = [p.detach().clone() for p in model.policy.deterministic_actor_parameters()]
    critic = [p.detach().clone() for p in model.policy.critic.parameters()]
    off_policy_phase(model)  # a whole phase inside the warm-up: the critic moves, the actor does not
    assert all(th.equal(a, b) for a, b in zip(actor, model.policy.deterministic_actor_parameters()))
    assert not all(th.equal(a, b) for a, b in zip(critic, model.policy.critic.parameters()))
    model._n_critic_updates = model.critic_warmup_updates  # warm-up over: the next phase moves the actor
    off_policy_phase(model)
    assert not all(th.equal(a, b) for a, b in zip(actor, model.policy.deterministic_actor_parameters()))


def test_from_ppo_with_an_averaged_policy_acts_as_ppo_until_it_trains_then_averages_from_ppos_actor():

    ppo = trained_ppo(make_vec_env("Pendulum-v1", n_envs=2, seed=0))
    model = HMFP.from_ppo(ppo, averaged_policy_tau=0.5, **SMALL)
    observations = np.stack([ppo.observation_space.sample() for _ in range(8)])
    np.testing.assert_array_equal(
        model.predict(observations, deterministic=True)[0], ppo.predict(observations, deterministic=True)[0]
    )
    model.learn(64 * 2, reset_num_timesteps=False)  # one rollout: the average starts as the policy after it
    for averaged, online in zip(model.averaged_policy.parameters(), model.policy.parameters(), strict=True):
        assert th.equal(averaged, online)


def test_from_ppo_adds_the_policy_kwargs_given_to_ppos():

    env = make_vec_env("Pendulum-v1", n_envs=2, seed=0)
    ppo = PPO("MlpPolicy", env, n_steps=64, batch_size=32, policy_kwargs=dict(net_arch=[32, 32]), seed=0)
    # TQC's critic for the new off-policy half; the actor and value networks keep PPO's architecture and weights.
    model = HMFP.from_ppo(ppo, policy_kwargs=dict(n_quantiles=5, net_arch=dict(qf=[16])), **SMALL)
    assert model.policy.distributional and model.policy.critic.quantiles_total == 5  # one Q-network by default
    assert [layer.out_features for layer in model.policy.critic.q_networks[0] if isinstance(layer, th.nn.Linear)] == [16, 5]
    observations = th.as_tensor(np.stack([ppo.observation_space.sample() for _ in range(8)]))
    with th.no_grad():
        assert th.equal(model.policy.predict_values(observations), ppo.policy.predict_values(observations))
    model.learn(256, reset_num_timesteps=False)
    assert model._n_critic_updates > 0
    with pytest.raises(ValueError, match=r"do not fit HMFP's policy \(\d+ of another shape, first .*PPO's \(32, 3\)"):
        HMFP.from_ppo(ppo, policy_kwargs=dict(net_arch=[64, 64]))
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        HMFP.from_ppo(ppo, env=make_vec_env("MountainCarContinuous-v0", n_envs=2, seed=0))


class WiderObservationBounds(gym.ObservationWrapper):
    """The env's observations unchanged, under bounds twice as wide: the same shapes, another space."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.observation_space = gym.spaces.Box(2 * env.observation_space.low, 2 * env.observation_space.high)

    def observation(self, observation):
        return observation


def test_from_ppo_refuses_an_env_whose_bounds_are_not_ppos():
    # Every weight would fit: only the spaces tell, as PPO.load checks them.
    ppo = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32, seed=0)
    rescaled = make_vec_env("Pendulum-v1", n_envs=1, wrapper_class=lambda env: gym.wrappers.RescaleAction(env, -1.0, 1.0))
    with pytest.raises(ValueError, match="Action spaces do not match"):  # PPO.load's words, for the same mistake
        HMFP.from_ppo(ppo, env=rescaled)
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        HMFP.from_ppo(ppo, env=make_vec_env("Pendulum-v1", n_envs=1, wrapper_class=WiderObservationBounds))
