"""Each replay-buffer trap (docs/modules/hmfp.md, "Replay buffer contents"), with a test that fails without its fix."""

import numpy as np
import pytest
import torch as th
from envs import counter_env
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.policies import bound_action

N_STEPS = 12  # two full 5-step episodes and two steps of a third


def make_model(env, **kwargs) -> HMFP:
    params = dict(n_steps=N_STEPS, batch_size=4, n_epochs=1, n_off_policy_updates=0, buffer_size=100, seed=0)
    params.update(kwargs)
    return HMFP("MlpPolicy", env, **params)


def collected(model: HMFP, field: str) -> np.ndarray:
    return getattr(model.replay_buffer, field)[: model.replay_buffer.size(), 0]


def test_replay_keeps_raw_reward_while_ppo_bootstraps_truncation():
    model = make_model(DummyVecEnv([counter_env]))
    with th.no_grad():
        model.policy.value_net.bias.fill_(100.0)  # V(s) ~ 100, so PPO's timeout bootstrap is visible
    model.learn(N_STEPS)
    truncation_steps = [4, 9]
    rollout_rewards = model.rollout_buffer.rewards[:, 0]
    assert np.all(rollout_rewards[truncation_steps] > 50.0), "PPO should bootstrap truncated steps"
    np.testing.assert_array_equal(collected(model, "rewards"), np.ones(N_STEPS))


def test_terminal_observation_is_next_observation():
    model = make_model(DummyVecEnv([counter_env]))
    model.learn(N_STEPS)
    obs, next_obs = collected(model, "observations")[:, 0], collected(model, "next_observations")[:, 0]
    np.testing.assert_array_equal(obs, [0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1])
    # s' of the last step of each episode is the terminal observation 5, not the reset observation 0.
    np.testing.assert_array_equal(next_obs, [1, 2, 3, 4, 5, 1, 2, 3, 4, 5, 1, 2])


class StopAfter(BaseCallback):
    """Stops ``collect_rollouts`` at its ``n``-th env step (as StopTrainingOnRewardThreshold may)."""

    def __init__(self, n: int):
        super().__init__()
        self.n = n

    def _on_step(self) -> bool:
        return self.n_calls < self.n


def test_transitions_stay_chained_after_a_callback_stops_learning():
    # A stopped rollout leaves PPO's ``_last_obs`` one step behind the env; the next
    # ``learn(reset_num_timesteps=False)`` must still store s = the previous s'.
    model = make_model(DummyVecEnv([counter_env]))
    model.learn(N_STEPS, callback=StopAfter(3))
    model.learn(N_STEPS, reset_num_timesteps=False)
    obs, next_obs = collected(model, "observations")[:, 0], collected(model, "next_observations")[:, 0]
    assert len(obs) == 3 + N_STEPS
    np.testing.assert_array_equal(obs[:8], [0, 1, 2, 3, 4, 0, 1, 2])
    np.testing.assert_array_equal(next_obs[:8], [1, 2, 3, 4, 5, 1, 2, 3])


def test_truncation_is_not_termination_for_the_q_target():
    truncated = make_model(DummyVecEnv([counter_env]))
    truncated.learn(N_STEPS)
    batch = truncated.replay_buffer._get_samples(np.array([3, 4]))
    np.testing.assert_array_equal(batch.dones.flatten().numpy(), [0.0, 0.0])

    terminated = make_model(DummyVecEnv([lambda: counter_env(max_episode_steps=5, terminate_at=3)]))
    terminated.learn(N_STEPS)
    batch = terminated.replay_buffer._get_samples(np.array([1, 2]))
    np.testing.assert_array_equal(batch.dones.flatten().numpy(), [0.0, 1.0])


def test_vecnormalize_stores_raw_data_and_normalises_at_sampling():
    env = VecNormalize(DummyVecEnv([counter_env]), norm_obs=True, norm_reward=True, gamma=0.99)
    model = make_model(env)
    model.learn(N_STEPS)
    np.testing.assert_array_equal(collected(model, "observations")[:, 0], [0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1])
    np.testing.assert_array_equal(collected(model, "rewards"), np.ones(N_STEPS))
    indices = np.arange(N_STEPS)
    batch = model.replay_buffer._get_samples(indices, env=env)
    expected_obs = env.normalize_obs(model.replay_buffer.observations[indices, 0])
    np.testing.assert_allclose(batch.observations.numpy(), expected_obs, rtol=1e-6)
    expected_rewards = env.normalize_reward(np.ones((N_STEPS, 1), dtype=np.float32))
    np.testing.assert_allclose(batch.rewards.numpy(), expected_rewards, rtol=1e-6)


def test_buffer_stores_the_applied_action_in_the_critic_scale():
    env = DummyVecEnv([counter_env])  # actions in [-2, 2]
    model = make_model(env, policy_kwargs=dict(log_std_init=2.0))  # std ~ 7: most samples leave the bounds
    model.learn(N_STEPS)
    received = np.array(env.envs[0].unwrapped.received_actions)[:, 0]
    stored = collected(model, "actions")[:, 0]
    assert np.all(np.abs(received) <= 2.0) and np.any(np.abs(received) == 2.0), "the test needs clipped actions"
    np.testing.assert_allclose(stored * 2.0, received, rtol=1e-6)


@pytest.mark.parametrize("mu_bound", ["clip", "tanh"])
def test_bounded_mean_stays_in_bounds(mu_bound):
    mean = th.tensor([-3.0, -0.5, 0.5, 3.0])
    action = bound_action(mean, mu_bound)
    assert th.all(action.abs() <= 1.0)


def test_clip_bound_blocks_only_gradients_that_push_further_out():
    mean = th.tensor([-3.0, -0.5, 0.5, 3.0], requires_grad=True)
    # The critic wants larger actions everywhere: a descent step moves every mean up.
    (-bound_action(mean, "clip").sum()).backward()
    # -3 moves up, back toward the bounds: allowed. 3 would move further out: blocked. Inside: identity.
    np.testing.assert_array_equal(mean.grad.numpy(), [-1.0, -1.0, -1.0, 0.0])

    mean.grad = None
    (bound_action(mean, "clip").sum()).backward()  # now the critic wants smaller actions
    np.testing.assert_array_equal(mean.grad.numpy(), [0.0, 1.0, 1.0, 1.0])


def test_unbounded_option_passes_every_gradient():
    mean = th.tensor([-3.0, 3.0], requires_grad=True)
    (-bound_action(mean, "none").sum()).backward()
    np.testing.assert_array_equal(mean.grad.numpy(), [-1.0, -1.0])
