"""What HMFP cannot do correctly it refuses with one line; what it accepts (n-step buffers) it does right."""

import json
import zipfile

import numpy as np
import pytest
import torch as th
from models import SMALL as SMALL_MODEL
from models import critic_step
from stable_baselines3.common.buffers import NStepReplayBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.her.her_replay_buffer import HerReplayBuffer

from sb3_hmfp import HMFP

SMALL = dict(SMALL_MODEL, n_epochs=1)


@pytest.mark.parametrize(
    "n_envs, buffer_size, learning_starts, capacity",
    [(1, 5_000, 10_000, 5_000), (3, 1_000, 1_000, 999), (2, 1_000_000, 10**12, 1_000_000)],
)
def test_off_policy_updates_that_could_never_run_are_refused_naming_the_numbers(
    n_envs, buffer_size, learning_starts, capacity
):
    env = make_vec_env("Pendulum-v1", n_envs=n_envs)
    message = rf"learning_starts={learning_starts}.*holds at most {capacity} \(buffer_size={buffer_size} over n_envs={n_envs}"
    with pytest.raises(ValueError, match=message):
        HMFP("MlpPolicy", env, buffer_size=buffer_size, learning_starts=learning_starts)


def test_a_buffer_that_fills_exactly_and_plain_ppo_are_accepted():
    env = make_vec_env("Pendulum-v1", n_envs=3)
    HMFP("MlpPolicy", env, buffer_size=1_002, learning_starts=1_002)  # 334 steps of 3 envs
    HMFP("MlpPolicy", env, buffer_size=100, learning_starts=10_000, n_off_policy_updates=0)  # no off-policy updates


@pytest.mark.parametrize("name, value", [("learning_rate", np.inf), ("ent_coef", np.inf), ("critic_learning_rate", np.nan)])
def test_non_finite_hyperparameters_are_refused(name, value):
    with pytest.raises(ValueError, match=rf"{name} must be a finite number"):
        HMFP("MlpPolicy", "Pendulum-v1", **{name: value})


def test_her_is_refused_with_one_line():
    with pytest.raises(ValueError, match="HMFP does not support HerReplayBuffer"):
        HMFP("MlpPolicy", "Pendulum-v1", replay_buffer_class=HerReplayBuffer)


N_STEP_BY_BUFFER = dict(replay_buffer_class=NStepReplayBuffer, replay_buffer_kwargs=dict(n_steps=3))


@pytest.mark.parametrize("n_step", [N_STEP_BY_BUFFER, dict(off_policy_n_steps=3)], ids=["buffer", "off_policy_n_steps"])
@pytest.mark.parametrize("off_policy_gamma, q_gamma", [(None, 0.9), (0.5, 0.5)])
def test_n_step_buffer_gives_the_q_target_its_discounts(n_step, off_policy_gamma, q_gamma):
    model = HMFP(
        "MlpPolicy",
        "Pendulum-v1",
        gamma=0.9,
        off_policy_gamma=off_policy_gamma,
        seed=0,
        **n_step,
        **dict(SMALL, n_off_policy_updates=0),
    )
    model.learn(256)
    assert isinstance(model.replay_buffer, NStepReplayBuffer) and model.replay_buffer.n_steps == 3
    # The Q target's discount (off_policy_gamma, else the algorithm's gamma) unless the kwargs say otherwise.
    assert model.replay_buffer.gamma == q_gamma
    batch = model.replay_buffer.sample(64)
    assert batch.discounts is not None and not th.allclose(batch.discounts, th.full_like(batch.discounts, q_gamma))
    with th.no_grad():
        next_q = th.cat(
            model.policy.critic_target(batch.next_observations, model.policy.target_critic_action(batch.next_observations)), 1
        )
        target = batch.rewards + (1 - batch.dones) * batch.discounts * next_q.min(1, keepdim=True).values
        expected = sum(
            th.nn.functional.mse_loss(q, target) for q in model.policy.critic(batch.observations, batch.actions)
        ).item()
    assert critic_step(model, batch) == pytest.approx(expected, rel=1e-6)


def test_n_step_returns_survive_save_and_load(tmp_path):
    model = HMFP("MlpPolicy", "Pendulum-v1", off_policy_n_steps=4, seed=0, **SMALL)
    model.learn(128)
    model.save(tmp_path / "model.zip")
    loaded = HMFP.load(tmp_path / "model.zip", env=make_vec_env("Pendulum-v1"))
    assert loaded.off_policy_n_steps == 4
    assert isinstance(loaded.replay_buffer, NStepReplayBuffer) and loaded.replay_buffer.n_steps == 4
    loaded.learn(128)  # and it trains on


@pytest.mark.parametrize("saved, loaded", [(1, 3), (3, 1), (3, 2)])
def test_off_policy_n_steps_given_at_load_sets_the_q_target(tmp_path, saved, loaded):
    model = HMFP("MlpPolicy", "Pendulum-v1", off_policy_n_steps=saved, seed=0, **SMALL)
    model.learn(128)
    model.save(tmp_path / "model.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    resumed = HMFP.load(tmp_path / "model.zip", env=make_vec_env("Pendulum-v1"), off_policy_n_steps=loaded)
    assert getattr(resumed.replay_buffer, "n_steps", 1) == loaded  # not the saved model's kind of buffer
    assert isinstance(resumed.replay_buffer, NStepReplayBuffer) == (loaded > 1)
    # The saved buffer's samples give the other target: loading it would replace the model's without a word.
    with pytest.raises(ValueError, match=r"buffer\.pkl is a replay buffer for another setting: .*-step"):
        resumed.load_replay_buffer(tmp_path / "buffer.pkl")
    assert getattr(resumed.replay_buffer, "n_steps", 1) == loaded
    resumed.learn(128, reset_num_timesteps=False)


@pytest.mark.parametrize("reset", ["learn", "load"])
def test_n_step_targets_stop_where_the_env_was_reset(tmp_path, reset):
    env = make_vec_env("Pendulum-v1", n_envs=1)  # 200-step episodes: none ends within 128 steps
    model = HMFP("MlpPolicy", env, off_policy_n_steps=3, gamma=0.9, seed=0, **dict(SMALL, n_off_policy_updates=0))
    model.learn(128)
    if reset == "load":  # a resumed run: the model and its buffer from disk, a fresh env
        model.save(tmp_path / "model.zip")
        model.save_replay_buffer(tmp_path / "buffer.pkl")
        model = HMFP.load(tmp_path / "model.zip", env=make_vec_env("Pendulum-v1", n_envs=1))
        model.load_replay_buffer(tmp_path / "buffer.pkl")
    model.learn(128)  # resets the env: rows from 128 on are another episode
    buffer = model.replay_buffer
    assert buffer.pos == 256 and not buffer.dones[:256].any()
    # The transition two steps before the reset sums its own reward and the next one, and bootstraps from the
    # s' stored at row 127, not from the new episode's first steps.
    sample = buffer._get_samples(np.array([126]))
    assert sample.discounts.item() == pytest.approx(0.81)
    assert sample.rewards.item() == pytest.approx(buffer.rewards[126, 0] + 0.9 * buffer.rewards[127, 0], rel=1e-6)
    assert th.allclose(sample.next_observations[0], th.as_tensor(buffer.next_observations[127, 0]))
    assert sample.dones.item() == 0  # a truncation, not an end: the target bootstraps
    # Within an episode the target runs its 3 steps.
    assert buffer._get_samples(np.array([100])).discounts.item() == pytest.approx(0.729)


def test_n_step_length_given_twice_is_refused():
    with pytest.raises(ValueError, match=r"off_policy_n_steps=3 and replay_buffer_kwargs' n_steps=5 both set"):
        HMFP("MlpPolicy", "Pendulum-v1", off_policy_n_steps=3, replay_buffer_kwargs=dict(n_steps=5))


def test_n_step_returns_with_a_buffer_of_ones_own_or_dict_observations_are_refused():
    from stable_baselines3.common.buffers import ReplayBuffer

    with pytest.raises(ValueError, match=r"off_policy_n_steps must be 1 with a replay_buffer_class of one's own"):
        HMFP("MlpPolicy", "Pendulum-v1", off_policy_n_steps=3, replay_buffer_class=ReplayBuffer)
    import gymnasium as gym
    from envs import DictObsWrapper

    with pytest.raises(ValueError, match=r"off_policy_n_steps=3 needs Box observations"):
        HMFP("MultiInputPolicy", DictObsWrapper(gym.make("Pendulum-v1")), off_policy_n_steps=3)


def test_replay_buffer_of_another_env_or_n_envs_is_refused_at_load(tmp_path):
    pendulum = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2), **SMALL)
    pendulum.learn(128)
    pendulum.save_replay_buffer(tmp_path / "pendulum_2envs")
    same = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2), **SMALL)
    same.load_replay_buffer(tmp_path / "pendulum_2envs")
    assert same.replay_buffer.size() == pendulum.replay_buffer.size()

    other_n_envs = HMFP("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=4), **SMALL)
    own = other_n_envs.replay_buffer
    with pytest.raises(ValueError, match=r"replay buffer for another setting: n_envs=2 \(the model's env has 4\)"):
        other_n_envs.load_replay_buffer(tmp_path / "pendulum_2envs")
    assert other_n_envs.replay_buffer is own  # the model keeps its own buffer
    lunar = HMFP("MlpPolicy", make_vec_env("LunarLanderContinuous-v3", n_envs=2), **SMALL)
    with pytest.raises(ValueError, match="observation space .*action space") as error:
        lunar.load_replay_buffer(tmp_path / "pendulum_2envs")
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("fraction", [0.5, 0.9, 0.99])
def test_truncated_model_zip_is_reported_as_corrupt(tmp_path, fraction):
    HMFP("MlpPolicy", "Pendulum-v1", **SMALL).save(tmp_path / "model.zip")
    raw = (tmp_path / "model.zip").read_bytes()
    (tmp_path / "cut.zip").write_bytes(raw[: int(len(raw) * fraction)])
    with pytest.raises(ValueError, match="cut.zip is (not a model zip, or a corrupt one|corrupt)") as error:
        HMFP.load(tmp_path / "cut.zip")
    assert "not an HMFP model" not in str(error.value)


def test_model_zip_whose_data_is_cut_is_reported_as_corrupt(tmp_path):
    HMFP("MlpPolicy", "Pendulum-v1", **SMALL).save(tmp_path / "model.zip")
    with zipfile.ZipFile(tmp_path / "model.zip") as source, zipfile.ZipFile(tmp_path / "cut_data.zip", "w") as target:
        for name in source.namelist():
            content = source.read(name)
            target.writestr(name, content[: len(content) // 2] if name == "data" else content)
    with pytest.raises(ValueError, match="cut_data.zip is corrupt: its 'data' entry is not valid JSON"):
        HMFP.load(tmp_path / "cut_data.zip")


def test_a_zip_that_is_no_model_says_so(tmp_path):
    with zipfile.ZipFile(tmp_path / "other.zip", "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(ValueError, match="other.zip is a zip but not a Stable-Baselines3 model"):
        HMFP.load(tmp_path / "other.zip")


def test_saved_zip_holds_no_replay_side_observation(tmp_path):
    model = HMFP("MlpPolicy", "Pendulum-v1", **SMALL)
    model.learn(128)
    assert model._replay_last_obs is not None
    model.save(tmp_path / "model.zip")
    with zipfile.ZipFile(tmp_path / "model.zip") as archive:
        assert "_replay_last_obs" not in json.loads(archive.read("data"))


def test_actor_weight_zero_skips_the_actor_step(monkeypatch):
    model = HMFP("MlpPolicy", "Pendulum-v1", dpg_weight=0.0, **SMALL)

    def no_actor_step(*args, **kwargs):
        raise AssertionError("the off-policy actor step ran with dpg_weight=0")

    monkeypatch.setattr(model.critic_update, "actor_q", no_actor_step)
    monkeypatch.setattr(model.policy.actor_optimizer, "step", no_actor_step)
    model.learn(256)
    assert model._n_critic_updates > 0  # the critic was trained
