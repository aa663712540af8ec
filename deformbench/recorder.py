"""Preallocated timeseries of a run: the keys of docs/design.md section 4, one row per sample.

The loop writes the raw state of each sample with :meth:`Recorder.append` (t, q, u, phase:
copies into preallocated rows, nothing else); :meth:`Recorder.derive` then computes the shape
metrics of every recorded row at once, so the hot loop carries no fitting. Simulators add keys
of their own with :meth:`Recorder.add` (the physics layer: theta, grasp_force, object ...) and
fill row ``i`` after ``append`` returned it.

Every key, its shape, dtype and meaning is declared in :mod:`deformbench.timeseries`: the
recorder allocates its own keys from there and checks each key a simulator adds against it.
"""

from __future__ import annotations

import numpy as np

from deformbench import measures, timeseries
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
        #: The shape symbols known so far (:func:`deformbench.timeseries.sizes`): N, d, and those
        #: the keys added set (V, E, S).
        self.sizes = {"N": n, "d": dim}
        self._arrays: dict[str, np.ndarray] = {}
        for key in timeseries.team_keys(dim):
            self.add(key)
        self._t, self._q, self._u, self._phase = (self._arrays[k] for k in ("t", "q", "u", "phase"))

    def add(self, key: str, shape: tuple[int, ...] | None = None, dtype=None) -> np.ndarray:
        """Preallocate key ``key`` with rows of ``shape`` and ``dtype`` (default: its declared
        ones, :mod:`deformbench.timeseries`); returns the full (capacity, *shape) array.

        Float rows start as NaN and integer rows as -1, so a row nobody filled is visible.
        ValueError if the key is not declared, exists already, or its shape or dtype is not
        the declared one.
        """
        if key in self._arrays:
            raise ValueError(f"timeseries key {key!r} exists already")
        dtype = timeseries.declared(key).dtype if dtype is None else dtype
        shape = timeseries.row_shape(key, self.sizes) if shape is None else tuple(shape)
        self.sizes |= timeseries.fit_row(key, shape, dtype, self.sizes)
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
        """Fill the shape metrics (gamma ... distance_upper) and the team polygon's
        self-intersection flag (:func:`deformbench.measures.team_rows`) of every recorded row
        from q, a block of rows at a time (:func:`blocks`: the temporaries stay small)."""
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
            a["team_self_intersects"][rows] = measures.team_rows(q)

    def __getitem__(self, key: str) -> np.ndarray:
        """The recorded rows of ``key``, (rows, ...) (a view)."""
        return self._arrays[key][: self.rows]

    def data(self) -> dict[str, np.ndarray]:
        """Every key's recorded rows, in declaration order (views)."""
        return {key: a[: self.rows] for key, a in self._arrays.items()}
