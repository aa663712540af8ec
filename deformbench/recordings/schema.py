"""The schema of a recording: marker positions over time, which markers are held, the rate.

A :class:`Recording` is what every reader (:mod:`deformbench.recordings.readers`) returns and
what the geometry (:mod:`deformbench.recordings.geometry`) reads. It is checked once, when it is
made, so code holding one can trust it:

- ``t`` (T,) seconds, strictly increasing, T >= 2;
- ``markers`` (T, M, 3) metres, world frame with z up, finite, M >= 3, the markers in their order
  along the object, no two consecutive ones at one position;
- ``held``: the held ends, one (outer, inner) pair of marker indices per end, e.g. DEFORM's
  ``((0, 1), (12, 11))``: the two markers on one gripper, the outer one first, so that the
  tangent outer -> inner points into the object. Indices in range, no index twice;
- ``rate`` Hz, positive and finite, or None for samples that are not evenly spaced; when given,
  every step of ``t`` is 1 / rate within :data:`RATE_TOLERANCE` of it;
- ``source``: where it came from (the file), the prefix of every error message about it.

The arrays are float64 copies, read-only; recordings compare by identity (== of their arrays has no single truth value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deformbench.errors import RecordingError

__all__ = ["RATE_TOLERANCE", "Recording", "ends"]

#: How far a step of ``t`` may be from 1 / rate, relative to 1 / rate: the rounding of times
#: written as decimals (a 100 Hz clock printed to 9 digits is off by < 1e-9 s = 1e-7 steps).
RATE_TOLERANCE = 1e-6


def ends(markers: int) -> tuple[tuple[int, int], ...]:
    """The default held pairs of ``markers`` markers: the first two and the last two, outer first
    (DEFORM's layout: ``((0, 1), (12, 11))`` for 13 markers)."""
    return ((0, 1), (markers - 1, markers - 2))


@dataclass(frozen=True, eq=False)
class Recording:
    """Markers of an object over time (see the module docstring for every field's meaning).

    Args:
        t: (T,) seconds.
        markers: (T, M, 3) metres.
        held: the held ends, (outer, inner) marker index pairs.
        rate: samples per second, or None for uneven samples.
        source: where it came from (a path), named by every error about it.
    """

    t: np.ndarray
    markers: np.ndarray
    held: tuple[tuple[int, int], ...]
    rate: float | None
    source: str

    def __post_init__(self):
        markers = _readonly(self.markers)
        t = _readonly(self.t)
        object.__setattr__(self, "markers", markers)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "held", tuple((int(a), int(b)) for a, b in self.held))
        if self.rate is not None:
            object.__setattr__(self, "rate", float(self.rate))
        self._check_markers()
        self._check_held()
        self._check_time()

    @property
    def frames(self) -> int:
        """T, the number of samples."""
        return self.markers.shape[0]

    @property
    def count(self) -> int:
        """M, the number of markers."""
        return self.markers.shape[1]

    @property
    def free(self) -> tuple[int, ...]:
        """The markers that are not held, in order."""
        held = {i for pair in self.held for i in pair}
        return tuple(i for i in range(self.count) if i not in held)

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        return float(self.t[-1] - self.t[0])

    def _fail(self, problem: str) -> RecordingError:
        return RecordingError(f"{self.source}: {problem}")

    def _check_markers(self) -> None:
        m = self.markers
        if m.ndim != 3 or m.shape[2] != 3:
            raise self._fail(f"markers must be (frames, markers, 3) in metres, got shape {m.shape}")
        if m.shape[0] < 2:
            raise self._fail(f"a recording needs at least 2 frames, got {m.shape[0]}")
        if m.shape[1] < 3:
            raise self._fail(f"a recording needs at least 3 markers along the object, got {m.shape[1]}")
        bad = np.argwhere(~np.isfinite(m).all(axis=2))
        if len(bad):
            frame, marker = bad[0]
            raise self._fail(f"marker {marker} of frame {frame} is not finite ({m[frame, marker].tolist()}); "
                             f"{len(bad)} marker positions are (fill or drop those frames)")
        same = np.argwhere((m[:, 1:] == m[:, :-1]).all(axis=2))
        if len(same):
            frame, marker = same[0]
            raise self._fail(f"markers {marker} and {marker + 1} of frame {frame} are at the same position "
                             f"{m[frame, marker].tolist()}: consecutive markers must be apart for the arc length")

    def _check_held(self) -> None:
        flat = [i for pair in self.held for i in pair]
        outside = [i for i in flat if not 0 <= i < self.count]
        if outside:
            raise self._fail(f"held marker {outside[0]} is out of range: there are {self.count} markers "
                             f"(0..{self.count - 1}); held pairs {self.held}")
        twice = sorted({i for i in flat if flat.count(i) > 1})
        if twice:
            raise self._fail(f"held marker {twice[0]} is named twice in the held pairs {self.held}: "
                             "each end is two distinct markers, and no marker holds two ends")

    def _check_time(self) -> None:
        t = self.t
        if t.shape != (self.frames,):
            raise self._fail(f"t must be ({self.frames},) seconds, one per frame, got shape {t.shape}")
        if not np.isfinite(t).all():
            raise self._fail(f"time {int(np.argmin(np.isfinite(t)))} is not finite")
        steps = np.diff(t)
        if (steps <= 0).any():
            i = int(np.argmax(steps <= 0))
            raise self._fail(f"t must be strictly increasing: t[{i + 1}] = {t[i + 1]:g} s after "
                             f"t[{i}] = {t[i]:g} s")
        if self.rate is None:
            return
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise self._fail(f"the rate must be a positive number of samples per second, got {self.rate:g}")
        off = np.abs(steps * self.rate - 1.0)
        if (off > RATE_TOLERANCE).any():
            i = int(np.argmax(off))
            raise self._fail(f"t is not sampled at {self.rate:g} Hz: step {i} is {steps[i]:.9g} s, not "
                             f"{1 / self.rate:.9g} s (give the rate the file was recorded at, or none)")


def _readonly(values) -> np.ndarray:
    """A float64, read-only copy of ``values``."""
    out = np.array(values, dtype=np.float64)
    out.flags.writeable = False
    return out
