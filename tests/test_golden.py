"""
Golden fingerprints: what fixed-seed short trainings learn, one per option set, bit for bit.

Each case trains HMFP for a few rollouts on the CPU with one torch thread and a fixed seed, then records what the
model computes on fixed inputs: its deterministic actions (``predict``, so through the averaged policy where there is
one), its value head, its Q-networks and their targets. ``tests/golden/fingerprints.json`` holds what the code
learned when the file was recorded; a refactor of the algorithm must leave every number identical, which keeps the
committed results valid. Float results depend on the CPU's kernels, so the numbers are compared where they were
recorded (the same torch version, CPU instruction set and architecture); elsewhere the test says so and skips.

Re-record, on an unchanged commit only and only for a change that is meant to change learning:
``HMFP_RECORD_GOLDEN=1 python -m pytest tests/test_golden.py``.
"""

import json
import os
import pathlib
import platform
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from envs import DictObsWrapper
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import FakeImageEnv
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_hmfp import HMFP

FINGERPRINTS = pathlib.Path(__file__).parent / "golden" / "fingerprints.json"
RECORD = os.environ.get("HMFP_RECORD_GOLDEN") == "1"

#: A short training that every case starts from: 2 envs, rollouts of 64 steps, 16 off-policy updates of 32 per rollout
#: from 128 stored transitions on, small networks.
SHORT = dict(
    n_steps=64,
    batch_size=32,
    n_epochs=2,
    learning_starts=128,
    n_off_policy_updates=16,
    off_policy_batch_size=32,
    policy_kwargs=dict(net_arch=dict(pi=[16, 16], vf=[16, 16], qf=[32, 32])),
)
TIMESTEPS = 512


def pendulum(n_envs: int = 2, wrapper: Any = None) -> DummyVecEnv:
    return make_vec_env("Pendulum-v1", n_envs=n_envs, seed=0, wrapper_class=wrapper)


def image_env() -> DummyVecEnv:
    def make(rank: int) -> gym.Env:
        env = FakeImageEnv(screen_height=36, screen_width=36, n_channels=1, discrete=False)
        env.observation_space.seed(rank)  # its observations are samples of the space, whose generator is its own
        return env

    return DummyVecEnv([lambda: make(0), lambda: make(1)])


def policy_kwargs(**extra: Any) -> dict[str, Any]:
    return {**SHORT["policy_kwargs"], **extra}


#: Each case: how its env is made and HMFP's arguments on top of ``SHORT``.
CASES: dict[str, tuple[Any, dict[str, Any]]] = {
    "paper": (pendulum, {}),
    "td3_options": (
        lambda: VecNormalize(pendulum(), norm_reward=False),
        dict(
            n_critics=2,
            policy_delay=2,
            target_policy_noise=0.2,
            target_noise_clip=0.5,
            tau=0.02,
            off_policy_gamma=0.98,
            off_policy_max_grad_norm=10.0,
            actor_learning_rate=5e-4,
            critic_learning_rate=1e-3,
        ),
    ),
    "quantile_critic": (
        pendulum,
        dict(n_critics=2, top_quantiles_to_drop_per_net=1, policy_kwargs=policy_kwargs(n_quantiles=5)),
    ),
    "trust_region_averaged_policy": (
        pendulum,
        dict(dpg_kl_coef=10.0, dpg_target_kl=0.02, averaged_policy_tau=0.1, critic_warmup_updates=8),
    ),
    "n_step_targets": (pendulum, dict(off_policy_n_steps=3, off_policy_gamma=0.98)),
    "gsde": (pendulum, dict(use_sde=True, policy_kwargs=policy_kwargs(log_std_init=-1.0))),
    "cnn_policy": (
        image_env,
        dict(
            policy="CnnPolicy",
            policy_kwargs=dict(net_arch=dict(pi=[16], vf=[16], qf=[16]), features_extractor_kwargs=dict(features_dim=32)),
        ),
    ),
    "multi_input_policy": (lambda: pendulum(wrapper=DictObsWrapper), dict(policy="MultiInputPolicy")),
}


def train(case: str) -> HMFP:
    make_env, kwargs = CASES[case]
    kwargs = {**SHORT, **kwargs}
    policy = kwargs.pop("policy", "MlpPolicy")
    model = HMFP(policy, make_env(), seed=0, device="cpu", **kwargs)
    return model.learn(TIMESTEPS)


def train_from_ppo() -> HMFP:
    ppo = PPO(
        "MlpPolicy",
        pendulum(),
        n_steps=64,
        batch_size=32,
        n_epochs=2,
        seed=0,
        device="cpu",
        policy_kwargs=dict(net_arch=dict(pi=[16, 16], vf=[16, 16])),
    )
    ppo.learn(256)
    model = HMFP.from_ppo(
        ppo,
        device="cpu",
        seed=0,
        learning_starts=128,
        n_off_policy_updates=16,
        off_policy_batch_size=32,
        critic_warmup_updates=16,
        policy_kwargs=dict(net_arch=dict(qf=[32, 32])),
    )
    return model.learn(TIMESTEPS, reset_num_timesteps=False)


def fixed_inputs(model: HMFP, n: int = 4) -> tuple[Any, np.ndarray]:
    """Observations and actions ([-1, 1], the critic's scale) drawn from the model's spaces by a fixed generator."""
    space = model.observation_space
    space.seed(123)
    samples = [space.sample() for _ in range(n)]
    if isinstance(space, gym.spaces.Dict):
        observations: Any = {key: np.stack([s[key] for s in samples]) for key in space.spaces}
    else:
        observations = np.stack(samples)
    actions = np.random.default_rng(7).uniform(-1, 1, size=(n, *model.action_space.shape)).astype(np.float32)
    return observations, actions


def fingerprint(model: HMFP) -> dict[str, list[float]]:
    observations, actions = fixed_inputs(model)
    policy = model.policy
    obs_tensor, _ = policy.obs_to_tensor(observations)
    action_tensor = th.as_tensor(actions)
    with th.no_grad():
        qs = policy.critic(obs_tensor, action_tensor)
        target_qs = policy.critic_target(obs_tensor, action_tensor)
        if isinstance(qs, tuple):
            qs, target_qs = th.cat(qs, dim=1), th.cat(target_qs, dim=1)
        numbers = {
            "actions": model.predict(observations, deterministic=True)[0],
            "policy_actions": policy.predict(observations, deterministic=True)[0],
            "values": policy.predict_values(obs_tensor).numpy(),
            "q": qs.numpy(),
            "target_q": target_qs.numpy(),
            "log_std": policy.log_std.detach().numpy(),
        }
    return {key: np.asarray(value, dtype=np.float64).ravel().tolist() for key, value in numbers.items()}


def machine_key() -> str:
    """
    Where float results can be compared bit for bit: the versions of the libraries that compute them (torch, NumPy for
    the environments, Gymnasium and SB3), the CPU kernels torch dispatches to, and the machine.
    """
    import stable_baselines3

    versions = (
        f"torch {th.__version__}, numpy {np.__version__}, gymnasium {gym.__version__}, sb3 {stable_baselines3.__version__}"
    )
    return f"{versions}, {th.backends.cpu.get_cpu_capability()}, {platform.machine()}"


def recorded() -> dict[str, Any]:
    return json.loads(FINGERPRINTS.read_text()) if FINGERPRINTS.exists() else {"machine": machine_key(), "cases": {}}


@pytest.mark.parametrize("case", [*CASES, "from_ppo"])
def test_learning_is_unchanged_bit_for_bit(case):
    model = train_from_ppo() if case == "from_ppo" else train(case)
    assert model.replay_buffer.size() > 0 and model.num_timesteps >= TIMESTEPS
    numbers = fingerprint(model)
    golden = recorded()
    if RECORD:
        golden["machine"] = machine_key()
        golden["cases"][case] = numbers
        FINGERPRINTS.parent.mkdir(exist_ok=True)
        FINGERPRINTS.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        return
    if golden["machine"] != machine_key():
        pytest.skip(f"fingerprints recorded with {golden['machine']}; this machine has {machine_key()}")
    assert case in golden["cases"], f"no fingerprint recorded for {case}: record it with HMFP_RECORD_GOLDEN=1"
    for key, expected in golden["cases"][case].items():
        assert numbers[key] == expected, f"{case}: {key} changed from {expected} to {numbers[key]}"


def test_the_fingerprint_sees_a_one_update_change():
    """The fingerprint is sensitive: one more off-policy update in a rollout changes it."""
    make_env, kwargs = CASES["paper"]
    base = fingerprint(HMFP("MlpPolicy", make_env(), seed=0, device="cpu", **{**SHORT, **kwargs}).learn(TIMESTEPS))
    changed = {**SHORT, **kwargs, "n_off_policy_updates": SHORT["n_off_policy_updates"] + 1}
    other = fingerprint(HMFP("MlpPolicy", make_env(), seed=0, device="cpu", **changed).learn(TIMESTEPS))
    assert base["q"] != other["q"] and base["actions"] != other["actions"]
