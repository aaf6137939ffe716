"""
A benchmark spread over several machines by Optuna's public API: every (algorithm, seed) is one enqueued trial
of a study on a shared storage (a journal file, SQLite, PostgreSQL), which Optuna hands to exactly one worker.
A finished run's files go to Optuna's artifact store (``--artifacts``, a folder every worker can reach; by default
beside a journal file), its final return to the storage; ``report FOLDER --storage URL --study-name NAME`` gathers
them all into one folder. On PostgreSQL, a dead worker's trials are failed by Optuna's heartbeat and run again.
"""

import dataclasses
import inspect
import pathlib
import time

from sb3_hmfp.benchmark.suite import check_folder, prepare_folder, spec_from_dict
from sb3_hmfp.run import RESULT_FILES, RunSpec, train_run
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


def artifact_store(storage: str, artifacts: str | None):
    """
    Optuna's file-system artifact store where the runs' files are shared: ``artifacts``, or ``<journal>.artifacts``
    beside a journal file (created if missing).

    :raises UsageError: for a database storage without ``artifacts``
    """
    import optuna

    if not artifacts and not storage.endswith(".log"):
        raise UsageError("--storage with a database needs --artifacts: a folder every worker can reach (for the runs' files)")
    location = artifacts or f"{storage}.artifacts"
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
    # How many envs evaluate a run is how it is measured, not what: workers may differ in it.
    theirs = [dataclasses.replace(spec_from_dict(data), eval_envs=0) for data in study.user_attrs["specs"]]
    ours = [dataclasses.replace(spec, eval_envs=0) for spec in specs]
    if theirs == ours:
        return
    there, here = dataclasses.asdict(theirs[0]), dataclasses.asdict(ours[0])
    differences = [f"{key}: {there[key]!r} there, {value!r} here" for key, value in here.items() if there[key] != value]
    if {spec.name for spec in theirs} != {spec.name for spec in ours}:
        differences.append(f"runs: {sorted(spec.name for spec in theirs)} there, {sorted(spec.name for spec in ours)} here")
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
    torch_threads: int = 1,
) -> int:
    """
    Take runs from the shared study until none is waiting; return how many this worker ran.

    :param folder: this worker's local results folder (runs and checkpoints)
    :param specs: the whole benchmark (every worker passes the same)
    :param storage: Optuna storage URL or journal file shared by the workers
    :param study_name: the benchmark's study
    :param command: the command line, for the folder's ``meta.json``
    :param artifacts: the artifact folder shared by the workers (None: beside a journal file)
    :param torch_threads: torch threads of each run
    """
    import optuna
    from optuna.trial import TrialState

    folder = pathlib.Path(folder)
    store = artifact_store(storage, artifacts)
    prepare_folder(folder, specs, command, torch_threads)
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
            result = train_run(spec, folder / spec.name, torch_threads=torch_threads)
            for file_name in RESULT_FILES:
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
    store = artifact_store(storage, artifacts)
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
