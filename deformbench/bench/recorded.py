"""Replay speed: one recorded rope through ``deformbench replay``'s whole path (plan, run,
files and figure, in this process: one worker, one core) against the recording's own duration.

The recording is made here, not read (no DEFORM data ships): :func:`rope`, DLO1's layout
(13 markers on a 1.04 m rope at 100 Hz, held by the two end pairs) hanging as a catenary whose
right end circles while the left one stays.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from deformbench import recordings, replay
from deformbench.bench.stats import Effort, rounds
from deformbench.sweep.backends import LocalBackend

__all__ = ["MARKERS", "RATE", "rope", "speeds"]

#: DLO1's markers and rate (docs/recordings.md).
MARKERS, RATE = 13, 100.0


def rope(seconds: float) -> recordings.Recording:
    """A synthetic recording of ``seconds`` at :data:`RATE`: (T, 13, 3) markers of a 1.04 m rope
    hanging between ends 0.8 m apart at z = 0.6 m (a catenary of that length), its right end on
    a circle of 0.1 m in the x-z plane, once every 4 s, the shape carried along by the ends."""
    t = np.arange(round(seconds * RATE) + 1) / RATE
    u = np.linspace(-1.0, 1.0, MARKERS)
    span, length = 0.8, 1.04
    a = _catenary(span, length)
    x = 0.5 * span * u
    shape = np.stack([x, 0 * x, 0.6 + a * (np.cosh(x / a) - np.cosh(0.5 * span / a))], axis=1)  # (13, 3)
    phase = 2 * math.pi * t / 4.0
    shift = 0.1 * np.stack([np.cos(phase) - 1.0, 0 * t, np.sin(phase)], axis=1)  # (T, 3)
    weight = (u + 1.0) / 2.0  # 0 at the left end, 1 at the right
    markers = shape[None] + weight[None, :, None] * shift[:, None, :]
    return recordings.Recording(t=t, markers=markers, held=recordings.ends(MARKERS), rate=RATE,
                                source="synthetic DLO1-like rope")


def _catenary(span: float, length: float) -> float:
    """The catenary parameter a of a chain of ``length`` between two points ``span`` apart at
    one height: 2 a sinh(span / 2a) = length (bisection on a)."""
    lo, hi = 1e-3, 1e3
    for _ in range(200):
        a = math.sqrt(lo * hi)
        lo, hi = (a, hi) if 2 * a * math.sinh(span / (2 * a)) > length else (lo, a)
    return math.sqrt(lo * hi)


def speeds(seconds: float, effort: Effort) -> list[tuple[float]]:
    """Per round: the recording's duration over the wall time of replaying it (x real time)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rope.npz"
        recordings.write(rope(seconds), path)
        backend = LocalBackend(1)

        def once() -> float:
            planned = replay.plan([path], Path(tmp) / "out", force=True)
            start = time.perf_counter()
            replay.run(planned, Path(tmp) / "out", backend, log=lambda line: None)
            return seconds / (time.perf_counter() - start)

        return rounds([once], effort)
