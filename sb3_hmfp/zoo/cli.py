"""
Checks and defaults in front of rl-zoo's own ``train`` / ``enjoy`` commands.

rl-zoo does the work (its ``ExperimentManager`` as :class:`~sb3_hmfp.zoo.experiment.ZooExperiment`, callbacks,
Optuna); this module only makes ``--algo hmfp`` known, points it at the project's ``hyperparams/hmfp.yml``, gives
sweeps a persistent storage by default, and turns rl-zoo's deep tracebacks on bad input into one clear line.
"""

import argparse
import inspect
import math
import os
import pathlib
import random
import re
import sys
import time
from collections.abc import Callable
from typing import Any

from sb3_hmfp import HMFP
from sb3_hmfp.checks import (
    UsageError,
    check_algo_fits_env,
    check_env,
    check_log_folder,
    check_positive,
    close_matches,
    read_yml,
)
from sb3_hmfp.config import DEFAULT_HYPERPARAMS, EXPERIMENT_KEYS
from sb3_hmfp.hmfp.hyperparameters import RENAMED_PARAMETERS
from sb3_hmfp.zoo.registration import ALGO_NAME, register


def command_line(prepare: Callable[[list[str]], Any], argv: list[str] | None) -> Any:
    """``prepare(argv)`` (``sys.argv[1:]`` by default), with a ``UsageError`` turned into one line and exit status 1."""
    try:
        return prepare(list(sys.argv[1:] if argv is None else argv))
    except UsageError as error:
        raise SystemExit(f"error: {error}") from None


#: Query-string keys of a database URL that carry a password (libpq's and the drivers' names).
PASSWORD_QUERY_KEYS = ("password", "passwd", "pwd")


def hide_password(url: str) -> str:
    """The storage URL with its password replaced by ``***``, in the userinfo or the query string (safe to print or log)."""
    try:
        from sqlalchemy.engine import make_url

        parsed = make_url(url)
        hidden = {key: "***" for key in parsed.query if key.lower() in PASSWORD_QUERY_KEYS}
        return parsed.update_query_dict(hidden).render_as_string(hide_password=True).replace("%2A%2A%2A", "***")
    except Exception:
        url = re.sub(rf"(?i)([?&](?:{'|'.join(PASSWORD_QUERY_KEYS)})=)[^&]*", r"\1***", url)
        return url if "@" not in url else url.split("://", 1)[0] + "://***@" + url.rsplit("@", 1)[1]


def check_algo(algo: str) -> None:
    from rl_zoo3 import ALGOS

    register()
    if algo not in ALGOS:
        raise UsageError(f"unknown --algo {algo!r}{close_matches(algo, list(ALGOS))}; known: {', '.join(sorted(ALGOS))}")


def config_path(algo: str, conf_file: str | None) -> pathlib.Path | None:
    """The yml file rl-zoo will read for ``algo`` (None: a python-module config we cannot check)."""
    if conf_file is not None:
        return pathlib.Path(conf_file) if conf_file.endswith((".yml", ".yaml")) else None
    if algo == ALGO_NAME:
        return DEFAULT_HYPERPARAMS
    import rl_zoo3

    return pathlib.Path(rl_zoo3.__file__).parent / "hyperparams" / f"{algo}.yml"


def config_entry_name(entries: dict, env_id: str, earlier_version: bool = False) -> str | None:
    """
    The entry of an rl-zoo yml file that ``env_id`` trains with: its own, else (with ``earlier_version``) that of the
    newest earlier version of the same env, else the file's ``default``.

    :param entries: the file's entries
    :param env_id: a Gymnasium id (``HalfCheetah-v5``)
    :param earlier_version: whether an earlier version's entry stands in for a missing one (rl-zoo names its MuJoCo
        entries for the v4 envs, which a benchmark runs unchanged on v5)
    :return: the entry's name (None: the file has none for ``env_id``)
    """
    if env_id in entries:
        return env_id
    match = re.fullmatch(r"(.+)-v(\d+)", env_id)
    if earlier_version and match:
        name, version = match[1], int(match[2])
        for earlier in range(version - 1, -1, -1):
            if f"{name}-v{earlier}" in entries:
                return f"{name}-v{earlier}"
    return "default" if "default" in entries else None


def check_config_entry(path: pathlib.Path, env_id: str, earlier_version: bool = False) -> str:
    """
    :return: the name of the entry of the yml file at ``path`` that ``env_id`` trains with (see ``config_entry_name``)
    :raises UsageError: naming the file when it is missing or has no such entry
    """
    if not path.is_file():
        raise UsageError(f"config file {path} does not exist")
    entries = read_yml(path)
    name = config_entry_name(entries, env_id, earlier_version)
    if name is None:
        raise UsageError(f"{path} has no entry for {env_id!r}; its entries are: {', '.join(sorted(entries))}")
    return name


def check_hmfp_hyperparams(overrides: dict[str, Any]) -> None:
    accepted = set(inspect.signature(HMFP.__init__).parameters) - {"self", "env", "_init_setup_model", "renamed"}
    accepted |= EXPERIMENT_KEYS | set(RENAMED_PARAMETERS)
    for name in overrides:
        if name not in accepted:
            raise UsageError(f"-params: HMFP takes no hyperparameter {name!r}{close_matches(name, sorted(accepted))}")


def check_params_values(items: list[str]) -> None:
    """
    Refuse ``-params`` items that rl-zoo could not read: each must be ``name:value``, the value a Python
    expression (rl-zoo evaluates it: a number, a quoted string such as ``'lin_0.001'``, ``dict(...)``, ``nn.Tanh``).
    """
    from rl_zoo3 import utils as rl_zoo3_utils

    for item in items:
        name, sep, value = item.partition(":")
        if not sep or not name:
            raise UsageError(f"-params {item!r}: expected name:value")
        try:
            evaluated = eval(value, dict(vars(rl_zoo3_utils)))  # as rl-zoo's StoreDict evaluates it, in its namespace
        except Exception as error:
            hint = f" (a schedule is a string: {name}:\"'{value}'\")" if value.startswith("lin_") else ""
            raise UsageError(
                f"-params {item!r}: {value!r} is not a value rl-zoo can read ({type(error).__name__}){hint}"
            ) from None
        if isinstance(evaluated, float) and not math.isfinite(evaluated):
            # A schedule wrapper (rl-zoo wraps every learning rate) would hide it from HMFP's own check.
            raise UsageError(f"-params {item!r}: {name} must be a finite number, got {evaluated}")


def default_storage(log_folder: str, algo: str, env_id: str) -> str:
    """Where a sweep without ``--storage`` keeps its study: an Optuna journal file under the log folder."""
    return str(pathlib.Path(log_folder) / "optuna" / f"{algo}_{env_id}.log")


def check_storage(storage: str) -> None:
    """Refuse a malformed storage URL or an unreachable database with one line (password hidden)."""
    if storage.endswith(".log"):
        parent = pathlib.Path(storage).parent
        if parent.exists() and not parent.is_dir():
            raise UsageError(f"--storage {storage}: {parent} is not a folder")
        return
    from sqlalchemy import create_engine
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    shown = hide_password(storage)
    try:
        url = make_url(storage)
        url.port  # noqa: B018 (a port that is no number fails here, not deep in the driver)
    except ValueError:
        raise UsageError(f"--storage {shown!r} is not a storage URL: its port must be a number") from None
    except ArgumentError:
        raise UsageError(
            f"--storage {shown!r} is not a storage URL: use a journal file (path ending in .log), "
            "sqlite:///path.db or postgresql://user:password@host:port/database"
        ) from None
    url = make_url(with_psycopg_driver(storage))
    connect_args = {"connect_timeout": 5} if url.get_backend_name() in ("postgresql", "mysql") else {}
    try:
        engine = create_engine(url, connect_args=connect_args)
    except (NoSuchModuleError, ModuleNotFoundError, ImportError) as error:
        raise UsageError(f"--storage {shown}: unsupported database driver ({error})") from None
    try:
        with engine.connect():
            pass
    except Exception as error:
        reason = str(getattr(error, "orig", error)).strip().splitlines()[0]
        raise UsageError(f"--storage {shown}: cannot reach the database ({reason})") from None
    finally:
        engine.dispose()
    ensure_rdb_schema(storage)


def with_psycopg_driver(storage: str) -> str:
    """
    A ``postgresql://`` URL with the driver named: ``postgresql+psycopg://``, the psycopg 3 driver that the ``zoo``
    extra installs (SQLAlchemy before 2.1, the newest on Python 3.10, would pick psycopg2 for a bare
    ``postgresql://``). Other storages are returned unchanged.
    """
    if "://" not in storage:
        return storage
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    try:
        url = make_url(storage)
    except (ArgumentError, ValueError):
        return storage
    if url.drivername != "postgresql":
        return storage
    return url.set(drivername="postgresql+psycopg").render_as_string(hide_password=False)


def move_password_to_environment(storage: str) -> str:
    """
    For a PostgreSQL URL with a password: put the password in ``PGPASSWORD`` (read by libpq) and return
    the URL without it, so that nothing rl-zoo or Optuna prints, stores or pickles (the study's command,
    the sweep report) holds the password. Other URLs are returned unchanged.
    """
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    if "://" not in storage:  # a journal file: no password
        return storage
    storage = with_psycopg_driver(storage)
    try:
        url = make_url(storage)
    except (ArgumentError, ValueError):  # malformed: nothing to move (check_storage says what is wrong)
        return storage
    in_query = [key for key in url.query if key.lower() in PASSWORD_QUERY_KEYS]
    if url.get_backend_name() != "postgresql" or (url.password is None and not in_query):
        return storage
    password = url.password if url.password is not None else url.query[in_query[0]]
    os.environ["PGPASSWORD"] = str(password if isinstance(password, str) else password[0])
    return url._replace(password=None).difference_update_query(in_query).render_as_string(hide_password=False)


def ensure_rdb_schema(storage: str, attempts: int = 10) -> None:
    """
    Create Optuna's tables in an empty database. Workers started together on a fresh database race to
    create them (PostgreSQL then refuses the second ``CREATE TYPE``); the loser retries and finds them made.
    """
    import optuna
    from sqlalchemy.exc import IntegrityError, OperationalError, ProgrammingError

    for attempt in range(attempts):
        try:
            optuna.storages.RDBStorage(with_psycopg_driver(storage)).remove_session()
            return
        except (IntegrityError, ProgrammingError, OperationalError):
            if attempt == attempts - 1:
                raise
            time.sleep(0.2 + random.random())


def _train_parser() -> argparse.ArgumentParser:
    # Only the flags this module checks; everything is passed on to rl-zoo untouched.
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("-conf", "--conf-file", default=None)
    parser.add_argument("--storage", default=None)
    parser.add_argument("--study-name", default=None)
    parser.add_argument("-optimize", "--optimize-hyperparameters", action="store_true")
    parser.add_argument("-params", "--hyperparams", nargs="+", default=[])
    parser.add_argument("--gym-packages", nargs="+", default=[])
    parser.add_argument("-f", "--log-folder", default="logs")
    parser.add_argument("-n", "--n-timesteps", type=int, default=-1)
    parser.add_argument("-i", "--trained-agent", default="")
    parser.add_argument("--n-trials", type=int, default=500)
    return parser


def split_equals(argv: list[str]) -> list[str]:
    """``--flag=value`` tokens as ``--flag value``, as argparse reads both, so that a value can be found and replaced."""
    out: list[str] = []
    for token in argv:
        if token.startswith("--") and "=" in token:
            out.extend(token.split("=", 1))
        else:
            out.append(token)
    return out


def sweep_storage(argv: list[str]) -> tuple[str, str] | None:
    """(storage, study name) of a sweep's arguments as ``prepare_train_args`` returns them (None: no sweep)."""
    args, _ = _train_parser().parse_known_args(argv)
    return (args.storage, args.study_name) if args.optimize_hyperparameters else None


def prepare_train_args(argv: list[str]) -> list[str]:
    """
    Check ``rl_zoo3.train`` arguments and add the HMFP defaults; return the arguments to hand to rl-zoo.

    :raises UsageError: on an unknown algorithm or env, a missing config entry, an unknown HMFP
        hyperparameter or a bad storage
    """
    register()
    if any(flag in argv for flag in ("-h", "--help")):
        print("sb3_hmfp.train: rl-zoo's train, with --algo hmfp; -n/--n-timesteps, when given, must be >= 1 (left out: the")
        print("config's n_timesteps); --resume continues the newest run of --algo on --env in -f from its newest complete")
        print("checkpoint (written every --save-freq steps) to its budget. rl-zoo's flags:")
        return argv
    argv = split_equals(argv)
    try:
        args, _ = _train_parser().parse_known_args(argv)
    except SystemExit:
        raise UsageError("bad arguments (see --help)") from None
    if args.n_timesteps != -1 or given("-n", "--n-timesteps", argv):
        # Left out, rl-zoo's -1 means the config's budget; given, -1, 0 or less would silently mean that too.
        check_positive("-n/--n-timesteps", args.n_timesteps)
    if args.optimize_hyperparameters:
        check_positive("--n-trials", args.n_trials)
    check_algo(args.algo)
    check_env(args.env, args.gym_packages)
    check_log_folder("-f/--log-folder", args.log_folder)
    path = config_path(args.algo, args.conf_file)
    if path is not None:
        check_config_entry(path, args.env, earlier_version=True)
    check_algo_fits_env("--algo", args.algo, args.env)
    argv = list(argv)
    if args.algo == ALGO_NAME and args.conf_file is None:
        argv += ["--conf-file", str(DEFAULT_HYPERPARAMS)]
    check_params_values(args.hyperparams)
    if args.algo == ALGO_NAME:
        check_hmfp_hyperparams(dict(item.split(":", 1) for item in args.hyperparams if ":" in item))
    if args.trained_agent and not pathlib.Path(args.trained_agent).is_file():
        raise UsageError(f"-i/--trained-agent {args.trained_agent}: no such model file")
    if args.storage is not None and not args.optimize_hyperparameters:
        # rl-zoo ignores it then, but writes every argument to args.yml: never with a password in it.
        argv[argv.index(args.storage)] = move_password_to_environment(args.storage)
    if args.optimize_hyperparameters:
        if args.storage is None:
            argv += ["--storage", default_storage(args.log_folder, args.algo, args.env)]
        else:
            check_storage(args.storage)
            argv[argv.index(args.storage)] = move_password_to_environment(args.storage)
        if args.study_name is None:
            argv += ["--study-name", f"{args.algo}_{args.env}"]
    return argv


def train_resume_point(argv: list[str]) -> tuple[pathlib.Path, int | None]:
    """
    The run that ``train --resume`` continues, the newest one of ``--algo`` on ``--env`` in ``-f``, and the step count
    of its newest complete checkpoint (``sb3_hmfp.checkpoints.resume_point``), from which it goes on to its budget
    (``-n``, else its config entry's ``n_timesteps``); None for a run whose final model has that budget already.

    :param argv: the arguments as :func:`prepare_train_args` returns them, ``--resume`` left out
    :raises UsageError: with ``-i`` or a sweep, for no run, or a run without a complete checkpoint
    """
    from huggingface_sb3 import EnvironmentName
    from rl_zoo3.utils import get_latest_run_id
    from stable_baselines3.common.save_util import load_from_zip_file

    from sb3_hmfp.checkpoints import resume_point
    from sb3_hmfp.checks import read_yml

    args, _ = _train_parser().parse_known_args(argv)
    if args.trained_agent or args.optimize_hyperparameters or args.algo == "ars":
        raise UsageError("--resume continues a run of train (not with -i, -optimize or --algo ars)")
    env_name, runs = EnvironmentName(args.env), pathlib.Path(args.log_folder) / args.algo
    latest = get_latest_run_id(str(runs), env_name)
    if latest == 0:
        raise UsageError(f"--resume: no {args.algo} run of {args.env} in {runs} to continue")
    folder = runs / f"{env_name}_{latest}"
    budget = args.n_timesteps
    if budget <= 0:
        entries = read_yml(config_path(args.algo, args.conf_file))
        budget = int(float(entries[config_entry_name(entries, args.env, earlier_version=True)]["n_timesteps"]))
    final = folder / f"{env_name}.zip"
    if final.exists() and load_from_zip_file(final, device="cpu")[0]["num_timesteps"] >= budget:
        return folder, None
    point = resume_point(folder, "rl_model")  # reads its files back: not for a finished run
    if point is None:
        raise UsageError(
            f"--resume: {folder} holds no complete checkpoint to continue from (train writes them with --save-freq)"
        )
    return folder, point[0]


def given(short: str, long: str, argv: list[str]) -> bool:
    """Whether a flag is on the command line (as ``-n 5``, ``--n-timesteps 5`` or ``--n-timesteps=5``)."""
    return any(token in (short, long) or token.startswith(long + "=") for token in argv)


def prepare_enjoy_args(argv: list[str]) -> list[str]:
    """
    Check ``rl_zoo3.enjoy`` arguments (algorithm and env names, the log folder and the run it names); a ``-f`` naming
    the folder of a run of the main job or the benchmark becomes its ``zoo`` folder, where the run keeps its last
    model in rl-zoo's layout.
    """
    register()
    if any(flag in argv for flag in ("-h", "--help")):
        return argv
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("--gym-packages", nargs="+", default=[])
    parser.add_argument("-f", "--folder", default="rl-trained-agents")
    parser.add_argument("--exp-id", type=int, default=0)
    argv = split_equals(argv)
    try:
        args, _ = parser.parse_known_args(argv)
    except SystemExit:
        raise UsageError("bad arguments (see --help)") from None
    check_algo(args.algo)
    check_env(args.env, args.gym_packages)
    check_log_folder("-f/--folder", args.folder)
    run_zoo = pathlib.Path(args.folder) / "zoo"  # a run of the main job or the benchmark (sb3_hmfp.run)
    if (
        given("-f", "--folder", argv)
        and (run_zoo / args.algo).is_dir()
        and not (pathlib.Path(args.folder) / args.algo).is_dir()
    ):
        argv[argv.index(args.folder)] = args.folder = str(run_zoo)
    runs = pathlib.Path(args.folder) / args.algo
    found = sorted(runs.glob(f"{args.env}_*")) if runs.is_dir() else []
    if args.exp_id == 0 and not found and pathlib.Path(args.folder).is_dir() and args.folder != "rl-trained-agents":
        raise UsageError(f"no {args.algo} run for {args.env} in {args.folder} (looked for {runs / (args.env + '_*')})")
    if args.exp_id > 0 and not (runs / f"{args.env}_{args.exp_id}").is_dir():
        names = ", ".join(path.name for path in found) or "none"
        raise UsageError(f"--exp-id {args.exp_id}: no run {runs / f'{args.env}_{args.exp_id}'} (runs there: {names})")
    return argv
