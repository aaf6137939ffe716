"""
Sweeps on a journal file that survive killed workers.

Optuna's heartbeat, which fails the trials of a dead worker, exists for database storages only. With the
default journal file, a worker killed mid-trial leaves its trial RUNNING forever: it counts toward
``--max-total-trials``, and a restarted worker with the same ``--seed`` draws the configurations already
tried again. This module gives journal sweeps the same guarantees, on Optuna's public storage API:

- every worker keeps a liveness file beside the journal (``<journal>.workers/<host>_<pid>``, touched every
  ``LIVENESS_SECONDS``) and tags each trial it runs with its id (the trial's ``sb3_hmfp_worker`` user attribute);
- a starting worker marks FAIL every RUNNING trial whose worker is dead (its liveness file stale, or, on the same
  host, its process gone), and every untagged RUNNING trial (its worker was killed between creating and tagging
  it) at once when no other worker is alive, after a grace period otherwise;
- the sampler's seed is offset by the number of trials the study already holds, so that a restarted worker does
  not draw the sequence its predecessor drew.
"""

import os
import pathlib
import socket
import threading
import time
from datetime import datetime

#: How often a worker touches its liveness file, in seconds; a file older than 3 times this is a dead worker's.
LIVENESS_SECONDS = 5.0

#: The trial user attribute naming the worker that runs it.
WORKER_ATTR = "sb3_hmfp_worker"


def worker_id() -> str:
    """This process's worker id: host name and process id."""
    return f"{socket.gethostname()}_{os.getpid()}"


def liveness_folder(journal: str | pathlib.Path) -> pathlib.Path:
    return pathlib.Path(f"{journal}.workers")


def is_alive(journal: str | pathlib.Path, worker: str) -> bool:
    """Whether ``worker`` (a ``worker_id()``) still runs: its liveness file is fresh and, on this host, its process exists."""
    host, _, pid = worker.rpartition("_")
    if host == socket.gethostname() and pid.isdigit():
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            pass
    path = liveness_folder(journal) / worker
    return path.exists() and time.time() - path.stat().st_mtime < 3 * LIVENESS_SECONDS


def _storage(journal: str | pathlib.Path):
    import optuna

    return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))


def fail_dead_workers_trials(journal: str | pathlib.Path, study_name: str, grace_seconds: float = 60.0) -> list[int]:
    """
    Mark FAIL the RUNNING trials of ``study_name`` whose worker is dead. A trial with no worker tag was created by a
    worker that had not tagged it yet, or by another tool: it is failed at once when no worker but this process is
    alive, otherwise only once it has run ``grace_seconds`` (its worker may be about to tag it).

    :return: the numbers of the trials marked FAIL
    """
    from optuna.trial import TrialState

    if not pathlib.Path(journal).exists():
        return []
    storage = _storage(journal)
    try:
        study_id = storage.get_study_id_from_name(study_name)
    except KeyError:
        return []
    from optuna.exceptions import UpdateFinishedTrialError

    failed = []
    others_alive = None  # looked up on the first untagged trial only
    for trial in storage.get_all_trials(study_id, deepcopy=False, states=(TrialState.RUNNING,)):
        worker = trial.user_attrs.get(WORKER_ATTR)
        if worker is None:
            if others_alive is None:
                others_alive = other_workers_alive(journal)
            started = trial.datetime_start
            now = datetime.now(started.tzinfo) if started is not None else None
            if others_alive and (started is None or (now - started).total_seconds() < grace_seconds):
                continue
        elif is_alive(journal, worker):
            continue
        try:
            storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
        except (UpdateFinishedTrialError, KeyError):  # another worker starting at the same time failed it first
            continue
        failed.append(trial.number)
    return failed


def other_workers_alive(journal: str | pathlib.Path) -> bool:
    """Whether a worker other than this process is alive on ``journal`` (by the liveness files beside it)."""
    folder = liveness_folder(journal)
    if not folder.is_dir():
        return False
    return any(path.name != worker_id() and is_alive(journal, path.name) for path in folder.iterdir())


def trial_count(journal: str | pathlib.Path, study_name: str) -> int:
    """How many trials the study holds (0 when it does not exist yet)."""
    if not pathlib.Path(journal).exists():
        return 0
    storage = _storage(journal)
    try:
        return len(storage.get_all_trials(storage.get_study_id_from_name(study_name), deepcopy=False))
    except KeyError:
        return 0


class LivenessThread(threading.Thread):
    """Touches this worker's liveness file every ``LIVENESS_SECONDS`` while the process runs (a daemon thread)."""

    def __init__(self, journal: str | pathlib.Path):
        super().__init__(daemon=True)
        self.path = liveness_folder(journal) / worker_id()

    def run(self) -> None:
        while True:
            self.path.touch()
            time.sleep(LIVENESS_SECONDS)


def prepare_journal_sweep(journal: str, study_name: str) -> list[int]:
    """
    Before rl-zoo's sweep starts on the journal file ``journal``: fail the trials of dead workers, start this worker's
    liveness file, tag the trials it will run, and offset the sampler's seed by the trials already in the study.

    :return: the numbers of the trials marked FAIL
    """
    from rl_zoo3.exp_manager import ExperimentManager

    folder = liveness_folder(journal)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / worker_id()).touch()
    LivenessThread(journal).start()
    failed = fail_dead_workers_trials(journal, study_name)
    offset = trial_count(journal, study_name)
    objective, create_sampler = ExperimentManager.objective, ExperimentManager._create_sampler

    def tagged_objective(self, trial):
        trial.set_user_attr(WORKER_ATTR, worker_id())
        return objective(self, trial)

    def offset_sampler(self, sampler_method):
        seed = self.seed
        self.seed = seed + offset  # a restarted worker must not draw its predecessor's configurations again
        try:
            return create_sampler(self, sampler_method)
        finally:
            self.seed = seed

    ExperimentManager.objective = tagged_objective
    ExperimentManager._create_sampler = offset_sampler
    return failed
