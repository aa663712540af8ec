"""Preallocated timeseries of a run: the keys of docs/design.md section 4, one row per sample.

The loop writes the raw state of each sample with :meth:`Recorder.append` (t, q, u, phase:
copies into preallocated rows, nothing else); :meth:`Recorder.derive` then computes the shape
metrics of every recorded row at once, so the hot loop carries no fitting. Simulators add keys
of their own with :meth:`Recorder.add` (the physics layer: theta (T, N), grasp_force (T, N, 2),
object (T, V, 3)) and fill row ``i`` after ``append`` returned it.

Keys (T rows, N robots, d = 2 or 3):

=================  ===========  ====================================================  ========
key                shape        meaning                                               paper
=================  ===========  ====================================================  ========
t                  (T,)         time, s
q                  (T, N, d)    robot positions                                       eq. 1
u                  (T, N, d)    commanded velocities (before actuation noise)
phase              (T,)         index of the active phase (int)
gamma              (T,)         deformation                                           eq. 4
s_h, alpha_h       (T,)         scale and angle (rad) of H (alpha_h: 2D only)         eqs. 5-6
rotation           (T, 3)       rotation vector of R_h = H / s_h, rad (3D only)
s_d, s_q           (T,)         destination and current team sizes, m                 eqs. 7-8
centroid           (T, d)       q_o
H                  (T, d, d)    optimal similarity (Umeyama's in 3D)                  eq. 3
distance           (T, N, N)    |q_ij|
distance_lower     (T, N, N)    s_h |c_ij| - e, e = 2 sqrt(N) sqrt(gamma)             eq. 19
distance_upper     (T, N, N)    s_h |c_ij| + e                                        eq. 19
=================  ===========  ====================================================  ========
"""

from __future__ import annotations

import numpy as np

from deformbench.shape import Shape, distance_bounds, distances

__all__ = ["BLOCK_ROWS", "Recorder", "blocks"]

#: Rows derived at once after a run: the derivations' temporaries are a few times the rows' size.
BLOCK_ROWS = 1024


def blocks(rows: int) -> list[slice]:
    """Slices of at most BLOCK_ROWS rows covering rows 0 .. rows - 1."""
    return [slice(i, min(i + BLOCK_ROWS, rows)) for i in range(0, rows, BLOCK_ROWS)]


class Recorder:
    """Timeseries arrays of ``capacity`` rows, preallocated; rows are filled in order.

    Args:
        capacity: the number of samples a complete run records.
        n: number of robots N.
        dim: space dimension d, 2 or 3.
    """

    def __init__(self, capacity: int, n: int, dim: int = 2):
        self.capacity = int(capacity)
        self.rows = 0
        self._arrays: dict[str, np.ndarray] = {}
        self._t = self.add("t", ())
        self._q = self.add("q", (n, dim))
        self._u = self.add("u", (n, dim))
        self._phase = self.add("phase", (), np.int64)
        angle = ("alpha_h", ()) if dim == 2 else ("rotation", (3,))
        for key, shape in (("gamma", ()), ("s_h", ()), angle, ("s_d", ()), ("s_q", ()),
                           ("centroid", (dim,)), ("H", (dim, dim)), ("distance", (n, n)),
                           ("distance_lower", (n, n)), ("distance_upper", (n, n))):
            self.add(key, shape)

    def add(self, key: str, shape: tuple[int, ...], dtype=np.float64) -> np.ndarray:
        """Preallocate key ``key`` with rows of ``shape``; returns the full (capacity, *shape) array.

        Float rows start as NaN and integer rows as -1, so a row nobody filled is visible.
        """
        if key in self._arrays:
            raise ValueError(f"timeseries key {key!r} exists already")
        fill = np.nan if np.issubdtype(dtype, np.floating) else -1
        self._arrays[key] = np.full((self.capacity, *shape), fill, dtype=dtype)
        return self._arrays[key]

    def append(self, t: float, q: np.ndarray, u: np.ndarray, phase: int) -> int:
        """Record one sample of the raw state; returns its row index.

        Args:
            t: time, s. q: (N, d) positions. u: (N, d) commands. phase: active phase index.
        """
        i = self.rows
        if i == self.capacity:
            raise IndexError(f"the recorder is full ({self.capacity} rows)")
        self._t[i] = t
        self._q[i] = q
        self._u[i] = u
        self._phase[i] = phase
        self.rows = i + 1
        return i

    def derive(self, shape: Shape) -> None:
        """Fill the shape metrics (gamma ... distance_upper) of every recorded row from q, a block
        of rows at a time (:func:`blocks`: the temporaries stay small)."""
        a = self._arrays
        for rows in blocks(self.rows):
            q = self._q[rows]
            f = shape.fit_rows(q)
            a["gamma"][rows], a["s_h"][rows], a["s_d"][rows], a["s_q"][rows] = f.gamma, f.s_h, f.s_d, f.s_q
            if f.alpha_h is not None:
                a["alpha_h"][rows] = f.alpha_h
            else:
                a["rotation"][rows] = f.rotation
            a["centroid"][rows], a["H"][rows] = f.q_o, f.H
            a["distance"][rows] = distances(q)
            a["distance_lower"][rows], a["distance_upper"][rows] = distance_bounds(f)

    def __getitem__(self, key: str) -> np.ndarray:
        """The recorded rows of ``key``, (rows, ...) (a view)."""
        return self._arrays[key][: self.rows]

    def data(self) -> dict[str, np.ndarray]:
        """Every key's recorded rows, in declaration order (views)."""
        return {key: a[: self.rows] for key, a in self._arrays.items()}
