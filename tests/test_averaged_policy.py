"""The averaged policy: the Polyak average of the policy's weights that predict acts with, through save and load."""

import numpy as np
import torch as th
from models import snapshot
from stable_baselines3.common.env_util import make_vec_env

from sb3_hmfp import HMFP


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
