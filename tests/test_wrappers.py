"""Training-only wrappers: the reward floor on terminating steps, and the entry key that keeps it off evaluations."""

import argparse

import numpy as np
import yaml
from envs import CounterEnv, counter_env

from sb3_hmfp.wrappers import TerminalRewardFloor
from sb3_hmfp.zoo.experiment import experiment_manager, setup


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


def test_train_env_wrapper_shapes_the_training_envs_and_never_the_evaluation_envs(tmp_path):
    # The lander, engines off, crashes: the env's -100 on the terminating step. The training env's agent sees the
    # floor; the evaluation env, and the training env's monitor under the wrapper, see the env's own reward.
    entry = dict(
        n_timesteps=64,
        policy="MlpPolicy",
        n_envs=1,
        n_steps=64,
        batch_size=64,
        learning_starts=0,
        buffer_size=1000,
        policy_kwargs="dict(net_arch=dict(pi=[8], vf=[8], qf=[8]))",
        train_env_wrapper=[{"sb3_hmfp.wrappers.TerminalRewardFloor": {"floor": -10.0}}],
    )
    config = tmp_path / "hmfp.yml"
    config.write_text(yaml.safe_dump({"LunarLanderContinuous-v3": entry}))
    experiment = experiment_manager(argparse.Namespace(), "hmfp", "LunarLanderContinuous-v3", tmp_path, 64, 0, config=config)
    setup(experiment)
    train_env = experiment.create_envs(1, no_log=True).envs[0]
    eval_env = experiment.create_envs(1, eval_env=True).envs[0]

    shaped, terminated, _ = rewards_of_one_episode(train_env)
    own, eval_terminated, _ = rewards_of_one_episode(eval_env)
    assert terminated and eval_terminated and own[-1] == -100.0
    assert shaped == own[:-1] + [-10.0]
    assert train_env.get_wrapper_attr("episode_returns")[-1] == np.float32(sum(own))  # the monitor, under the floor
    assert not isinstance(eval_env, TerminalRewardFloor)
