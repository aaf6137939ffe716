"""Read an HMFP entry of an rl-zoo style ``hyperparams/*.yml`` file into constructor arguments."""

import pathlib
from typing import Any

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
        "vec_env_wrapper",
        "frame_stack",
        "callback",
        "monitor_kwargs",
        "env_kwargs",
    }
)


def linear_schedule(initial_value: float):
    """rl-zoo's ``lin_<value>`` schedule: from ``initial_value`` down to 0 as progress goes 1 -> 0."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial_value

    return schedule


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
            kwargs[key] = linear_schedule(float(value[len("lin_") :]))
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = eval(kwargs["policy_kwargs"], {"nn": nn, "dict": dict})
    return kwargs


def normalize_kwargs(entry: dict[str, Any]) -> dict[str, Any] | None:
    """``VecNormalize`` keyword arguments of an entry (None: no normalisation)."""
    normalize = entry.get("normalize", False)
    if isinstance(normalize, str):
        return eval(normalize, {"dict": dict})
    return {} if normalize else None
