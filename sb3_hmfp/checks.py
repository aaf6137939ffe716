"""
Checks of command-line input shared by every entry point (the main job, the rl-zoo commands, the benchmark):
each turns bad input into a ``UsageError`` whose message is the one line shown to the user. Needs only
Gymnasium, so that the main job runs without the ``zoo`` extra.
"""

import difflib
import importlib
import importlib.util
import pathlib

import gymnasium as gym
import yaml


class UsageError(Exception):
    """Bad input on the command line: its message is the one line shown to the user."""


def close_matches(word: str, choices: list[str]) -> str:
    matches = difflib.get_close_matches(word, choices, n=3, cutoff=0.5)
    return f" (did you mean {', '.join(repr(m) for m in matches)}?)" if matches else ""


def check_positive(flag: str, value: float | None, allow_none: bool = True) -> None:
    """Refuse a budget, frequency or count that is not a positive finite number (None: not given, if allowed)."""
    if value is None and allow_none:
        return
    if value is None or not 0 < value < float("inf"):
        raise UsageError(f"{flag} must be a positive number, got {value}")


def check_distinct(flag: str, values: list) -> None:
    """Refuse a list flag that names a value twice (it would be silently merged)."""
    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise UsageError(f"{flag} names {', '.join(repeated)} more than once")


def check_env(env_id: str, gym_packages: list[str]) -> None:
    for module in gym_packages:
        importlib.import_module(module)
    if env_id not in gym.envs.registry:
        raise UsageError(f"unknown --env {env_id!r}{close_matches(env_id, list(gym.envs.registry))}")


def read_yml(path: str | pathlib.Path) -> dict:
    """
    The entries of an rl-zoo style yml file.

    :raises UsageError: naming the file (and the line) when it is missing, is no valid YAML or holds no mapping
    """
    path = pathlib.Path(path)
    try:
        entries = yaml.safe_load(path.read_text())
    except OSError as error:
        raise UsageError(f"cannot read the config file {path}: {error.strerror or error}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f", line {mark.line + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise UsageError(f"{path}{where} is not valid YAML: {problem}") from None
    if entries is None:
        return {}
    if not isinstance(entries, dict):
        raise UsageError(f"{path} holds no entries (a YAML mapping of env ids), but a {type(entries).__name__}")
    return entries


def changed_keys(trained_with: dict, current: dict) -> list[str]:
    """The keys whose values differ between a run's recorded config entry and the one it would go on with, sorted."""
    return sorted(key for key in {*trained_with, *current} if trained_with.get(key) != current.get(key))


def check_output_folder(flag: str, folder: str | pathlib.Path) -> None:
    """Refuse an output folder that is a file or cannot be written to (created if missing)."""
    folder = pathlib.Path(folder)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{flag} {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise UsageError(f"{flag} {folder} cannot be written to ({error.strerror or error})") from None


#: rl-zoo's algorithms that need one kind of action space (the others, such as PPO, A2C or TRPO, take both kinds).
DISCRETE_ONLY = {"dqn", "qrdqn"}
CONTINUOUS_ONLY = {"hmfp", "ddpg", "td3", "sac", "tqc", "crossq"}


def check_algo_fits_env(flag: str, algo: str, env_id: str) -> None:
    """Refuse an algorithm that cannot act in the env's action space (DQN on a continuous env, HMFP on a discrete one)."""
    if algo not in DISCRETE_ONLY | CONTINUOUS_ONLY:
        return
    try:
        env = gym.make(env_id)
    except gym.error.DependencyNotInstalled:  # e.g. a MuJoCo env without gymnasium[mujoco]: the later checks say why
        return
    try:
        action_space = env.action_space
    finally:
        env.close()
    continuous = isinstance(action_space, gym.spaces.Box)
    if continuous and algo in DISCRETE_ONLY or not continuous and algo in CONTINUOUS_ONLY:
        needs = "a Discrete" if algo in DISCRETE_ONLY else "a continuous Box"
        raise UsageError(f"{flag} {algo} needs {needs} action space, but {env_id}'s is {action_space}")


def require_zoo(command: str) -> None:
    """Refuse, in one line naming the extra, an rl-zoo command on an install without the ``zoo`` extra."""
    if importlib.util.find_spec("rl_zoo3") is None:
        raise SystemExit(f'error: {command} needs rl-zoo, which the zoo extra installs: pip install "sb3-hmfp[zoo]"')


def check_log_folder(flag: str, folder: str | pathlib.Path) -> None:
    """Refuse a log folder that is a file (rl-zoo would fail deep inside on it)."""
    if pathlib.Path(folder).exists() and not pathlib.Path(folder).is_dir():
        raise UsageError(f"{flag} {folder} is a file, not a folder")
