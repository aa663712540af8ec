"""Reading recordings from files, and writing them as .npz or .csv (docs/recordings.md).

:func:`read` picks the format by the file's suffix (or ``format=``):

- ``deform`` (.pkl, .pickle): a DEFORM recording (github.com/roahmlab/DEFORM, data_set/DLOn/),
  a pickled plain nested list of T frames x 3 coordinates x M markers, metres, z up, sampled at
  :data:`DEFORM_RATE`. It is unpickled by an unpickler that refuses every global and persistent
  id, so no file can import or call anything: a file that asks is refused, naming what it asked.
- ``npz``: the arrays ``markers`` (T, M, 3) metres, and optionally ``t`` (T,) seconds, ``rate``
  (one number, Hz, of shape () or (1,)) and ``held`` (K, 2) marker indices, (outer, inner) per
  held end; ``t`` or ``rate`` must be there. Loaded without pickles.
- ``csv``: a header row ``t,m0x,m0y,m0z,m1x,...`` and one row per frame, seconds and metres; no
  rate or held pairs (give them as arguments).

``held`` and ``rate`` given to :func:`read` replace the file's. Without them the held ends are
the first two and the last two markers (:func:`deformbench.recordings.schema.ends`, DEFORM's
layout) and the rate is the file's (DEFORM: 100 Hz; csv: none, t as written). Every problem is a
:class:`RecordingError` naming the file, what is wrong and what was expected.
"""

from __future__ import annotations

import io
import pickle
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from deformbench import rundir
from deformbench.errors import RecordingError
from deformbench.recordings.schema import Recording, ends

__all__ = ["DEFORM_LAYOUT", "DEFORM_RATE", "FORMATS", "NPZ_KEYS", "csv_header", "read", "write"]

#: The file suffixes and the formats they mean.
FORMATS = {".pkl": "deform", ".pickle": "deform", ".npz": "npz", ".csv": "csv"}
#: DEFORM's motion capture rate, Hz (its README, "Dataset").
DEFORM_RATE = 100.0
DEFORM_LAYOUT = ("DEFORM recordings are a nested list of T frames x 3 coordinates x M markers "
                 "(13 in DLO1, 12 in DLO2-5), in metres")
#: The arrays an .npz recording may hold.
NPZ_KEYS = ("markers", "t", "rate", "held")

Held = Sequence[Sequence[int]] | None


def read(path: str | Path, *, format: str | None = None, held: Held = None, rate: float | None = None) -> Recording:
    """The recording in the file ``path``, checked (:class:`Recording`).

    Args:
        path: a .pkl/.pickle (DEFORM), .npz or .csv file.
        format: "deform", "npz" or "csv" instead of the suffix's.
        held: (outer, inner) marker index pairs of the held ends, instead of the file's or the
            default (the first two and the last two markers).
        rate: samples per second, instead of the file's.
    """
    path = Path(path)
    kind = _format(path, format)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read it: {exc.strerror}") from None
    t, markers, file_held, file_rate = _READERS[kind](data, path, rate)
    rate = file_rate if rate is None else rate
    held = file_held if held is None else held
    return Recording(t=t, markers=markers, held=_held(held, markers.shape, path), rate=rate, source=str(path))


def write(recording: Recording, path: str | Path, *, format: str | None = None) -> None:
    """Write ``recording`` to ``path`` as .npz (everything) or .csv (t and markers), atomically;
    :func:`read` gives back the same arrays (a csv the same with its rate and held passed again)."""
    path = Path(path)
    kind = _format(path, format)
    if kind == "npz":
        held = np.asarray(recording.held, dtype=np.int64).reshape(-1, 2)  # (K, 2), (0, 2) when none
        arrays = {"markers": recording.markers, "t": recording.t, "held": held}
        if recording.rate is not None:
            arrays["rate"] = np.float64(recording.rate)
        rundir.write_npz(path, arrays)
    elif kind == "csv":
        rows = np.column_stack([recording.t, recording.markers.reshape(recording.frames, -1)])
        text = io.StringIO()
        np.savetxt(text, rows, fmt="%.17g", delimiter=",", header=csv_header(recording.count), comments="")
        rundir.write_bytes(path, text.getvalue().encode())
    else:
        raise RecordingError(f"{path}: recordings are written as .npz or .csv, not as {kind} files")


def csv_header(markers: int) -> str:
    """The header row of a csv recording of ``markers`` markers: t,m0x,m0y,m0z,m1x,..."""
    return ",".join(["t"] + [f"m{i}{axis}" for i in range(markers) for axis in "xyz"])


def _format(path: Path, format: str | None) -> str:
    """The format named by ``format`` or else by the suffix of ``path``."""
    if format is not None:
        if format not in FORMATS.values():
            raise RecordingError(f"{path}: unknown recording format {format!r}: use one of "
                                 f"{', '.join(sorted(set(FORMATS.values())))}")
        return format
    if path.suffix.lower() not in FORMATS:
        raise RecordingError(f"{path}: unknown recording suffix {path.suffix!r}: use one of "
                             f"{', '.join(FORMATS)} (or name the format)")
    return FORMATS[path.suffix.lower()]


def _held(held: Held, shape: tuple[int, ...], path: Path) -> tuple[tuple[int, int], ...]:
    """``held`` as (outer, inner) pairs, or the default ends of a (T, M, 3) ``shape``."""
    if held is None:
        if len(shape) == 3 and shape[1] < 4:
            raise RecordingError(f"{path}: {shape[1]} markers: the default held ends (the first two and the last "
                                 "two markers) need at least 4; name the held pairs")
        return ends(shape[1]) if len(shape) == 3 else ()
    try:
        pairs = tuple(tuple(pair) for pair in held)
    except TypeError:  # not a sequence of sequences
        pairs = ((),)
    if any(len(pair) != 2 or not all(isinstance(i, int | np.integer) and not isinstance(i, bool) for i in pair)
           for pair in pairs):
        raise RecordingError(f"{path}: held must be (outer, inner) pairs of marker indices, got {held!r}")
    return pairs


class _Refusing(pickle.Unpickler):
    """An unpickler that builds only plain data: every global and persistent id is refused."""

    def __init__(self, data: bytes, path: Path):
        super().__init__(io.BytesIO(data))
        self.path = path

    def find_class(self, module, name):
        raise RecordingError(f"{self.path}: refused: the pickle asks for the global {module}.{name}, which "
                             f"loading it would import and could call; {DEFORM_LAYOUT} and need no global")

    def persistent_load(self, pid):
        raise RecordingError(f"{self.path}: refused: the pickle asks for the persistent object {pid!r:.60}; "
                             f"{DEFORM_LAYOUT} and hold none")


def _deform(data: bytes, path: Path, rate: float | None):
    """(t, markers, held, rate) of a DEFORM pickle's bytes."""
    try:
        frames = _Refusing(data, path).load()
    except RecordingError:
        raise
    # what unpickling raises on bytes that are cut short or are not a pickle
    except (EOFError, pickle.UnpicklingError, ValueError, TypeError, IndexError, KeyError, OverflowError) as exc:
        raise RecordingError(f"{path}: not a complete pickle ({type(exc).__name__}: {exc}): the file is "
                             f"truncated or not a DEFORM recording; {DEFORM_LAYOUT}") from None
    array = _numbers(frames, path)
    if array.ndim != 3 or array.shape[1] != 3:
        raise RecordingError(f"{path}: {DEFORM_LAYOUT}; this one is nested as {array.shape}")
    markers = array.transpose(0, 2, 1)
    rate = DEFORM_RATE if rate is None else rate
    return np.arange(len(markers)) / rate, markers, None, DEFORM_RATE


def _numbers(frames, path: Path) -> np.ndarray:
    """The unpickled object ``frames`` as an array of real numbers, or RecordingError."""
    try:
        array = np.asarray(frames)
    except ValueError:  # lists of unequal lengths
        raise RecordingError(f"{path}: {DEFORM_LAYOUT}; this one has lists of unequal lengths") from None
    if array.dtype.kind not in "iuf":
        what = type(frames).__name__ if array.ndim == 0 else f"{array.dtype} elements"
        raise RecordingError(f"{path}: {DEFORM_LAYOUT} (numbers); this one holds {what}")
    return array


def _npz(data: bytes, path: Path, rate: float | None):
    """(t, markers, held, rate) of an .npz recording's bytes."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: not a readable .npz of arrays ({exc}): the file is truncated, not an "
                             f".npz, or holds pickled objects") from None
    unknown = sorted(set(arrays) - set(NPZ_KEYS))
    if unknown or "markers" not in arrays:
        raise RecordingError(f"{path}: an .npz recording holds markers and optionally t, rate, held; this one "
                             f"has {', '.join(sorted(arrays)) or 'no arrays'}")
    for key, value in arrays.items():
        if value.dtype.kind not in ("iu" if key == "held" else "iuf"):
            raise RecordingError(f"{path}: the array {key} holds {value.dtype} values, not "
                                 f"{'integers' if key == 'held' else 'numbers'}")
    markers, file_rate = arrays["markers"], None
    if "rate" in arrays:
        if arrays["rate"].size != 1:
            raise RecordingError(f"{path}: rate must be a single number (Hz), got an array of shape "
                                 f"{arrays['rate'].shape}")
        file_rate = float(arrays["rate"].item())
    given = file_rate if rate is None else rate
    if "t" not in arrays and given is None:
        raise RecordingError(f"{path}: an .npz recording needs t (seconds) or rate (Hz): it has neither")
    held = arrays.get("held")
    if held is not None and (held.ndim != 2 or held.shape[1] != 2):
        raise RecordingError(f"{path}: held must be (K, 2) marker indices, (outer, inner) per end, got shape "
                             f"{held.shape}")
    t = arrays["t"] if "t" in arrays else np.arange(len(markers)) / given
    return t, markers, None if held is None else held.tolist(), file_rate


def _csv(data: bytes, path: Path, rate: float | None):
    """(t, markers, held, rate) of a csv recording's bytes."""
    try:
        text = data.decode()
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: not a text file: a csv recording is UTF-8 text") from None
    header, _, body = text.partition("\n")
    names = [name.strip() for name in header.split(",")]
    count = (len(names) - 1) // 3
    if names != csv_header(count).split(",") or count == 0:
        raise RecordingError(f"{path}: the header row must be t,m0x,m0y,m0z,m1x,... (t, then x, y, z of each "
                             f"marker), got {header.strip()[:80]!r}")
    if not body.strip():
        raise RecordingError(f"{path}: a header and no frames: a recording needs at least 2 rows")
    try:
        rows = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise RecordingError(f"{path}: {exc} (line 1 is the header; {len(names)} numbers a row)") from None
    if rows.shape[1] != len(names):
        raise RecordingError(f"{path}: rows of {rows.shape[1]} numbers under a header of {len(names)} columns")
    return rows[:, 0], rows[:, 1:].reshape(len(rows), count, 3), None, None


_READERS = {"deform": _deform, "npz": _npz, "csv": _csv}
