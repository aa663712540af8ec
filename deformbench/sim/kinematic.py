"""The kinematic simulator: the paper's point robots, dq_i/dt = u_i (eq. 1), by explicit Euler,
optionally carrying a Meshless Shape Matching object (:mod:`deformbench.msm`).

Its plants (:class:`KinematicPlant`, and :class:`MsmPlant` with an object), its initial draws
(:class:`FixedStart`, :class:`RandomStart`, from ``team.initial``) and its
:class:`~deformbench.sim.Simulator` entry (:data:`SIMULATOR`): no grippers; with an object, its
particles are recorded (``object``, ``ghost``, ``render_state``) and rendered through the
physics video path (:mod:`deformbench.physics.particles`). A run of point robots in a few lines
is :func:`deformbench.kinematic.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench import blas, msm, sim
from deformbench.config import KinematicConfig, topology
from deformbench.config.objects import RenderSection
from deformbench.errors import ConfigError
from deformbench.measures import ObjectMeasure
from deformbench.recorder import Recorder, blocks
from deformbench.shape import Shape, as_points, distances

__all__ = ["MAX_DRAWS", "SIMULATOR", "FixedStart", "KinematicPlant", "MsmPlant", "RandomStart", "initial", "plant",
           "recording", "render", "render_shapes"]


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


class MsmPlant(KinematicPlant):
    """N point robots carrying an MSM object: robot i holds particle ``grasp[i]``, which sits at
    the robot and moves with it exactly; the other particles follow shape matching.

    Each step moves the robots (eq. 1), then the object by :meth:`deformbench.msm.Body.step`
    with the held particles set to the robots' new positions and velocities. At every reset the
    object is back in its rest shape, at rest, its held particles moved onto the robots.

    Args:
        q0: (N, 2) initial robot positions.
        dt: the step, s (> 0).
        body: the object (:class:`deformbench.msm.Body`, in the plane).
        grasp: (N,) the particle each robot holds, distinct.
        boundary: the object's boundary, (B,) particle indices and whether it is closed
            (:func:`deformbench.config.topology.boundary`).
    """

    def __init__(self, q0, dt: float, body: msm.Body, grasp, boundary: tuple[np.ndarray, bool]):
        super().__init__(q0, dt)
        self.body = body
        self.grasp = np.array(grasp, dtype=np.intp)
        self._boundary = boundary
        self._place()

    def __getstate__(self) -> dict:
        """The robots' state (:meth:`KinematicPlant.__getstate__`), the object, grasp and boundary."""
        return super().__getstate__() | {"body": self.body, "grasp": self.grasp, "boundary": self._boundary}

    def __setstate__(self, state: dict) -> None:
        KinematicPlant.__init__(self, state["q"], state["dt"])
        self._v, self._q0 = state["v"], state["q0"]
        self.body, self.grasp, self._boundary = state["body"], state["grasp"], state["boundary"]

    def _place(self) -> None:
        """The object at rest in its rest shape, the held particles on the robots."""
        self.body.reset()
        self.body.x[self.grasp] = self.q

    def reset(self, q0=None) -> None:
        """The robots back to their start (or to q0, (N, 2)), the object as at the start."""
        super().reset(q0)
        self._place()

    def step(self) -> None:
        """The robots' Euler step, then the object's shape-matching step with the held particles
        on the robots."""
        super().step()
        self.body.step(self.dt, self.grasp, self.q, self._v.reshape(self.q.shape))

    def vertices(self) -> np.ndarray:
        """(V, 3) the particle positions, m (z = 0): a new array."""
        x = self.body.x
        return np.column_stack([x, np.zeros(len(x))])

    def rest_vertices(self) -> np.ndarray:
        """(V, 3) the particles' rest positions, m (z = 0), the shape the object returns to (as
        :meth:`deformbench.physics.MujocoPlant.rest_vertices`)."""
        x0 = self.body.rest
        return np.column_stack([x0, np.zeros(len(x0))])

    def boundary(self) -> tuple[np.ndarray, bool]:
        """(B,) the particle indices along the object's boundary, and whether it is closed (as
        :meth:`deformbench.physics.MujocoPlant.boundary`)."""
        return self._boundary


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


def plant(config: KinematicConfig) -> KinematicPlant | MsmPlant:
    """The point robots of ``config``, at team.initial.points (at the origin until the first
    reset draws a random start), carrying its MSM object if it has one."""
    initial = config.team.initial
    q0 = np.zeros((config.N, config.dim)) if initial.points is None else np.array(initial.points, dtype=float)
    if config.object is None:
        return KinematicPlant(q0, config.dt)
    obj = config.object
    return MsmPlant(q0, config.dt, obj.msm_body(config.dt), config.grasp, topology.boundary(obj))


def initial(config: KinematicConfig) -> FixedStart | RandomStart:
    """The initial positions of ``config``'s team at each reset: team.initial.points, or drawn
    as team.initial.random says."""
    initial = config.team.initial
    if initial.points is not None:
        return FixedStart(np.array(initial.points, dtype=float))
    random = initial.random
    return RandomStart(random.origin(config.dim), random.spread, (config.N, config.dim), random.min_distance)


def recording(plant, shape: Shape, recorder: Recorder):
    """(sample, derive) of a run carrying an MSM object (both None without one).

    ``sample(row)`` copies the particles into ``object``; ``derive(rows)``, after the loop,
    fills the object's measures (:class:`~deformbench.measures.ObjectMeasure`: gamma_obj
    against its rest shape, its boundary's self-intersections), the ghost markers (the desired
    shape H c_io + q_o of each recorded q) and the render states of the display model
    (:func:`deformbench.physics.particles.states`) a block of rows at a time.
    """
    if not isinstance(plant, MsmPlant):
        return None, None
    V, N = len(plant.body.x), plant.q.shape[0]
    obj = recorder.add("object", (V, 3))
    obj[:, :, 2] = 0.0
    ghost = recorder.add("ghost", plant.q.shape)
    states = recorder.add("render_state", (7 * (V + 2 * N),))
    measure = ObjectMeasure(plant.rest_vertices(), *plant.boundary(), planar=True)
    measured = {k: recorder.add(k) for k in measure.KEYS}
    body = plant.body

    def sample(row: int) -> None:
        obj[row, :, :2] = body.x

    def derive(rows: int) -> None:
        for block in blocks(rows):
            for key, value in measure(obj[block]).items():
                measured[key][block] = value
            ghost[block] = shape.fit_rows(recorder["q"][block]).destination
            states[block] = _states(obj[block], recorder["q"][block], ghost[block])

    return sample, derive


def _states(obj: np.ndarray, q: np.ndarray, ghost: np.ndarray) -> np.ndarray:
    """(T, S) render states of the display model from (T, V, 3) particles and (T, N, 2) robot
    and ghost positions: every mocap body's position, then every one's quaternion (identity),
    bodies in the order particles, robots, ghosts (:mod:`deformbench.physics.particles`)."""
    T = len(obj)
    pos = np.concatenate([obj, _raised(q), _raised(ghost)], axis=1)  # (T, B, 3)
    quat = np.zeros((T, pos.shape[1], 4))
    quat[:, :, 0] = 1.0
    return np.concatenate([pos.reshape(T, -1), quat.reshape(T, -1)], axis=1)


def _raised(a: np.ndarray) -> np.ndarray:
    """(T, N, 3) planar positions (T, N, 2) at z = 0."""
    return np.concatenate([a, np.zeros((*a.shape[:2], 1))], axis=2)


def render_shapes(config: KinematicConfig) -> dict[str, tuple]:
    """The timeseries keys :func:`render` reads and their shapes: t and render_state
    (ConfigError for a run without an object: it has nothing to render)."""
    from deformbench import timeseries

    if config.object is None:
        raise ConfigError("a run of point robots without an object records no render states: a video "
                          "needs an MSM object (object.model: msm) or simulator: mujoco")
    return timeseries.shapes(config, ("t", "render_state"))


def render(config: KinematicConfig, data: dict[str, np.ndarray], path) -> str:
    """Write the video of a recorded run carrying an MSM object to ``path`` through the physics
    video path (:func:`deformbench.physics.render.rerender` of the display model of
    :mod:`deformbench.physics.particles`); returns a one-line report."""
    from deformbench.physics import particles

    return particles.render(config.object.particles(), config.N, config.render or RenderSection(), data, path)


SIMULATOR = sim.register(sim.Simulator(name="kinematic", config=KinematicConfig,
                                       capabilities=sim.Capabilities(render=True),
                                       plant=plant, initial=initial, recording=recording,
                                       render=render, render_shapes=render_shapes))
