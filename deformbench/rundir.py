"""The run folder (DESIGN.md section 4): where it goes, and files written atomically.

Every file is written under a temporary name in the same folder and renamed into place
(``os.replace``), so a reader never sees a half-written file under its final name.
timeseries.npz is written byte-for-byte reproducibly (fixed zip timestamps), so the same
config and seed give the same file.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import json
import logging
import math
import os
import zipfile
from pathlib import Path

import numpy as np

from deformbench.errors import RunFolderError

__all__ = [
    "OUTPUTS",
    "RunFolderError",
    "default_folder",
    "logging_to",
    "prepare",
    "read_summary",
    "read_timeseries",
    "write_bytes",
    "write_json",
    "write_npz",
]

#: The files a run writes; ``--force`` removes these (and only these) before a run.
OUTPUTS = ["config.yaml", "timeseries.npz", "summary.json", "figure.png", "video.mp4", "run.log"]
_EPOCH = (1980, 1, 1, 0, 0, 0)


def default_folder(name: str, root: str | Path = "runs") -> Path:
    """runs/<name>-<UTC time>, with -2, -3, ... appended if that exists already."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    base = Path(root) / f"{name}-{stamp}"
    folder, k = base, 1
    while folder.exists():
        k += 1
        folder = base.with_name(f"{base.name}-{k}")
    return folder


def prepare(folder: Path, force: bool) -> None:
    """Create ``folder``; refuse a non-empty one unless ``force`` (which removes old outputs)."""
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"{folder} exists and is not a folder: pick another --out")
    if folder.exists() and any(folder.iterdir()):
        if not force:
            raise RunFolderError(f"{folder} exists and is not empty: pass --force to replace its "
                                 "run files, or pick another --out")
        for name in OUTPUTS:
            (folder / name).unlink(missing_ok=True)
    folder.mkdir(parents=True, exist_ok=True)


@contextlib.contextmanager
def logging_to(path: Path):
    """deformbench's log messages (MuJoCo's warnings) go to the file ``path`` while the block
    runs; the file appears only when something is logged."""
    handler = logging.FileHandler(path, delay=True, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    logger = logging.getLogger("deformbench")
    logger.addHandler(handler)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        handler.close()


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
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
