"""
A benchmark: every (algorithm, seed) of one env under one protocol, run in parallel processes,
resumable, with its metadata; the report is built from the folder afterwards.
"""

import concurrent.futures
import contextlib
import dataclasses
import json
import multiprocessing
import os
import pathlib
import platform
import subprocess
import sys
import time
from collections.abc import Iterator
from importlib import metadata

from sb3_hmfp.benchmark.runner import THRESHOLDS, check_resumable, run
from sb3_hmfp.checkpoints import write_json_atomically
from sb3_hmfp.checks import UsageError, check_algo_fits_env, check_distinct, check_env, check_positive
from sb3_hmfp.run import RunSpec, is_finished
from sb3_hmfp.zoo.cli import check_algo, check_config_entry, config_path

#: What must be the same for two commands to share a results folder (budget, algos and seeds may grow).
PROTOCOL_KEYS = (
    "env_id",
    "eval_freq",
    "eval_episodes",
    "final_eval_episodes",
    "threshold",
    "config",
    "max_episodes",
    "eval_minutes",
)

PACKAGES = ("sb3-hmfp", "stable-baselines3", "rl-zoo3", "torch", "gymnasium", "numpy", "optuna", "rliable", "box2d", "mujoco")


def machine_speed(env_steps: int = 200, updates: int = 20, repeats: int = 5) -> dict:
    """
    The CPU's speed on a fixed workload, as CPU time of this process (so time the other processes hold the cores
    does not count): random-action steps of BipedalWalker-v3 (Python and Box2D, the rollout's cost) and Adam
    updates of a 256-256 MLP on a 256-sample batch with one torch thread (the off-policy update's cost). Each
    workload is timed ``repeats`` times and its fastest repeat kept, as ``timeit`` does: runs beside it still slow
    a repeat through the caches they share, far less the fastest of several short repeats than one long probe. Two
    machines with the same CPU model name can differ severalfold in both; wall-clock figures compare only between
    commands whose speeds agree.

    :param env_steps: env steps timed in each repeat
    :param updates: gradient updates timed in each repeat
    :param repeats: how many times each workload is timed
    :return: ``env_steps_per_second`` and ``updates_per_second``
    """
    import gymnasium as gym
    import torch as th

    threads = th.get_num_threads()
    th.set_num_threads(1)
    env_seconds, update_seconds = [], []
    try:
        env = gym.make("BipedalWalker-v3")
        env.reset(seed=0)
        env.action_space.seed(0)
        generator = th.Generator().manual_seed(0)
        net = th.nn.Sequential(th.nn.Linear(28, 256), th.nn.ReLU(), th.nn.Linear(256, 256), th.nn.ReLU(), th.nn.Linear(256, 1))
        optimizer = th.optim.Adam(net.parameters(), lr=1e-3)
        inputs, targets = th.randn(256, 28, generator=generator), th.randn(256, 1, generator=generator)
        for _ in range(repeats):
            start = time.process_time()
            for _ in range(env_steps):
                _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                if terminated or truncated:
                    env.reset()
            env_seconds.append(time.process_time() - start)
            start = time.process_time()
            for _ in range(updates):
                loss = ((net(inputs) - targets) ** 2).mean()
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            update_seconds.append(time.process_time() - start)
        env.close()
    finally:
        th.set_num_threads(threads)
    return {
        "env_steps_per_second": env_steps / max(min(env_seconds), 1e-9),
        "updates_per_second": updates / max(min(update_seconds), 1e-9),
    }


def git_state(root: pathlib.Path) -> tuple[str, bool]:
    """
    The commit checked out at ``root`` and whether tracked files outside the result folders
    (``benchmarks/results/``) differ from it: a benchmark writes into its own committed folder as it runs and
    resumes, which changes no code. Unless ``root`` is the top of a git checkout (an installed wheel, even one in a
    virtual environment inside some clone, is not that commit's code) and git answers, ``("", False)``; a checkout
    whose changes git cannot list counts as changed.

    :param root: the repository root
    :return: the commit's hash and whether tracked files outside ``benchmarks/results/`` are changed
    """

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)

    try:
        top = git("rev-parse", "--show-toplevel")
        if top.returncode != 0 or not os.path.samefile(top.stdout.strip(), root):
            return "", False
        commit = git("rev-parse", "--verify", "HEAD")
        if commit.returncode != 0:  # a repository without commits
            return "", False
        status = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)benchmarks/results")
    except OSError:  # no git, or no such folder
        return "", False
    return commit.stdout.strip(), status.returncode != 0 or bool(status.stdout.strip())


def machine_info() -> dict:
    """CPU model, cores, torch threads, the CPU's measured speed (:func:`machine_speed`), library versions and the
    git commit."""
    cpu = platform.processor()
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for package in PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    commit, dirty = git_state(pathlib.Path(__file__).resolve().parents[2])
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "torch_threads_per_run": 1,
        "speed": machine_speed(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "versions": versions,
        "commit": commit,
        "uncommitted_changes": dirty,
    }


def make_specs(
    env_id: str,
    algos: list[str],
    seeds: list[int],
    n_timesteps: int,
    eval_freq: int,
    eval_episodes: int,
    final_eval_episodes: int,
    threshold: float | None,
    hmfp_config: str | None = None,
    max_episodes: int | None = None,
    time_budget: float | None = None,
    eval_minutes: float | None = None,
    eval_envs: int = 10,
) -> list[RunSpec]:
    """
    Check the request and return its runs (same seeds for every algorithm; ``hmfp_config``: HMFP's yml file;
    ``max_episodes`` and ``time_budget``: an episode budget and a training-time budget in minutes besides the
    step budget; ``eval_minutes``: evaluate every so many training minutes too; ``eval_envs``: evaluation envs
    stepped together; see ``RunSpec``).
    """
    check_env(env_id, [])
    for flag, value in [
        ("--n-timesteps", n_timesteps),
        ("--eval-freq", eval_freq),
        ("--eval-episodes", eval_episodes),
        ("--final-eval-episodes", final_eval_episodes),
        ("--eval-envs", eval_envs),
    ]:
        check_positive(flag, value, allow_none=False)
    check_distinct("--seeds", list(seeds))
    check_distinct("--algos", list(algos))
    if max_episodes is not None and max_episodes < 1:
        raise UsageError(f"--max-episodes must be a positive number of training episodes, got {max_episodes}")
    if time_budget is not None and not 0 < time_budget < float("inf"):
        raise UsageError(f"--time-budget must be a positive number of training minutes, got {time_budget}")
    if eval_minutes is not None and not 0 < eval_minutes < float("inf"):
        raise UsageError(f"--eval-minutes must be a positive number of training minutes, got {eval_minutes}")
    for algo in algos:
        check_algo(algo)
        check_algo_fits_env("--algos", algo, env_id)
        path = config_path(algo, hmfp_config if algo == "hmfp" else None)
        if path is not None:
            check_config_entry(path, env_id, earlier_version=True)
    if threshold is None:
        threshold = THRESHOLDS.get(env_id)
    return [
        RunSpec(
            algo,
            env_id,
            seed,
            n_timesteps,
            eval_freq,
            eval_episodes,
            final_eval_episodes,
            threshold,
            hmfp_config,
            max_episodes,
            time_budget,
            eval_minutes,
            eval_envs,
        )
        # Seed by seed, so that a benchmark stopped part-way (runs of an hour or more) has every algorithm's
        # first seeds rather than all seeds of the first algorithms.
        for seed in seeds
        for algo in algos
    ]


@contextlib.contextmanager
def folder_lock(folder: pathlib.Path) -> Iterator[None]:
    """
    Hold an exclusive lock on ``folder`` (``flock`` on the directory itself, so that no lock file is left in a
    result folder) while the block runs: two benchmark commands started side by side into one folder (as the
    screen scripts do, one seed each) then update its ``meta.json`` one after the other instead of each writing
    over the other's command. Where ``fcntl`` does not exist (Windows), nothing is locked.

    :param folder: an existing directory
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)  # closing releases the lock


def protocol_of(specs: list[RunSpec]) -> dict:
    """What ``specs`` must share with the runs of a folder they join (``PROTOCOL_KEYS``)."""
    return {key: getattr(specs[0], key) for key in PROTOCOL_KEYS}


def check_protocol(folder: pathlib.Path, specs: list[RunSpec], meta: dict | None = None) -> dict:
    """
    The protocol of ``specs``, checked against the one the folder's ``meta.json`` (or ``meta``) records.

    :raises UsageError: when the folder holds a benchmark made under another protocol
    """
    protocol = protocol_of(specs)
    meta_path = folder / "meta.json"
    if meta is None and meta_path.exists():
        meta = json.loads(meta_path.read_text())
    if meta is not None:
        differences = [
            f"{key}: {meta['protocol'].get(key)!r} there, {value!r} here"
            for key, value in protocol.items()
            if meta["protocol"].get(key) != value
        ]
        if differences:
            raise UsageError(
                f"{folder} holds a benchmark made by a different command ({'; '.join(differences)}); "
                "use another --output folder"
            )
    return protocol


def check_folder(folder: pathlib.Path, specs: list[RunSpec], command: str) -> dict:
    """
    Create or re-open the benchmark folder's ``meta.json`` and add this command to it, under the folder's lock
    (``folder_lock``), re-reading the file inside the lock: a command started beside another into the same
    folder keeps the other's command and runs.

    :raises UsageError: when the folder holds a benchmark made under another protocol
    """
    protocol = protocol_of(specs)  # checked against the folder's inside the lock
    entry = {
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "machine": machine_info(),  # seconds of speed probes: measured before the lock is taken
        "algos": sorted({s.algo for s in specs}),
        "seeds": sorted({s.seed for s in specs}),
        "n_timesteps": specs[0].n_timesteps,
        "time_budget": specs[0].time_budget,
    }
    folder.mkdir(parents=True, exist_ok=True)
    meta_path = folder / "meta.json"
    with folder_lock(folder):
        if meta_path.exists():
            meta = json.loads(meta_path.read_text())
            check_protocol(folder, specs, meta)  # inside the lock: another command may have just written it
        else:
            meta = {"protocol": protocol, "commands": []}
        meta["commands"].append(entry)
        meta["runs"] = sorted(set(meta.get("runs", [])) | {s.name for s in specs})
        write_json_atomically(meta_path, meta)  # atomically: a kill here leaves the previous meta.json
    return meta


def _format_eta(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    return f"{seconds / 60:.0f} min" if seconds >= 60 else f"{seconds:.0f} s"


def progress_lines(folder: pathlib.Path, specs: list[RunSpec]) -> list[str]:
    """One line per run: steps done, latest evaluation, speed and ETA (from each run's ``progress.json``)."""
    lines = []
    for spec in specs:
        path = folder / spec.name / "progress.json"
        if not path.exists():
            lines.append(f"{spec.name:>16}: waiting")
            continue
        try:
            progress = json.loads(path.read_text())
        except json.JSONDecodeError:
            continue
        speed = progress.get("steps_per_second")
        eta = max(spec.n_timesteps - progress["timesteps"], 0) / speed if speed else None
        if spec.time_budget is not None:  # training minutes left, whichever budget ends the run first
            time_left = max(spec.time_budget * 60 - progress.get("train_seconds", 0.0), 0.0)
            eta = time_left if eta is None else min(eta, time_left)
        last = progress.get("last_eval")
        done = progress["status"] == "finished" and is_finished(progress, spec)
        # A run finished at a smaller budget waits for a worker to extend it: its old speed says nothing yet.
        state = "done" if done else ("waiting" if progress["status"] == "finished" else "ETA " + _format_eta(eta))
        lines.append(
            f"{spec.name:>16}: {progress['timesteps']:>9,}/{spec.n_timesteps:,} steps  "
            f"last eval {'—' if last is None else f'{last:8.1f}'}  "
            f"{'' if not speed else f'{speed:6.0f} steps/s'}  "
            f"{state}"
        )
    return lines


def run_in_own_process(spec: RunSpec, folder: pathlib.Path) -> dict:
    """
    ``run(spec, folder)`` in a fresh spawned process, so that every run starts from a clean interpreter and its
    peak memory is its own (``ProcessPoolExecutor(max_tasks_per_child=1)`` does this from Python 3.11 only).
    """
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(run, spec, folder, os.getpid()).result()


def run_suite(
    folder: str | pathlib.Path,
    specs: list[RunSpec],
    n_jobs: int = 1,
    command: str = "",
    refresh_seconds: float = 30.0,
    show=print,
) -> list[dict]:
    """
    Run every spec (resuming unfinished ones, skipping finished ones) in ``n_jobs`` processes and show progress.

    :return: the runs' results
    """
    folder = pathlib.Path(folder)
    check_protocol(folder, specs)  # first: another protocol's runs are not this one's to resume
    check_resumable(folder, specs)
    check_folder(folder, specs, command or " ".join(sys.argv))
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=n_jobs)
    try:
        futures = {pool.submit(run_in_own_process, spec, folder): spec for spec in specs}
        pending = set(futures)
        while pending:
            done, pending = concurrent.futures.wait(pending, timeout=refresh_seconds)
            for future in done:
                future.result()  # a failed run stops the benchmark with its own error
            show("\n".join([time.strftime("%H:%M:%S"), *progress_lines(folder, specs)]))
    except BaseException:
        # A failed run or Ctrl-C: the queued runs must not start (each would train for hours).
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return [json.loads((folder / spec.name / "result.json").read_text()) for spec in specs]


def spec_from_dict(data: dict) -> RunSpec:
    return RunSpec(**{field.name: data[field.name] for field in dataclasses.fields(RunSpec) if field.name in data})
