"""
A benchmark spread over several machines by Optuna: every (algorithm, seed) is one enqueued trial of a
study on a shared storage (the same storages as the sweeps: a journal file, SQLite, PostgreSQL).

Each worker runs ``python -m sb3_hmfp.benchmark ... --storage URL --study-name NAME [--artifacts PATH]``;
Optuna hands every waiting trial, so every run, to exactly one worker. A finished run's files (``result.json``,
``curve.csv``, ``episodes.csv``) go to Optuna's artifact store (a folder every worker can reach: ``--artifacts``,
by default ``<journal>.artifacts`` beside a journal file), and only the run's name and final return to the
storage, so ``python -m sb3_hmfp.benchmark report FOLDER --storage URL --study-name NAME [--artifacts PATH]``
gathers every worker's runs into one folder, with nothing but the storage and the artifact location, and builds
the report there. Everything goes through Optuna's public API. With a PostgreSQL storage, trials of a worker
that died are marked failed by Optuna's heartbeat and run again by the next worker.
"""

import dataclasses
import inspect
import pathlib
import time

from sb3_hmfp.benchmark.runner import RUN_FILES, check_resumable, run
from sb3_hmfp.benchmark.suite import check_folder, check_protocol, spec_from_dict
from sb3_hmfp.run import RunSpec
from sb3_hmfp.zoo.cli import UsageError, with_psycopg_driver

#: Seconds between a running trial's heartbeats, and after which a silent one counts as failed.
HEARTBEAT_SECONDS, GRACE_SECONDS = 60, 180


def _backend(storage: str):
    import optuna

    if storage.endswith(".log"):
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    # Optuna 4.9 renamed the callback that runs on a stale trial, and its argument; the old names are deprecated
    # there and go in 6.0, and releases before 4.9 know only them.
    retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    parameters = inspect.signature(optuna.storages.RDBStorage).parameters
    callback = "heartbeat_stale_trial_callback" if "heartbeat_stale_trial_callback" in parameters else "failed_trial_callback"
    return optuna.storages.RDBStorage(
        with_psycopg_driver(storage),
        heartbeat_interval=HEARTBEAT_SECONDS,
        grace_period=GRACE_SECONDS,
        **{callback: retry(max_retry=3)},
    )


def artifact_location(storage: str, artifacts: str | None) -> str:
    """
    Where the runs' files are shared: ``artifacts``, or ``<journal>.artifacts`` beside a journal file.

    :raises UsageError: for a database storage without ``artifacts``
    """
    if artifacts:
        return artifacts
    if storage.endswith(".log"):
        return f"{storage}.artifacts"
    raise UsageError("--storage with a database needs --artifacts: a folder every worker can reach (for the runs' files)")


def artifact_store(location: str):
    """Optuna's file-system artifact store at ``location`` (created if missing)."""
    import optuna

    pathlib.Path(location).mkdir(parents=True, exist_ok=True)
    return optuna.artifacts.FileSystemArtifactStore(location)


def open_study(storage: str, study_name: str, specs: list[RunSpec] | None = None, wait_seconds: float = 120.0):
    """
    The benchmark's study. The worker that creates it enqueues one trial per run (Optuna hands each
    waiting trial to exactly one worker); the others wait until that is done.
    """
    import optuna

    backend = _backend(storage)
    if specs is None:
        return optuna.load_study(study_name=study_name, storage=backend)
    try:
        study = optuna.create_study(study_name=study_name, storage=backend, direction="maximize")
    except optuna.exceptions.DuplicatedStudyError:
        study = optuna.load_study(study_name=study_name, storage=backend)
        deadline = time.monotonic() + wait_seconds
        while "specs" not in study.user_attrs and time.monotonic() < deadline:
            time.sleep(1)
        return study
    for spec in specs:
        study.enqueue_trial({"run": spec.name})
    study.set_user_attr("specs", [dataclasses.asdict(spec) for spec in specs])
    return study


def check_same_benchmark(study, specs: list[RunSpec], study_name: str) -> None:
    """
    :raises UsageError: when the study was created by a command with other runs or another protocol (every
        worker must pass the same arguments, or the gathered report would mix protocols)
    """
    if study.user_attrs.get("specs") is None:
        return
    # How many envs evaluate a run is how it is measured, not what: workers may differ in it (and studies made
    # before it was a field lack it).
    theirs = [{k: v for k, v in data.items() if k != "eval_envs"} for data in study.user_attrs["specs"]]
    ours = [{k: v for k, v in dataclasses.asdict(spec).items() if k != "eval_envs"} for spec in specs]
    if theirs == ours:
        return
    differences = [
        f"{key}: {theirs[0].get(key)!r} there, {value!r} here" for key, value in ours[0].items() if theirs[0].get(key) != value
    ]
    names = {RunSpec(**{k: v for k, v in data.items() if k in ours[0]}).name for data in theirs}
    if names != {spec.name for spec in specs}:
        differences.append(f"runs: {sorted(names)} there, {sorted(spec.name for spec in specs)} here")
    raise UsageError(
        f"study {study_name!r} holds a benchmark made by a different command ({'; '.join(differences)}); "
        "run every worker with the same arguments, or use another --study-name"
    )


def run_worker(
    folder: str | pathlib.Path,
    specs: list[RunSpec],
    storage: str,
    study_name: str,
    command: str = "",
    artifacts: str | None = None,
) -> int:
    """
    Take runs from the shared study until none is waiting; return how many this worker ran.

    :param folder: this worker's local results folder (runs and checkpoints)
    :param specs: the whole benchmark (every worker passes the same)
    :param storage: Optuna storage URL or journal file shared by the workers
    :param study_name: the benchmark's study
    :param command: the command line, for the folder's ``meta.json``
    :param artifacts: the artifact folder shared by the workers (None: beside a journal file)
    """
    import optuna
    from optuna.trial import TrialState

    folder = pathlib.Path(folder)
    store = artifact_store(artifact_location(storage, artifacts))
    check_protocol(folder, specs)
    check_resumable(folder, specs)
    check_folder(folder, specs, command)
    by_name = {spec.name: spec for spec in specs}
    study = open_study(storage, study_name, specs)
    check_same_benchmark(study, specs, study_name)
    ran = 0
    while study.get_trials(deepcopy=False, states=[TrialState.WAITING]):
        trial = study.ask()
        # An enqueued trial carries its run as fixed parameters (read through the public FrozenTrial); a trial
        # without them is a fresh one: another worker took the last waiting run meanwhile.
        frozen = next(t for t in study.get_trials(deepcopy=False) if t.number == trial.number)
        if "fixed_params" not in frozen.system_attrs:
            study.tell(trial, state=TrialState.FAIL)
            break
        name = trial.suggest_categorical("run", sorted(by_name))
        spec = by_name[name]
        try:
            result = run(spec, folder)
            for file_name in RUN_FILES:
                optuna.artifacts.upload_artifact(
                    artifact_store=store, file_path=str(folder / spec.name / file_name), study_or_trial=trial
                )
        except BaseException:
            study.tell(trial, state=TrialState.FAIL)
            raise
        study.tell(trial, result["final_mean_return"])
        ran += 1
    return ran


def gather(folder: str | pathlib.Path, storage: str, study_name: str, artifacts: str | None = None) -> pathlib.Path:
    """
    Write every completed run of the study (from any worker) into ``folder``, ready for the report: its files
    come from the artifact store (``artifacts``, or beside a journal file).
    """
    import optuna
    from optuna.trial import TrialState

    folder = pathlib.Path(folder)
    store = artifact_store(artifact_location(storage, artifacts))
    study = open_study(storage, study_name)
    specs = [spec_from_dict(data) for data in study.user_attrs["specs"]]
    check_folder(folder, specs, f"gathered from study {study_name!r}")
    for trial in study.get_trials(states=[TrialState.COMPLETE]):
        run_dir = folder / trial.params["run"]
        run_dir.mkdir(parents=True, exist_ok=True)
        for meta in optuna.artifacts.get_all_artifact_meta(trial, storage=_backend(storage)):
            target = run_dir / meta.filename
            target.unlink(missing_ok=True)
            optuna.artifacts.download_artifact(artifact_store=store, artifact_id=meta.artifact_id, file_path=str(target))
    return folder
