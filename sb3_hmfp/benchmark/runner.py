"""
A benchmark's runs: each one a :class:`sb3_hmfp.run.Run` in a folder of its own, refused before anything runs
when it cannot go on as asked (results without their checkpoint, a changed config entry).
"""

import pathlib
import time

from sb3_hmfp.checks import UsageError
from sb3_hmfp.hmfp.hyperparameters import with_current_names
from sb3_hmfp.run import Run, RunSpec, config_entry, has_checkpoint, is_finished, read_result, read_state, recorded_entry

#: The files of a run that hold its results (a finished run's, what a report needs; no checkpoint).
RUN_FILES = ("result.json", "curve.csv", "episodes.csv")

#: First-evaluation thresholds for time-to-threshold ("solved" levels; Pendulum's is a common target).
THRESHOLDS = {
    "BipedalWalker-v3": 300.0,
    "BipedalWalkerHardcore-v3": 300.0,
    "LunarLanderContinuous-v3": 200.0,
    "Pendulum-v1": -200.0,
    "MountainCarContinuous-v0": 90.0,
}


def run_hyperparams(spec: RunSpec) -> dict | None:
    """
    The config entry a run trains with, as its yml file holds it now: the env's entry, else the file's ``default``
    (HMFP's from ``spec.config`` or the shipped ``hmfp.yml``, a peer's from the installed rl-zoo; None: no such
    yml file or entry). Recorded with the run's checkpoints and result, so that a later change is seen.
    """
    name, entries = config_entry(spec)
    return recorded_entry(name, entries)


def check_resumable(folder: pathlib.Path, specs: list) -> None:
    """
    Refuse, before anything runs, a run that cannot go on as asked:

    - its folder records results (``RUN_FILES``) that this budget goes beyond, with no checkpoint to go on from: a
      result folder committed without its git-ignored checkpoints, on another machine or a fresh clone. Started
      from 0 instead, the run would overwrite the results it was meant to extend;
    - its result or checkpoint was made with another config entry than its yml file holds now (a changed shipped
      ``hmfp.yml`` entry, another rl-zoo release's config): resumed, it would mix two configs; finished, it would
      stand in the report for a config it did not run.

    :param folder: the benchmark folder
    :param specs: the runs about to start
    :raises UsageError: naming the first such run
    """
    for spec in specs:
        run_dir = folder / spec.name
        recorded = [name for name in RUN_FILES if (run_dir / name).exists()]
        checkpointed = has_checkpoint(run_dir)
        if not recorded and not checkpointed:
            continue
        result = read_result(run_dir)
        # The entry it trained with: its result's, else its newest checkpoint's (None: a run from before it was recorded).
        trained_with = (result if result is not None else read_state(run_dir) or {}).get("hyperparams")
        current = run_hyperparams(spec) if trained_with is not None else None
        if trained_with is not None:  # an entry written with the earlier names of renamed parameters is the same entry
            trained_with, current = with_current_names(trained_with), current and with_current_names(current)
        if trained_with is not None and trained_with != current:
            now = current or {}
            changed = sorted(key for key in {*trained_with, *now} if trained_with.get(key) != now.get(key))
            raise UsageError(
                f"{run_dir} was trained with another {spec.algo} config for {spec.env_id} than its yml file holds now "
                f"(changed: {', '.join(changed) or 'the entry is gone'}): move the folder away to run it with the "
                "current config, or give the config it ran with"
            )
        if not recorded or checkpointed or (result is not None and is_finished(result, spec)):
            continue
        raise UsageError(
            f"{run_dir} holds results ({', '.join(recorded)}) but no checkpoint to go on from (checkpoints are "
            "git-ignored and stay on the machine that ran it): resume it there, or move the folder away to run it "
            "again from the start"
        )


def run(spec: RunSpec, folder: str | pathlib.Path, parent_pid: int | None = None) -> dict:
    """
    Train, evaluate and checkpoint one run until ``spec.n_timesteps``; resume from its checkpoint
    if one exists; skip it if it already finished at that budget.

    :param spec: the run
    :param folder: the benchmark folder (the run lives in ``folder / spec.name``)
    :param parent_pid: the benchmark process that started this run in a process of its own: the run stops as soon
        as that process is gone (None: the run is in the benchmark's own process, and nothing is watched)
    :return: the run's result (also in ``result.json``)
    """
    import torch as th

    started = time.monotonic()  # after the process's start and imports (a few seconds, not counted)
    th.set_num_threads(1)
    run_dir = pathlib.Path(folder) / spec.name
    run_dir.mkdir(parents=True, exist_ok=True)
    result = read_result(run_dir)
    if result is not None and is_finished(result, spec):
        return result
    benchmark_run = Run(spec, run_dir, parent_pid, started)
    try:
        benchmark_run.train()
        return benchmark_run.finish()
    finally:
        benchmark_run.close()
