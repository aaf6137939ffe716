"""A benchmark: every (algorithm, seed) of one env under one protocol, run resumably in parallel processes."""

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

from sb3_hmfp.checkpoints import write_json_atomically
from sb3_hmfp.checks import UsageError, check_algo_fits_env, check_distinct, check_env, check_positive
from sb3_hmfp.run import RunSpec, check_resumable, is_finished, train_run
from sb3_hmfp.zoo.cli import check_algo, check_config_entry, config_path

#: What must be the same for two commands to share a results folder (budget, algos and seeds may grow).
PROTOCOL_KEYS = (
    "env_id", "eval_freq", "eval_episodes", "final_eval_episodes", "threshold", "config", "max_episodes", "eval_minutes"
)  # fmt: skip

#: First-evaluation thresholds for time-to-threshold ("solved" levels; Pendulum's is a common target).
THRESHOLDS = {
    "BipedalWalker-v3": 300.0,
    "BipedalWalkerHardcore-v3": 300.0,
    "LunarLanderContinuous-v3": 200.0,
    "Pendulum-v1": -200.0,
    "MountainCarContinuous-v0": 90.0,
}

PACKAGES = ("sb3-hmfp", "stable-baselines3", "rl-zoo3", "torch", "gymnasium", "numpy", "optuna", "rliable", "box2d", "mujoco")


def machine_speed(env_steps: int = 200, updates: int = 20, repeats: int = 5) -> dict:
    """
    The CPU's speed on a fixed workload, in CPU time of this process (time other processes hold the cores does not
    count): random-action steps of BipedalWalker-v3 (the rollout's cost) and Adam updates of a 256-256 MLP on a
    256-sample batch with one torch thread (the off-policy update's cost), each timed ``repeats`` times with its
    fastest repeat kept, as ``timeit`` does. Two machines of one CPU model name can differ severalfold in both.

    :return: ``env_steps_per_second`` and ``updates_per_second``
    """
    import gymnasium as gym
    import torch as th

    env = gym.make("BipedalWalker-v3")
    env.reset(seed=0)
    env.action_space.seed(0)
    generator = th.Generator().manual_seed(0)
    net = th.nn.Sequential(th.nn.Linear(28, 256), th.nn.ReLU(), th.nn.Linear(256, 256), th.nn.ReLU(), th.nn.Linear(256, 1))
    optimizer = th.optim.Adam(net.parameters(), lr=1e-3)
    inputs, targets = th.randn(256, 28, generator=generator), th.randn(256, 1, generator=generator)

    def env_step() -> None:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()

    def update() -> None:
        loss = ((net(inputs) - targets) ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    threads = th.get_num_threads()
    th.set_num_threads(1)
    seconds = {env_step: [], update: []}
    try:
        for _ in range(repeats):
            for workload, count in ((env_step, env_steps), (update, updates)):
                start = time.process_time()
                for _ in range(count):
                    workload()
                seconds[workload].append(time.process_time() - start)
    finally:
        th.set_num_threads(threads)
        env.close()
    return {
        "env_steps_per_second": env_steps / max(min(seconds[env_step]), 1e-9),
        "updates_per_second": updates / max(min(seconds[update]), 1e-9),
    }


def git_state(root: pathlib.Path) -> tuple[str, bool]:
    """
    The commit checked out at ``root`` and whether tracked files outside ``benchmarks/results/`` (where a benchmark
    writes as it runs) differ from it; ``("", False)`` unless ``root`` is the top of a git checkout (an installed
    wheel is not that commit's code) and git answers. A checkout whose changes git cannot list counts as changed.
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


def machine_info(torch_threads: int = 1) -> dict:
    """
    CPU model, cores, the torch threads of each run (``torch_threads``), the CPU's measured speed
    (:func:`machine_speed`), SB3's ``get_system_info`` (OS, Python, GPU), the versions of :data:`PACKAGES` and the
    git commit.
    """
    from stable_baselines3.common.utils import get_system_info

    cpu = platform.processor()
    with contextlib.suppress(OSError):  # Linux: the model name, which platform.processor() is not
        names = [line for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")]
        cpu = names[0].split(":", 1)[1].strip() if names else cpu
    versions = {package: None for package in PACKAGES}
    for package in PACKAGES:
        with contextlib.suppress(metadata.PackageNotFoundError):
            versions[package] = metadata.version(package)
    commit, dirty = git_state(pathlib.Path(__file__).resolve().parents[2])
    return {
        "cpu": cpu, "cores": os.cpu_count(), "torch_threads_per_run": torch_threads, "speed": machine_speed(),
        "system": get_system_info(print_info=False)[0], "versions": versions, "commit": commit, "uncommitted_changes": dirty,
    }  # fmt: skip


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
    **options,
) -> list[RunSpec]:
    """
    Check the request and return its runs: every algorithm on the same seeds, seed by seed, so that a benchmark
    stopped part-way (runs of an hour or more) has every algorithm's first seeds.

    :param hmfp_config: HMFP's yml file (None: the shipped ``hmfp.yml``)
    :param threshold: return for time-to-threshold (None: the env's default in ``THRESHOLDS``, if any)
    :param options: the other fields of :class:`~sb3_hmfp.run.RunSpec` (``max_episodes``, ``time_budget``,
        ``eval_minutes``, ``eval_envs``)
    """
    check_env(env_id, [])
    counts = {
        "--n-timesteps": n_timesteps, "--eval-freq": eval_freq, "--eval-episodes": eval_episodes,
        "--final-eval-episodes": final_eval_episodes, "--eval-envs": options.get("eval_envs", 1),
    }  # fmt: skip
    for flag, value in counts.items():
        check_positive(flag, value, allow_none=False)
    units = {"max_episodes": "training episodes", "time_budget": "training minutes", "eval_minutes": "training minutes"}
    for name, unit in units.items():
        value = options.get(name)
        if value is not None and not 0 < value < float("inf"):
            raise UsageError(f"--{name.replace('_', '-')} must be a positive number of {unit}, got {value}")
    check_distinct("--seeds", list(seeds))
    check_distinct("--algos", list(algos))
    for algo in algos:
        check_algo(algo)
        check_algo_fits_env("--algos", algo, env_id)
        path = config_path(algo, hmfp_config if algo == "hmfp" else None)
        if path is not None:
            check_config_entry(path, env_id, earlier_version=True)
    threshold = THRESHOLDS.get(env_id) if threshold is None else threshold
    protocol = (n_timesteps, eval_freq, eval_episodes, final_eval_episodes, threshold, hmfp_config)
    return [RunSpec(algo, env_id, seed, *protocol, **options) for seed in seeds for algo in algos]


@contextlib.contextmanager
def folder_lock(folder: pathlib.Path) -> Iterator[None]:
    """
    Hold an exclusive ``flock`` on the directory ``folder`` itself (no lock file is left in a result folder) while
    the block runs, so that two commands started side by side into one folder update its ``meta.json`` in turn.
    Where ``fcntl`` does not exist (Windows), nothing is locked.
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


def check_protocol(folder: pathlib.Path, specs: list[RunSpec], meta: dict | None = None) -> dict:
    """
    The protocol of ``specs`` (:data:`PROTOCOL_KEYS`), checked against the one that the folder's ``meta.json`` (or
    ``meta``) records.

    :raises UsageError: when the folder holds a benchmark made under another protocol
    """
    protocol = {key: getattr(specs[0], key) for key in PROTOCOL_KEYS}
    if meta is None and (folder / "meta.json").exists():
        meta = json.loads((folder / "meta.json").read_text())
    theirs = (meta or {}).get("protocol", protocol)
    changed = [key for key in protocol if theirs.get(key) != protocol[key]]
    differences = [f"{key}: {theirs.get(key)!r} there, {protocol[key]!r} here" for key in changed]
    if differences:
        raise UsageError(
            f"{folder} holds a benchmark made by a different command ({'; '.join(differences)}); use another --output folder"
        )
    return protocol


def prepare_folder(folder: pathlib.Path, specs: list[RunSpec], command: str, torch_threads: int = 1) -> dict:
    """
    Refuse what cannot run in ``folder`` (another protocol first, then each run's :func:`~sb3_hmfp.run.check_resumable`),
    then add the command to its ``meta.json`` (:func:`check_folder`).
    """
    check_protocol(folder, specs)  # first: another protocol's runs are not this one's to resume
    for spec in specs:
        check_resumable(folder / spec.name, spec)
    return check_folder(folder, specs, command, torch_threads)


def check_folder(folder: pathlib.Path, specs: list[RunSpec], command: str, torch_threads: int = 1) -> dict:
    """
    Create or re-open the folder's ``meta.json`` and add this command to it, re-reading the file under the folder's
    lock (:func:`folder_lock`): a command started beside another into the same folder keeps the other's.

    :raises UsageError: when the folder holds a benchmark made under another protocol
    """
    entry = {
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "machine": machine_info(torch_threads),  # seconds of speed probes: measured before the lock is taken
        "algos": sorted({s.algo for s in specs}),
        "seeds": sorted({s.seed for s in specs}),
        "n_timesteps": specs[0].n_timesteps,
        "time_budget": specs[0].time_budget,
    }
    folder.mkdir(parents=True, exist_ok=True)
    meta_path = folder / "meta.json"
    with folder_lock(folder):
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        meta.setdefault("protocol", check_protocol(folder, specs, meta))  # in the lock: another may have written it
        meta.setdefault("commands", []).append(entry)
        meta["runs"] = sorted(set(meta.get("runs", [])) | {s.name for s in specs})
        write_json_atomically(meta_path, meta)  # atomically: a kill here leaves the previous meta.json
    return meta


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
        eta = "?" if eta is None else f"{eta / 60:.0f} min" if eta >= 60 else f"{eta:.0f} s"
        state = "done" if done else ("waiting" if progress["status"] == "finished" else f"ETA {eta}")
        last = "—" if last is None else f"{last:8.1f}"
        speed = "" if not speed else f"{speed:6.0f} steps/s"
        steps = f"{progress['timesteps']:>9,}/{spec.n_timesteps:,} steps"
        lines.append(f"{spec.name:>16}: {steps}  last eval {last}  {speed}  {state}")
    return lines


def run_in_own_process(spec: RunSpec, folder: pathlib.Path, torch_threads: int = 1) -> dict:
    """
    :func:`~sb3_hmfp.run.train_run` in a fresh spawned process, so that every run starts from a clean interpreter
    and its peak memory is its own (``ProcessPoolExecutor(max_tasks_per_child=1)`` does this from Python 3.11 only).
    """
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(train_run, spec, folder / spec.name, os.getpid(), torch_threads).result()


def run_suite(
    folder: str | pathlib.Path,
    specs: list[RunSpec],
    n_jobs: int = 1,
    command: str = "",
    refresh_seconds=30.0,
    show=print,
    torch_threads: int = 1,
) -> list[dict]:
    """
    Run every spec (resuming unfinished ones, skipping finished ones) in ``n_jobs`` processes of ``torch_threads``
    torch threads each, and show progress.

    :return: the runs' results
    """
    folder = pathlib.Path(folder)
    prepare_folder(folder, specs, command or " ".join(sys.argv), torch_threads)
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=n_jobs)
    try:
        pending = {pool.submit(run_in_own_process, spec, folder, torch_threads) for spec in specs}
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
    """The :class:`~sb3_hmfp.run.RunSpec` that ``dataclasses.asdict`` gave ``data`` (fields it lacks: their defaults)."""
    return RunSpec(**{field.name: data[field.name] for field in dataclasses.fields(RunSpec) if field.name in data})
