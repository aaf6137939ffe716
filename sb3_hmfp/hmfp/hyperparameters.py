"""The checks of HMFP's hyperparameters: each impossible value refused at construction with one line naming it."""

import warnings
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.her.her_replay_buffer import HerReplayBuffer

from sb3_hmfp.hmfp.policies import MU_BOUNDS

#: Parameters renamed in 0.2.0, old name -> new name: the old names still work for one release, with a DeprecationWarning.
RENAMED_PARAMETERS = {
    "off_policy_actor_weight": "dpg_weight",
    "off_policy_kl_coef": "dpg_kl_coef",
    "off_policy_target_kl": "dpg_target_kl",
}
#: Attributes of models saved before 0.2.0, old name -> new name: the renamed parameters and the critic-update counter.
RENAMED_ATTRIBUTES = {**RENAMED_PARAMETERS, "_n_off_policy_updates": "_n_critic_updates"}


def renamed_parameters(given: dict[str, Any]) -> dict[str, Any]:
    """
    Keyword arguments given under the earlier names of renamed parameters, under their current names, each with a
    ``DeprecationWarning``.

    :param given: the keyword arguments the constructor did not know
    :raises TypeError: for a name that is no earlier name, as Python does for an unknown keyword argument
    """
    for name in given:
        if name not in RENAMED_PARAMETERS:
            raise TypeError(f"HMFP.__init__() got an unexpected keyword argument {name!r}")
        warnings.warn(
            f"HMFP: {name} is renamed {RENAMED_PARAMETERS[name]}; the old name goes in the next release",
            DeprecationWarning,
            stacklevel=3,
        )
    return {RENAMED_PARAMETERS[name]: value for name, value in given.items()}


def with_current_names(entry: dict[str, Any]) -> dict[str, Any]:
    """A config entry with the earlier names of renamed parameters replaced by the current ones (its order kept)."""
    return {RENAMED_PARAMETERS.get(name, name): value for name, value in entry.items()}


def migrate_saved_attributes(attributes: dict[str, Any]) -> None:
    """Rename, in place, the attributes of a model saved before 0.2.0 (a loaded model's ``__dict__``)."""
    for old, new in RENAMED_ATTRIBUTES.items():
        if old in attributes:
            attributes[new] = attributes.pop(old)


def check_hyperparameters(params: dict[str, Any]) -> None:
    """Raise a ``ValueError`` naming the first impossible hyperparameter in ``params``."""

    def fail(name: str, requirement: str) -> None:
        raise ValueError(f"HMFP: {name} must be {requirement}, got {name}={params[name]!r}")

    # Every number below is compared as one: a string such as "0.001" is refused by name, not by a TypeError.
    numbers = ["gamma", "gae_lambda", "tau", "ent_coef", "vf_coef", "dpg_weight", "dpg_kl_coef", "target_policy_noise"]
    numbers += ["target_noise_clip", "max_grad_norm", "off_policy_max_grad_norm", "target_kl", "dpg_target_kl"]
    numbers += ["off_policy_gamma", "averaged_policy_tau", "learning_rate", "critic_learning_rate", "actor_learning_rate"]
    numbers += ["clip_range", "clip_range_vf"]
    optional = {"off_policy_max_grad_norm", "target_kl", "dpg_target_kl", "off_policy_gamma", "averaged_policy_tau"}
    optional |= {"actor_learning_rate", "clip_range_vf"}
    for name in numbers:
        value = params[name]
        is_number = isinstance(value, (int, float, np.number)) and not isinstance(value, bool)
        if not is_number and not callable(value) and not (value is None and name in optional):
            fail(name, "a number" + (" (or a schedule)" if "learning_rate" in name or "clip_range" in name else ""))

    positive_ints = ["n_steps", "batch_size", "n_epochs", "buffer_size", "off_policy_batch_size", "n_critics", "policy_delay"]
    for name in positive_ints:
        if not isinstance(params[name], (int, np.integer)) or params[name] < 1:
            fail(name, "an integer >= 1")
    if not isinstance(params["off_policy_n_steps"], (int, np.integer)) or params["off_policy_n_steps"] < 1:
        fail("off_policy_n_steps", "an integer >= 1")
    if params["off_policy_n_steps"] > 1 and params["replay_buffer_class"] is not None:
        fail("off_policy_n_steps", "1 with a replay_buffer_class of one's own (give that replay_buffer_kwargs)")
    if params["off_policy_n_steps"] > 1 and "n_steps" in (params["replay_buffer_kwargs"] or {}):
        raise ValueError(
            f"HMFP: off_policy_n_steps={params['off_policy_n_steps']} and replay_buffer_kwargs' "
            f"n_steps={params['replay_buffer_kwargs']['n_steps']} both set the n-step target's length: give one"
        )
    for name in ["n_off_policy_updates", "learning_starts", "critic_warmup_updates", "top_quantiles_to_drop_per_net"]:
        if not isinstance(params[name], (int, np.integer)) or params[name] < 0:
            fail(name, "an integer >= 0")
    if params["normalize_advantage"] and params["batch_size"] < 2:
        fail("batch_size", ">= 2 when normalize_advantage=True (a 1-sample advantage cannot be normalised)")
    if params["off_policy_batch_size"] > params["buffer_size"]:
        fail("off_policy_batch_size", f"<= buffer_size={params['buffer_size']}")
    for name in ["gamma", "gae_lambda", "tau"]:
        if not 0.0 <= params[name] <= 1.0:
            fail(name, "in [0, 1]")
    for name in ["learning_rate", "critic_learning_rate", "actor_learning_rate", "clip_range", "clip_range_vf"]:
        value = params[name]
        if value is not None and not callable(value) and not 0 < value < np.inf:
            fail(name, "a finite number > 0 (or a schedule)")
    for name in [
        "ent_coef",
        "vf_coef",
        "dpg_weight",
        "dpg_kl_coef",
        "target_policy_noise",
        "target_noise_clip",
    ]:
        if not 0 <= params[name] < np.inf:
            fail(name, "a finite number >= 0")
    for name in ["max_grad_norm", "off_policy_max_grad_norm", "target_kl", "dpg_target_kl"]:
        if params[name] is not None and not params[name] > 0:  # NaN fails too; inf means no limit
            fail(name, "> 0 or None")
    if params["off_policy_gamma"] is not None and not 0.0 <= params["off_policy_gamma"] <= 1.0:
        fail("off_policy_gamma", "in [0, 1] or None")
    if params["averaged_policy_tau"] is not None and not 0.0 < params["averaged_policy_tau"] <= 1.0:
        fail("averaged_policy_tau", "in (0, 1] or None")
    if params["mu_bound"] not in MU_BOUNDS:
        fail("mu_bound", f"one of {MU_BOUNDS}")
    replay_buffer_class = params["replay_buffer_class"]
    if replay_buffer_class is not None and issubclass(replay_buffer_class, HerReplayBuffer):
        raise ValueError(
            "HMFP does not support HerReplayBuffer: its goal relabelling changes rewards that PPO's half of the "
            "update never sees; use ReplayBuffer, DictReplayBuffer or NStepReplayBuffer"
        )
    if params["dpg_kl_coef"] > 0 and params["use_sde"]:
        raise ValueError(
            "dpg_kl_coef needs a state-independent log_std; with use_sde=True the Gaussian's std depends "
            "on the state: set dpg_kl_coef=0 or use_sde=False"
        )
    if params["dpg_target_kl"] is not None and not params["dpg_kl_coef"] > 0:
        raise ValueError("dpg_target_kl adapts the trust region's coefficient: give dpg_kl_coef > 0 as its start value")


def check_env_fits(action_space: spaces.Space, n_envs: int, params: dict[str, Any]) -> None:
    """
    Raise a ``ValueError`` where the environment cannot be learned with ``params``: an action space that is not a
    ``Box``, or a replay buffer too small for the off-policy updates ever to start.

    :param action_space: the environment's action space
    :param n_envs: its number of envs
    :param params: the constructor's arguments
    """
    if not isinstance(action_space, spaces.Box):
        raise ValueError(
            f"HMFP needs a continuous Box action space (its Q-critic and deterministic actor work on "
            f"real-valued actions), but the environment's action space is {action_space}"
        )
    if params["n_off_policy_updates"] > 0:
        # SB3's buffers hold ``buffer_size // n_envs`` steps of each env: fewer transitions than buffer_size.
        buffer_size, learning_starts = params["buffer_size"], params["learning_starts"]
        batch_size = params["off_policy_batch_size"]
        capacity = (buffer_size // n_envs) * n_envs
        needed = max(learning_starts, batch_size)
        if needed > capacity:
            raise ValueError(
                f"HMFP: the off-policy updates would never run: they wait for max(learning_starts={learning_starts}, "
                f"off_policy_batch_size={batch_size}) = {needed} transitions, but the replay buffer holds "
                f"at most {capacity} (buffer_size={buffer_size} over n_envs={n_envs} envs)"
            )
