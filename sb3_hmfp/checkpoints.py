"""
The run protocol's files, shared by the main job (``sb3_hmfp.walker``) and the benchmark runner
(``sb3_hmfp.benchmark.runner``): how a checkpoint is made durable, how it is marked complete, and how a resume
tells a checkpoint it can trust from one that a kill (or a full disk) cut short.

- A checkpoint is a model zip, its replay buffer and its VecNormalize statistics, then a small JSON file written
  last and atomically (the main job's ``<prefix>_<steps>_steps.json`` manifest, the runner's ``state.json``):
  a checkpoint is complete only when that file is there.
- Before that file is written, every file of the checkpoint is flushed to disk (``fsync``), so that the marker
  never outlives the data it vouches for, not even across a power cut.
- On resume, the newest complete checkpoint is taken (``newest_complete``): a marked checkpoint is still read
  back (``check_readable``) before it is trusted, and each one skipped, unmarked or unreadable, gets a one-line
  warning naming it.
"""

import dataclasses
import io
import json
import os
import pathlib
import pickle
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
