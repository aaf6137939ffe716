"""
Read an HMFP entry of an rl-zoo style ``hyperparams/*.yml`` file into constructor arguments and envs, for scripts
that build HMFP themselves. The entry points (the main job, ``train``, the benchmark) build theirs with rl-zoo's
``ExperimentManager`` (``sb3_hmfp.zoo.experiment``).
"""

import pathlib
from typing import Any

import numpy as np
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from torch import nn

#: The project's own rl-zoo style config file.
DEFAULT_HYPERPARAMS = pathlib.Path(__file__).resolve().parent / "hyperparams" / "hmfp.yml"

#: Keys of an rl-zoo entry that describe the experiment rather than the algorithm.
EXPERIMENT_KEYS = frozenset(
    {
        "n_timesteps",
        "n_envs",
        "normalize",
        "policy",
        "env_wrapper",
        "train_env_wrapper",
        "vec_env_wrapper",
        "frame_stack",
        "callback",
        "monitor_kwargs",
        "env_kwargs",
    }
)


def evaluation_seed(seed: int, stream: int) -> int:
    """
    The seed of a run's evaluation envs (``VecEnv.seed``), drawn from the run's seed and the stream's number by
    NumPy's ``SeedSequence``. ``VecEnv.seed(s)`` seeds env i with s + i, so ``seed + stream`` would give runs
    seeded s and s + 1 all but one of their evaluation envs' episodes in common; these seeds lie far apart.

    :param seed: the run's seed
    :param stream: which of the run's evaluation streams (e.g. its periodic and its best model's evaluations)
    """
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


def parse_schedule(key: str, value: str) -> LinearSchedule:
    """
    rl-zoo's ``lin_<initial value>`` schedule string as SB3's ``LinearSchedule``: from the initial value down to 0
    as the remaining progress goes from 1 to 0 (picklable, so that a saved model keeps it). The one parser of
    such strings, for the main job's configs and for rl-zoo's (HMFP's own learning rates).

    :raises ValueError: naming ``key`` when ``value`` is not ``lin_<number>``
    """
    kind, _, initial = value.partition("_")
    try:
        if kind != "lin":
            raise ValueError
        return LinearSchedule(float(initial), 0.0, 1.0)
    except ValueError:
        raise ValueError(f"Invalid value for {key}: {value!r} (expected a number or 'lin_<initial value>')") from None


def load_entry(env_id: str, path: str | pathlib.Path = DEFAULT_HYPERPARAMS) -> dict[str, Any]:
    """
    Return the raw entry for ``env_id`` in the yml file at ``path``.

    :raises KeyError: naming the file and listing its entries when ``env_id`` has none
    """
    from sb3_hmfp.checks import read_yml

    path = pathlib.Path(path)
    entries = read_yml(path)
    if env_id not in entries:
        raise KeyError(f"{path} has no entry for {env_id!r}; its entries are: {', '.join(sorted(entries))}")
    return dict(entries[env_id])


def to_hmfp_kwargs(entry: dict[str, Any]) -> dict[str, Any]:
    """
    Turn a raw entry into HMFP keyword arguments, as rl-zoo does: ``policy_kwargs`` strings are
    evaluated (with ``nn`` in scope), ``lin_<x>`` strings become linear schedules.
    """
    kwargs = {key: value for key, value in entry.items() if key not in EXPERIMENT_KEYS}
    for key, value in kwargs.items():
        if isinstance(value, str) and value.startswith("lin_"):
            kwargs[key] = parse_schedule(key, value)
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = eval(kwargs["policy_kwargs"], {"nn": nn, "dict": dict})
    return kwargs


def normalize_kwargs(entry: dict[str, Any]) -> dict[str, Any] | None:
    """``VecNormalize`` keyword arguments of an entry (None: no normalisation)."""
    normalize = entry.get("normalize", False)
    if isinstance(normalize, str):
        return eval(normalize, {"dict": dict})
    return {} if normalize else None


def make_envs(env_id: str, n_envs: int, seed: int, normalize: dict | None, training: bool) -> VecEnv:
    """A ``DummyVecEnv`` of monitored envs, wrapped in ``VecNormalize`` when ``normalize`` is not None."""
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed)
    if normalize is not None:
        env = VecNormalize(env, training=training, **normalize)
        if not training:
            env.norm_reward = False
    return env
