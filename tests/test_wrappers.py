"""Training-only wrappers (a floor on the terminating reward, a cut of stalled episodes), kept off evaluations."""

import argparse

import numpy as np
import pytest
import yaml
from envs import CounterEnv, counter_env

from sb3_hmfp.checks import UsageError
from sb3_hmfp.wrappers import TerminalRewardFloor, TruncateOnStall
from sb3_hmfp.zoo.experiment import experiment_manager, setup, split_episode_wrappers


def rewards_of_one_episode(env) -> tuple[list[float], bool, bool]:
    env.reset(seed=0)
    rewards, terminated, truncated = [], False, False
    while not (terminated or truncated):
        _, reward, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        rewards.append(float(reward))
    return rewards, terminated, truncated


def test_the_floor_raises_the_terminating_steps_reward_only():
    env = TerminalRewardFloor(counter_env(max_episode_steps=5, terminate_at=3, reward=-100.0), floor=-10.0)
    assert rewards_of_one_episode(env) == ([-100.0, -100.0, -10.0], True, False)


def test_the_floor_leaves_a_truncated_step_and_a_terminating_reward_above_it():
    truncated = TerminalRewardFloor(counter_env(max_episode_steps=2, reward=-100.0), floor=-10.0)
    assert rewards_of_one_episode(truncated) == ([-100.0, -100.0], False, True)
    above = TerminalRewardFloor(CounterEnv(terminate_at=2, reward=-3.0), floor=-10.0)
    assert rewards_of_one_episode(above) == ([-3.0, -3.0], True, False)


def test_a_stall_truncates_once_the_windows_rewards_sum_below_the_minimum():
    stalled = TruncateOnStall(CounterEnv(terminate_at=10, reward=-1.0), window=3, min_return=-2.5)
    assert rewards_of_one_episode(stalled) == ([-1.0, -1.0, -1.0], False, True)
    assert stalled.step(np.zeros(1, dtype=np.float32))[4] == {"stalled": True}
    stalled.reset(seed=0)  # the window starts afresh with each episode
    assert not any(stalled.step(np.zeros(1, dtype=np.float32))[3] for _ in range(2))


def test_a_stall_leaves_progress_and_the_envs_own_episode_ends():
    walking = TruncateOnStall(counter_env(max_episode_steps=8, reward=1.0), window=3, min_return=0.0)
    assert rewards_of_one_episode(walking) == ([1.0] * 8, False, True)
    falling = TruncateOnStall(CounterEnv(terminate_at=3, reward=-1.0), window=3, min_return=0.0)
    assert rewards_of_one_episode(falling) == ([-1.0] * 3, True, False)  # terminated, not truncated as well


def test_train_env_wrapper_puts_the_wrappers_that_end_episodes_under_the_monitor():
    floor = {"sb3_hmfp.wrappers.TerminalRewardFloor": {"floor": -10.0}}
    stall = {"sb3_hmfp.wrappers.TruncateOnStall": {"window": 5}}
    assert split_episode_wrappers([floor, stall]) == ([floor], [stall])
    assert split_episode_wrappers("sb3_hmfp.wrappers.TruncateOnStall") == ([], ["sb3_hmfp.wrappers.TruncateOnStall"])
    assert split_episode_wrappers(None) == ([], [])


def experiment_with_train_env_wrapper(tmp_path, env_id: str, train_env_wrapper: list):
    """A tiny HMFP entry for ``env_id`` with the given ``train_env_wrapper``, set up as every entry point sets it up."""
    entry = dict(
        n_timesteps=64,
        policy="MlpPolicy",
        n_envs=1,
        n_steps=64,
        batch_size=64,
        learning_starts=0,
        buffer_size=1000,
        policy_kwargs="dict(net_arch=dict(pi=[8], vf=[8], qf=[8]))",
        train_env_wrapper=train_env_wrapper,
    )
    config = tmp_path / "hmfp.yml"
    config.write_text(yaml.safe_dump({env_id: entry}))
    experiment = experiment_manager(argparse.Namespace(), "hmfp", env_id, tmp_path, 64, 0, config=config)
    setup(experiment)
    return experiment


def test_train_env_wrapper_refuses_an_unknown_wrapper_and_bad_arguments_by_name(tmp_path):
    with pytest.raises(UsageError, match="no wrapper 'sb3_hmfp.wrappers.TruncateOnStal'"):
        split_episode_wrappers([{"sb3_hmfp.wrappers.TruncateOnStal": {"window": 5}}])
    with pytest.raises(UsageError, match="train_env_wrapper: TruncateOnStall: window=0 must be at least 1 step"):
        experiment_with_train_env_wrapper(tmp_path, "Pendulum-v1", [{"sb3_hmfp.wrappers.TruncateOnStall": {"window": 0}}])


def test_train_env_wrapper_cuts_the_training_envs_stalled_episodes_and_the_monitor_records_them(tmp_path):
    # Pendulum's reward is below 0 at every step: each training episode stalls at 10 steps, where the evaluation
    # env's runs to its 200-step limit. The training monitor records the 10-step episodes; the vec env marks them
    # truncated, with their terminal observation, so the agent bootstraps from them.
    experiment = experiment_with_train_env_wrapper(
        tmp_path, "Pendulum-v1", [{"sb3_hmfp.wrappers.TruncateOnStall": {"window": 10, "min_return": 0.0}}]
    )
    train_envs = experiment.create_envs(1, no_log=True)
    eval_env = experiment.create_envs(1, eval_env=True).envs[0]

    train_envs.reset()
    infos = [train_envs.step(np.zeros((1, 1), dtype=np.float32))[3][0] for _ in range(25)]
    ends = [i for i, info in enumerate(infos) if "terminal_observation" in info]
    assert ends == [9, 19]
    assert all(infos[i]["TimeLimit.truncated"] and infos[i]["stalled"] and infos[i]["episode"]["l"] == 10 for i in ends)
    assert train_envs.envs[0].get_wrapper_attr("episode_lengths") == [10, 10]  # the monitor, over the cut
    assert len(rewards_of_one_episode(eval_env)[0]) == 200


def test_train_env_wrapper_shapes_the_training_envs_and_never_the_evaluation_envs(tmp_path):
    # The lander, engines off, crashes: the env's -100 on the terminating step. The training env's agent sees the
    # floor; the evaluation env, and the training env's monitor under the wrapper, see the env's own reward.
    experiment = experiment_with_train_env_wrapper(
        tmp_path, "LunarLanderContinuous-v3", [{"sb3_hmfp.wrappers.TerminalRewardFloor": {"floor": -10.0}}]
    )
    train_env = experiment.create_envs(1, no_log=True).envs[0]
    eval_env = experiment.create_envs(1, eval_env=True).envs[0]

    shaped, terminated, _ = rewards_of_one_episode(train_env)
    own, eval_terminated, _ = rewards_of_one_episode(eval_env)
    assert terminated and eval_terminated and own[-1] == -100.0
    assert shaped == own[:-1] + [-10.0]
    assert train_env.get_wrapper_attr("episode_returns")[-1] == np.float32(sum(own))  # the monitor, under the floor
    assert not isinstance(eval_env, TerminalRewardFloor)
