"""
The run protocol's files, those of every :class:`sb3_hmfp.run.Run` (the main job's and the benchmark's): how a
checkpoint is made durable, how it is marked complete, and how a resume
tells a checkpoint it can trust from one that a kill (or a full disk) cut short.

- A checkpoint is what SB3's ``CheckpointCallback`` saves (``<prefix>_<steps>_steps.zip``, its replay buffer and
  its VecNormalize statistics), then a manifest ``<prefix>_<steps>_steps.json`` written last and atomically, which
  names the checkpoint's files and holds the run's state (training time, and what the run records): a checkpoint
  is complete only when its manifest is there (``sb3_hmfp.callbacks.RunCheckpointCallback`` writes them).
- Before that file is written, every file of the checkpoint is flushed to disk (``fsync``), so that the marker
  never outlives the data it vouches for, not even across a power cut.
- On resume, the newest complete checkpoint is taken (``resume_point``): a marked checkpoint is still read
  back (``check_readable``) before it is trusted, and each one skipped, unmarked or unreadable, gets a one-line
  warning naming it; ``load_checkpoint`` puts it into the run's freshly built model and envs.
- A folder that must change as a whole (the best model with its statistics) is written beside its place and
  swapped in (``replace_folder``); a kill midway leaves ``<folder>.old``, which ``restore_folder`` puts back.
"""

import dataclasses
import io
import json
import os
import pathlib
import pickle
import re
import shutil
import zipfile


def fsync_path(path: pathlib.Path) -> None:
    """Flush ``path`` to disk: a file, or every file and folder under a folder and the folder itself (its entries)."""
    path = pathlib.Path(path)
    if path.is_dir():
        for child in sorted(path.rglob("*"), key=lambda p: (p.is_dir(), str(p))):  # files first, then folders
            if child.is_file():
                fsync_path(child)
            elif child.is_dir():
                _fsync_folder(child)
        _fsync_folder(path)
        return
    with open(path, "rb") as file:
        os.fsync(file.fileno())


def _fsync_folder(path: pathlib.Path) -> None:
    """Flush a folder's entries (a rename into it, a file created in it) to disk."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def write_json_atomically(path: pathlib.Path, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` so that a kill leaves either the old file or the new one, never half of one."""
    path = pathlib.Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as file:
        json.dump(data, file, indent=1)
        file.flush()
        os.fsync(file.fileno())
    os.replace(tmp, path)
    _fsync_folder(path.parent)  # the rename itself


def check_model_zip(path: str | pathlib.Path | io.BufferedIOBase) -> None:
    """
    Refuse, with one line naming the file, a model zip that is cut short or damaged. A truncated SB3 zip is
    otherwise misread: ``zipfile`` finds the end record of ``policy.pth``, a zip stored inside it, and reads that
    archive instead, which has no ``data`` entry. File objects are left to SB3.

    :raises ValueError: when ``path`` is no zip, a truncated or corrupt one, or a zip that is no SB3 model
    """
    if isinstance(path, io.IOBase):
        return
    path = pathlib.Path(path)
    if not path.exists() and path.with_name(path.name + ".zip").exists():
        path = path.with_name(path.name + ".zip")  # as SB3's ``open_path`` completes the suffix
    if not path.exists():
        return  # SB3 says so itself
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            damaged = archive.testzip() if "data" in names else None
    except (zipfile.BadZipFile, EOFError, OSError) as error:
        raise ValueError(f"{path} is not a model zip, or a corrupt one ({error})") from None
    if "data" not in names:
        if any(name.endswith("data.pkl") for name in names):
            raise ValueError(f"{path} is corrupt: the file is truncated (only an archive stored inside it can be read)")
        raise ValueError(f"{path} is a zip but not a Stable-Baselines3 model (it has no 'data' entry)")
    if damaged is not None:
        raise ValueError(f"{path} is corrupt: its entry {damaged!r} fails its checksum")


def check_readable(model: pathlib.Path, pickles: tuple[pathlib.Path, ...] = ()) -> None:
    """
    Read back a checkpoint's files: the model zip checked whole (entries and checksums), each pickle (replay
    buffer, VecNormalize statistics) unpickled.

    :param model: the checkpoint's model zip
    :param pickles: the checkpoint's pickled files that must be there
    :raises ValueError: naming the first file that is missing, cut short or damaged
    """
    model = pathlib.Path(model)
    if not model.exists():
        raise ValueError(f"{model} is missing")
    check_model_zip(model)
    for path in pickles:
        path = pathlib.Path(path)
        if not path.exists():
            raise ValueError(f"{path} is missing")
        try:
            with open(path, "rb") as file:
                pickle.load(file)
        except MemoryError:
            raise  # a readable file too large for this machine's memory now is not a damaged one
        except Exception as error:  # a damaged pickle fails in many ways (UnpicklingError, EOFError, KeyError...)
            raise ValueError(f"{path} cannot be read ({type(error).__name__})") from None


def save_durably(save, path: pathlib.Path) -> None:
    """
    Save a file through ``save(temporary_path)`` (``model.save``, ``VecNormalize.save``...), flush it to disk, then
    rename it to ``path``: a kill leaves the previous file or the new one, never a file cut short.

    :param save: writes the file at the path it is given
    :param path: the file's name, with its suffix (``.zip`` for a model: SB3 appends it to a name without one);
        the suffix is kept on the temporary name
    """
    path = pathlib.Path(path)
    tmp = path.with_name(f"{path.stem}.tmp{path.suffix}")
    try:
        save(tmp)
        fsync_path(tmp)
    except BaseException:
        tmp.unlink(missing_ok=True)  # a half-written file would otherwise look like one of the run's files
        raise
    os.replace(tmp, path)
    _fsync_folder(path.parent)


@dataclasses.dataclass(frozen=True)
class Checkpoint:
    """
    One checkpoint on disk, in whatever layout its writer uses.

    :param name: how messages name it (its model zip, or its folder)
    :param marker: the JSON file written last, which marks it complete
    :param model: its model zip
    :param pickles: its pickled files that must be there (replay buffer, VecNormalize statistics)
    """

    name: pathlib.Path
    marker: pathlib.Path
    model: pathlib.Path
    pickles: tuple[pathlib.Path, ...] = ()


def newest_complete(checkpoints: list[Checkpoint], verify: bool = True) -> tuple[Checkpoint, dict] | None:
    """
    The first checkpoint of ``checkpoints`` (newest first) that is complete, and what its marker holds: its
    marker written, and, with ``verify``, its files read back. Every newer one is skipped with a one-line warning
    naming it: without its marker it was cut short by a kill (or a full disk); with it, its files did not read.

    :param verify: read the model and pickles back; without it, only the markers are looked for (to report on a
        run rather than to resume it)
    :return: the checkpoint and its marker's content, or None when none is complete
    """
    for checkpoint in checkpoints:
        if not checkpoint.marker.exists():
            if checkpoint.model.exists():
                print(
                    f"warning: skipping the incomplete checkpoint {checkpoint.name} (the run stopped while writing it)",
                    flush=True,
                )
            continue
        try:
            if verify:
                check_readable(checkpoint.model, checkpoint.pickles)
            return checkpoint, json.loads(checkpoint.marker.read_text())
        except (ValueError, OSError) as error:  # json.JSONDecodeError is a ValueError
            print(f"warning: skipping the checkpoint {checkpoint.name}: {error}", flush=True)
    return None


def checkpoint_files(folder: pathlib.Path, prefix: str, steps: int) -> list[pathlib.Path]:
    """The files of the checkpoint at ``steps`` (model, replay buffer, statistics, manifest; the manifest last)."""
    return [
        folder / f"{prefix}_{steps}_steps.zip",
        folder / f"{prefix}_replay_buffer_{steps}_steps.pkl",
        folder / f"{prefix}_vecnormalize_{steps}_steps.pkl",
        folder / f"{prefix}_{steps}_steps.json",
    ]


def checkpoint_steps(folder: pathlib.Path, prefix: str, suffix: str) -> list[int]:
    """
    The step counts of the checkpoints in ``folder`` that have a ``<prefix>_<steps>_steps.<suffix>`` file, newest
    first: ``zip`` for those with a model (complete or not), ``json`` for those with a manifest.
    """
    found = []
    for path in pathlib.Path(folder).glob(f"{prefix}_*_steps.{suffix}"):
        match = re.fullmatch(rf"{re.escape(prefix)}_(\d+)_steps\.{re.escape(suffix)}", path.name)
        if match:
            found.append(int(match.group(1)))
    return sorted(found, reverse=True)


def complete_checkpoints(folder: pathlib.Path, prefix: str = "hmfp") -> list[int]:
    """The step counts of the checkpoints in ``folder`` whose manifest was written (so all their files were), newest first."""
    return checkpoint_steps(folder, prefix, "json")


def newest_manifest(folder: pathlib.Path, prefix: str) -> dict | None:
    """What the newest manifest in ``folder`` holds, its files not read back (to report on a run; None: none)."""
    found = newest_complete(_candidates(pathlib.Path(folder), prefix, normalize=None), verify=False)
    return None if found is None else found[1]


def _candidates(folder: pathlib.Path, prefix: str, normalize: bool | None) -> list[Checkpoint]:
    candidates = []  # every checkpoint with a model or a manifest (a manifest whose model is gone: a damaged one)
    for steps in sorted({*checkpoint_steps(folder, prefix, "zip"), *checkpoint_steps(folder, prefix, "json")}, reverse=True):
        model, buffer, statistics, manifest = checkpoint_files(folder, prefix, steps)
        try:  # the files its save wrote (a manifest from before that was recorded: those the run must have)
            files = json.loads(manifest.read_text()).get("files")
        except (OSError, ValueError, AttributeError):
            files = None
        if files is not None:
            pickles = tuple(folder / name for name in files if name.endswith(".pkl"))
        else:
            pickles = (buffer, statistics) if normalize else (buffer,)
        candidates.append(Checkpoint(model, manifest, model, pickles))
    return candidates


def resume_point(folder: pathlib.Path, prefix: str = "hmfp", normalize: bool | None = None) -> tuple[int, dict] | None:
    """
    The newest *complete* checkpoint in ``folder`` (its manifest written last, every file it names there and
    readable): its step count and its manifest. A checkpoint a kill cut short, or whose files are damaged, is
    skipped with a one-line warning naming it (``newest_complete``). A folder with no manifest at all was written
    before manifests existed: its newest checkpoint whose model and replay buffer read is taken, with a warning (its
    training time so far is not known).

    :param prefix: the checkpoints' file-name prefix
    :param normalize: whether the run normalises, for manifests that do not name their files (written before they
        did): its statistics must be there too
    """
    folder = pathlib.Path(folder)
    candidates = _candidates(folder, prefix, normalize)
    steps_of = {checkpoint: int(checkpoint.model.name[len(prefix) + 1 : -len("_steps.zip")]) for checkpoint in candidates}
    if any(checkpoint.marker.exists() for checkpoint in candidates):
        newest = newest_complete(candidates)
        return None if newest is None else (steps_of[newest[0]], newest[1])
    for checkpoint in candidates:  # no manifest at all: a run from before manifests existed, if its files read
        try:
            check_readable(checkpoint.model, checkpoint.pickles)
        except (ValueError, OSError) as error:
            print(f"warning: skipping the incomplete checkpoint {checkpoint.name}: {error}")
            continue
        print(
            f"warning: {checkpoint.name} has no manifest (written before manifests existed, or by a run stopped "
            "just before its manifest): resuming from it; the training time so far is not known"
        )
        steps = steps_of[checkpoint]
        return steps, {"timesteps": steps, "train_seconds": 0.0}
    return None


def load_checkpoint(model, folder: pathlib.Path, steps: int, prefix: str = "hmfp"):
    """
    The run's model as the checkpoint at ``steps`` holds it, on the envs of ``model`` (a new model that rl-zoo's
    ``ExperimentManager`` built from the entry): its weights, optimisers and step count, its replay buffer, and its
    VecNormalize statistics put into the envs' ``VecNormalize`` wherever it sits among their wrappers.

    :param model: the freshly built model, whose envs, device, TensorBoard folder and verbosity the run keeps
    :return: the loaded model
    """
    path, buffer, statistics, _ = checkpoint_files(pathlib.Path(folder), prefix, steps)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None and statistics.exists():
        from stable_baselines3.common.vec_env import VecNormalize

        saved = VecNormalize.load(str(statistics), vec_normalize.venv)
        vec_normalize.obs_rms, vec_normalize.ret_rms = saved.obs_rms, saved.ret_rms
    loaded = type(model).load(
        path, env=model.get_env(), device=model.device, tensorboard_log=model.tensorboard_log, verbose=model.verbose
    )
    if buffer.exists() and hasattr(loaded, "load_replay_buffer"):
        loaded.load_replay_buffer(buffer)
    return loaded


def replace_folder(tmp: pathlib.Path, current: pathlib.Path) -> None:
    """
    Swap ``tmp`` in as ``current``, once every file in it is on disk; a kill midway leaves ``current.old``, which
    ``restore_folder`` puts back.
    """
    fsync_path(tmp)
    old = current.with_name(current.name + ".old")
    if current.exists():
        shutil.rmtree(old, ignore_errors=True)
        current.rename(old)
    tmp.rename(current)
    shutil.rmtree(old, ignore_errors=True)


def restore_folder(current: pathlib.Path) -> None:
    """Undo a swap of ``current`` that a kill interrupted (the complete previous folder is in ``.old``)."""
    old = current.with_name(current.name + ".old")
    if not current.exists() and old.exists():
        old.rename(current)
