"""The kinematic simulator: the paper's point robots, dq_i/dt = u_i (eq. 1), by explicit Euler.

Its plant (:class:`KinematicPlant`), its initial draws (:class:`FixedStart`,
:class:`RandomStart`, from ``team.initial``) and its :class:`~deformbench.sim.Simulator` entry
(:data:`SIMULATOR`): no object, no grippers, nothing to render. A run of point robots in a
few lines is :func:`deformbench.kinematic.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench import blas, sim
from deformbench.config import KinematicConfig
from deformbench.errors import ConfigError
from deformbench.shape import as_points, distances

__all__ = ["MAX_DRAWS", "SIMULATOR", "FixedStart", "KinematicPlant", "RandomStart", "initial", "plant"]


class KinematicPlant:
    """N point robots integrated with explicit Euler, q <- q + dt v.

    Args:
        q0: (N, d) initial positions.
        dt: the integration step, s (> 0).
    """

    def __init__(self, q0, dt: float):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self._axpy = blas.routine("daxpy")
        self.q = as_points(q0, "initial positions q0").copy()
        self.dt = float(dt)
        self._q = self.q.reshape(-1)  # a flat view of q, (N d,)
        self._v = np.zeros_like(self._q)  # the held velocities, flat, (N d,)
        self._blocks = blas.blocks(self._q.size)
        self._q0 = self.q.copy()

    def __getstate__(self) -> dict:
        """The positions, step, held velocities and start: not the BLAS routine nor the flat
        view of q (``__setstate__`` rebuilds them; a pickled view would be a copy)."""
        return {"q": self.q, "dt": self.dt, "v": self._v, "q0": self._q0}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["q"], state["dt"])
        self._v, self._q0 = state["v"], state["q0"]

    def reset(self, q0=None) -> None:
        """Back to the initial positions (or to q0, (N, d), which become the initial ones), at rest."""
        if q0 is not None:
            q0 = as_points(q0, "initial positions q0")
            if q0.shape != self.q.shape:
                raise ValueError(f"initial positions must have shape {self.q.shape}, got {q0.shape}")
            self._q0 = q0.copy()
        self.q[:] = self._q0
        self._v = np.zeros_like(self._q)

    @property
    def observables(self) -> dict:
        """No readouts beyond the positions: point robots hold nothing (an empty dict)."""
        return {}

    def positions(self) -> np.ndarray:
        """The (N, d) positions: the plant's own array, updated in place by :meth:`step`."""
        return self.q

    def apply(self, v: np.ndarray) -> None:
        """Hold the (N, d) velocities v until the next call.

        v is held by reference, not copied (a copy would cost a pass over N d numbers): it must
        not change before the steps that use it. The loop's commands never do: a controller
        returns a new array every call.
        """
        v = np.asarray(v, dtype=np.float64)
        if v.shape != self.q.shape:
            raise ValueError(f"velocities must have shape {self.q.shape}, got {v.shape}")
        self._v = v.reshape(-1)

    def step(self) -> None:
        """q <- q + dt v (eq. 1) in place: one pass of BLAS axpy over q and v."""
        v, q, dt, axpy = self._v, self._q, self.dt, self._axpy
        for i, m in self._blocks:
            axpy(v, q, m, dt, i, 1, i, 1)  # q[i:i+m] += dt v[i:i+m]

    def advance(self, n: int) -> None:
        """n Euler steps under the held velocities."""
        for _ in range(n):
            self.step()


#: Draws of a random start with a minimum distance before the config is refused.
MAX_DRAWS = 10_000


@dataclass(frozen=True, eq=False)
class FixedStart:
    """The same initial positions, ``points`` (N, d), at every reset."""

    points: np.ndarray

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        return self.points


@dataclass(frozen=True, eq=False)
class RandomStart:
    """Initial positions (N, d) drawn uniformly in the square (cube) of side ``spread``, m,
    around ``center`` (d,), redrawn until no two are closer than ``min_distance`` (None: any)."""

    center: np.ndarray
    spread: float
    shape: tuple[int, int]
    min_distance: float | None

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        half = self.spread / 2.0
        if self.min_distance is None:
            return self.center + rng.uniform(-half, half, size=self.shape)
        pairs = np.triu_indices(self.shape[0], 1)
        for _ in range(MAX_DRAWS):
            q = self.center + rng.uniform(-half, half, size=self.shape)
            if distances(q)[pairs].min() >= self.min_distance:
                return q
        N, dim = self.shape
        raise ConfigError(f"team.initial.random: {MAX_DRAWS} draws of {N} robots in a "
                          f"{self.spread:g} m {'square' if dim == 2 else 'cube'} all put two robots closer "
                          f"than min_distance {self.min_distance:g} m: widen spread or lower min_distance")


def plant(config: KinematicConfig) -> KinematicPlant:
    """The point robots of ``config``, at team.initial.points (at the origin until the first
    reset draws a random start)."""
    initial = config.team.initial
    q0 = np.zeros((config.N, config.dim)) if initial.points is None else np.array(initial.points, dtype=float)
    return KinematicPlant(q0, config.dt)


def initial(config: KinematicConfig) -> FixedStart | RandomStart:
    """The initial positions of ``config``'s team at each reset: team.initial.points, or drawn
    as team.initial.random says."""
    initial = config.team.initial
    if initial.points is not None:
        return FixedStart(np.array(initial.points, dtype=float))
    random = initial.random
    return RandomStart(random.origin(config.dim), random.spread, (config.N, config.dim), random.min_distance)


SIMULATOR = sim.register(sim.Simulator(name="kinematic", config=KinematicConfig, capabilities=sim.Capabilities(),
                                       plant=plant, initial=initial))
