"""The run folder (docs/design.md section 4): where it goes, and files written atomically.

Every file is written under a temporary name in the same folder and renamed into place
(``os.replace``), so a reader never sees a half-written file under its final name.
timeseries.npz is written byte-for-byte reproducibly (fixed zip timestamps), so the same
config and seed give the same file.

Rerunning into a folder that holds a run (``--force``) writes the new run into a staging folder
inside it first; :func:`commit` moves the new files into place once they all exist, so a rerun
that is killed leaves the previous run as it was. What a killed run leaves behind (its staging
folder, temporary files) is removed by the next run into that folder. Any failure to create or
write is a :class:`RunFolderError` (one line), and nothing replaces a special file (a device, a
pipe) or a folder.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import json
import logging
import math
import os
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np

from deformbench.errors import RunFolderError

__all__ = [
    "OUTPUTS",
    "RunFolderError",
    "commit",
    "check_arrays",
    "creating",
    "default_folder",
    "discard",
    "logging_to",
    "prepare",
    "read_summary",
    "read_timeseries",
    "writable",
    "write_bytes",
    "write_json",
    "write_npz",
]

#: The files a run writes; ``--force`` replaces these (and only these).
OUTPUTS = ["config.yaml", "timeseries.npz", "summary.json", "figure.png", "video.mp4", "run.log"]
_EPOCH = (1980, 1, 1, 0, 0, 0)
_STAGING = ".deformbench-staging-"
#: A line deformbench writes into run.log (a run.log of other lines is the user's: kept).
_LOG_LINE = re.compile(r"^(DEBUG|INFO|WARNING|ERROR|CRITICAL) deformbench")


def _failed(what: str, path: Path, exc: OSError) -> RunFolderError:
    reason = exc.strerror or str(exc)
    return RunFolderError(f"cannot {what} {path}: {reason}")


def default_folder(name: str, root: str | Path = "runs") -> Path:
    """runs/<name>-<UTC time>, created empty here (-2, -3, ... appended if taken), so two runs
    started at once never share it."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    base = Path(root) / f"{name}-{stamp}"
    folder, k = base, 1
    try:
        base.parent.mkdir(parents=True, exist_ok=True)
        while True:
            try:
                folder.mkdir()  # atomic: exactly one process creates it
                return folder
            except FileExistsError:
                k += 1
                folder = base.with_name(f"{base.name}-{k}")
    except OSError as exc:
        raise _failed("create the run folder", folder, exc) from None


@contextlib.contextmanager
def creating(folder: Path):
    """Make a failure to look at or create ``folder`` inside the block a one-line RunFolderError
    (a dangling link, a file in the way, no permission, a name too long ...)."""
    try:
        if folder.is_symlink() and not folder.exists():
            raise RunFolderError(f"{folder} is a dangling symbolic link: remove it or pick another --out")
        if folder.exists() and not folder.is_dir():
            raise RunFolderError(f"{folder} exists and is not a folder: pick another --out")
        yield
    except OSError as exc:
        raise _failed("create the folder", folder, exc) from None


def prepare(folder: Path, force: bool) -> Path:
    """Check ``folder`` and create it; return where the new run's files go.

    A new or empty folder is written directly (returned as is). One holding files needs
    ``force``; the run then goes into a staging folder inside it (returned) that :func:`commit`
    moves into place. What an earlier, killed run left (staging folders, temporary files) is
    removed first.
    """
    folder = Path(folder)
    with creating(folder):
        folder.mkdir(parents=True, exist_ok=True)
        _remove_leftovers(folder)
        if not any(folder.iterdir()):
            return folder
        if not force:
            raise RunFolderError(f"{folder} exists and is not empty: pass --force to replace its "
                                 "run files, or pick another --out")
        staging = folder / f"{_STAGING}{os.getpid()}"
        staging.mkdir()
        return staging


def commit(staging: Path, folder: Path) -> None:
    """Move the run files of ``staging`` into ``folder`` (summary.json last), remove the
    previous run's files the new run did not write, and the staging folder. Nothing when
    ``staging`` is ``folder`` (a run written directly)."""
    if staging == folder:
        return
    try:
        for name in sorted(OUTPUTS, key=lambda n: n == "summary.json"):
            new, old = staging / name, folder / name
            if new.exists():
                os.replace(new, old)
            elif old.is_file() and (name != "run.log" or _ours(old)):
                old.unlink()
        shutil.rmtree(staging, ignore_errors=True)
    except OSError as exc:
        raise _failed("replace the run files of", folder, exc) from None


def discard(staging: Path, folder: Path, created: bool = False) -> None:
    """Remove a staging folder whose run will not be committed; for a direct run, remove
    ``folder`` itself only when ``created`` (this run made it and wrote no run file in it: it
    failed while being built)."""
    if staging != folder:
        shutil.rmtree(staging, ignore_errors=True)
    elif created:
        shutil.rmtree(folder, ignore_errors=True)


def _ours(log: Path) -> bool:
    """Whether run.log holds only lines deformbench writes."""
    try:
        with log.open(encoding="utf-8", errors="replace") as f:
            return all(_LOG_LINE.match(line) or not line.strip() for line in f)
    except OSError:
        return False


def _remove_leftovers(folder: Path) -> None:
    """Staging folders and temporary files of runs whose process is gone."""
    for path in folder.iterdir():
        pid = _leftover_pid(path.name)
        if pid is None or pid == os.getpid() or _alive(pid):
            continue
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def _leftover_pid(name: str) -> int | None:
    m = re.fullmatch(re.escape(_STAGING) + r"(\d+)|\..+\.(\d+)\.tmp(?:\.mp4)?", name)
    if m is None:
        return None
    return int(m.group(1) or m.group(2))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def logging_to(path: Path):
    """deformbench's log messages (MuJoCo's warnings) go to the file ``path`` while the block
    runs; the file appears only when something is logged."""
    handler = logging.FileHandler(path, delay=True, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    logger = logging.getLogger("deformbench")
    logger.addHandler(handler)
    propagate, logger.propagate = logger.propagate, False  # run.log only: not the root's handlers
    try:
        yield
    finally:
        logger.propagate = propagate
        logger.removeHandler(handler)
        handler.close()


def writable(path: Path) -> Path:
    """``path`` if a run file may be written there: its folder exists and it is not a folder or a
    special file (a device, a pipe); else RunFolderError saying which."""
    path = Path(path)
    if path.is_dir():
        raise RunFolderError(f"{path} is a folder: give a file name")
    if path.exists() and not path.is_file():
        raise RunFolderError(f"{path} is not a regular file (a device or a pipe?): give a file name")
    if not path.parent.is_dir():
        raise RunFolderError(f"cannot write {path}: its folder {path.parent} does not exist")
    return path


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; RunFolderError if it cannot be written there."""
    path = writable(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except OSError as exc:
        raise _failed("write", path, exc) from None
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path: Path, obj: dict) -> None:
    """Write a JSON mapping atomically; non-finite floats become null."""
    write_bytes(path, (json.dumps(_finite(obj), indent=2) + "\n").encode())


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write arrays as an .npz (readable by numpy.load), reproducibly and atomically."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for key, a in arrays.items():
            with z.open(zipfile.ZipInfo(f"{key}.npy", date_time=_EPOCH), "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.ascontiguousarray(a), allow_pickle=False)
    write_bytes(path, buf.getvalue())


def read_timeseries(folder: Path, keys=None) -> dict[str, np.ndarray]:
    """The arrays of folder/timeseries.npz (only ``keys`` when given); RunFolderError if it is
    missing or unreadable."""
    path = folder / "timeseries.npz"
    if not path.is_file():
        raise RunFolderError(f"{folder} is not a run folder: it has no timeseries.npz")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {key: z[key] for key in (z.files if keys is None else keys)}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise RunFolderError(f"{path} cannot be read: {exc}") from None


def check_arrays(data: dict[str, np.ndarray], shapes: dict[str, tuple], path: Path) -> None:
    """RunFolderError naming the first key of ``shapes`` that ``data`` lacks or holds with another
    shape; in ``shapes`` None is "any length" (the samples axis T, the same for every key)."""
    rows = None
    for key, shape in shapes.items():
        if key not in data:
            raise RunFolderError(f"{path}: no {key!r} array: not a timeseries of this run (rerun it)")
        a = data[key]
        rows = len(a) if rows is None and a.ndim else rows
        want = tuple(rows if n is None else n for n in shape)
        if a.shape != want:
            raise RunFolderError(f"{path}: {key!r} has shape {a.shape}, the run's config.yaml implies "
                                 f"{want}: not a timeseries of this run (rerun it)")


def read_summary(folder: Path) -> dict:
    """folder/summary.json, or {} when it is missing or unreadable (an older or partial folder)."""
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def _finite(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    return obj
