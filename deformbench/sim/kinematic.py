"""The kinematic simulator: the paper's point robots, dq_i/dt = u_i (eq. 1), by explicit Euler,
optionally carrying a Meshless Shape Matching object (:mod:`deformbench.msm`), or robots with
dynamics (``team.dynamics``, docs/dynamics.md) driven by the same velocity commands.

Its plants (:class:`KinematicPlant`, :class:`MsmPlant` with an object, :class:`DoubleIntegratorPlant`
and :class:`UnicyclePlant`), its initial draws (:class:`FixedStart`, :class:`RandomStart`, from
``team.initial``) and its :class:`~deformbench.sim.Simulator` entry (:data:`SIMULATOR`): no
grippers; with an object, its particles are recorded (``object``, ``ghost``, ``render_state``)
and rendered through the physics video path (:mod:`deformbench.physics.particles`); with
dynamics, the robots' velocities or headings and ``at_limit``. A run of point robots in a few
lines is :func:`deformbench.kinematic.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench import blas, dynamics, msm, sim
from deformbench.config import KinematicConfig, topology
from deformbench.config.objects import RenderSection
from deformbench.errors import ConfigError
from deformbench.measures import ObjectMeasure
from deformbench.recorder import Recorder, blocks
from deformbench.shape import Shape, as_points, distances

__all__ = ["MAX_DRAWS", "SIMULATOR", "DoubleIntegratorPlant", "FixedStart", "KinematicPlant", "MsmPlant", "RandomStart",
           "UnicyclePlant", "initial", "plant", "recording", "render", "render_shapes"]


class KinematicPlant:
    """N point robots integrated with explicit Euler, q <- q + dt v.

    Args:
        q0: (N, d) initial positions.
        dt: the integration step, s (> 0).
    """

    #: What :meth:`apply` takes: velocities (a double integrator may take accelerations).
    input = "velocity"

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
        KinematicPlant.__init__(self, state["q"], state["dt"])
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
        super().__setstate__(state)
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


class _Limited:
    """The flag of a plant whose inputs meet limits: whether some robot's input was clipped."""

    at_limit: bool = False

    def take_at_limit(self) -> bool:
        """Whether some robot's input was clipped at a limit in a step since the last call (or
        the last reset); clears the flag."""
        clipped, self.at_limit = self.at_limit, False
        return clipped


class DoubleIntegratorPlant(_Limited, KinematicPlant):
    """N double integrators, dq/dt = v, dv/dt = a, driven by the held input: a velocity command
    u, tracked at every step by a = k_v (u - v), or (``input = "acceleration"``, for a law that
    outputs accelerations) the acceleration a itself. Either is clipped to norm max_accel per
    robot (direction kept) and held over the step by the exact update
    (:func:`deformbench.dynamics.double_integrator_step`).

    Args:
        q0: (N, d) initial positions, m (the robots start at rest).
        dt: the step, s (> 0).
        gain: k_v, 1/s (None with accelerations: nothing is tracked).
        max_accel: the largest |a| of a robot, m/s^2 (None: none).
        accelerations: whether :meth:`apply` takes (N, d) accelerations, m/s^2, rather than
            velocity commands.

    Attributes:
        velocity: (N, d) the robots' velocities, m/s, updated in place.
        input: what :meth:`apply` takes, "velocity" or "acceleration".
    """

    def __init__(self, q0, dt: float, gain: float | None, max_accel: float | None = None, *,
                 accelerations: bool = False):
        super().__init__(q0, dt)
        if gain is None and not accelerations:
            raise ValueError("a double integrator tracking velocity commands needs the tracking gain k_v")
        self.gain, self.max_accel = None if gain is None else float(gain), max_accel
        self.input = "acceleration" if accelerations else "velocity"
        self.velocity = np.zeros_like(self.q)

    def __getstate__(self) -> dict:
        """The robots' state (:meth:`KinematicPlant.__getstate__`), their velocities, the tracking
        gain, the limit, the input and the flag."""
        return super().__getstate__() | {"velocity": self.velocity, "gain": self.gain, "max_accel": self.max_accel,
                                         "input": self.input, "at_limit": self.at_limit}

    def __setstate__(self, state: dict) -> None:
        super().__setstate__(state)
        self.velocity, self.gain, self.max_accel = state["velocity"], state["gain"], state["max_accel"]
        self.input, self.at_limit = state["input"], state["at_limit"]

    def reset(self, q0=None) -> None:
        """Back to the start (or to q0, (N, d)), at rest, the flag cleared."""
        super().reset(q0)
        self.velocity[:] = 0.0
        self.at_limit = False

    @property
    def observables(self) -> dict:
        """``velocity``: (N, d) the robots' velocities, m/s (a new array)."""
        return {"velocity": self.velocity.copy}

    def step(self) -> None:
        """The input's acceleration (the tracking one for a velocity command), clipped, then the
        exact update over dt."""
        held = self._v.reshape(self.q.shape)
        if self.input == "velocity":
            a, clipped = dynamics.track(held, self.velocity, self.gain, self.max_accel)
        elif self.max_accel is None:
            a, clipped = held, False
        else:
            a, clipped = dynamics.clip_norm(held, self.max_accel)
        dynamics.double_integrator_step(self.q, self.velocity, a, self.dt)
        self.at_limit |= clipped


class UnicyclePlant(_Limited, KinematicPlant):
    """N unicycles in the plane steering their offset points at the held velocity command u.

    The positions (what the law sees and steers, and what is recorded as q) are the offset
    points p = x + l (cos th, sin th), x the wheels' axle centre. At every step u is converted by
    the Robotarium's diffeomorphism (:func:`deformbench.dynamics.offset_command`), limited
    (:func:`deformbench.dynamics.limit_unicycle`) and held over the step along the exact arc
    (:func:`deformbench.dynamics.unicycle_step`).

    Args:
        q0: (N, 2) initial offset points, m.
        dt: the step, s (> 0).
        offset: l, m (> 0).
        heading0: (N,) initial headings, rad.
        max_turn_rate: the largest |w|, rad/s (None: none).
        max_wheel_speed: the largest wheel speed, m/s, with ``wheel_base`` b, m (None: none).

    Attributes:
        heading: (N,) the headings th, rad, updated in place.
    """

    def __init__(self, q0, dt: float, offset: float, heading0, max_turn_rate: float | None = None,
                 max_wheel_speed: float | None = None, wheel_base: float | None = None):
        super().__init__(q0, dt)
        if self.q.shape[1] != 2:
            raise ValueError(f"unicycles drive in the plane: positions must have shape (N, 2), got {self.q.shape}")
        self.offset = float(offset)
        self.limits = (max_turn_rate, max_wheel_speed, wheel_base)
        self._heading0 = np.array(np.broadcast_to(np.asarray(heading0, dtype=float), (len(self.q),)))
        self.heading = self._heading0.copy()
        self._x = np.empty_like(self.q)  # the axle centres
        self._vw = (np.zeros(len(self.q)), np.zeros(len(self.q)))  # the last step's (v, w)
        self._place()

    def __getstate__(self) -> dict:
        """The robots' state (:meth:`KinematicPlant.__getstate__`), their headings, axle centres and
        last inputs, the offset, limits and the flag."""
        return super().__getstate__() | {"heading": self.heading, "heading0": self._heading0, "x": self._x,
                                         "vw": self._vw, "offset": self.offset, "limits": self.limits,
                                         "at_limit": self.at_limit}

    def __setstate__(self, state: dict) -> None:
        super().__setstate__(state)
        self.heading, self._heading0, self._x, self._vw = state["heading"], state["heading0"], state["x"], state["vw"]
        self.offset, self.limits, self.at_limit = state["offset"], state["limits"], state["at_limit"]

    def _place(self) -> None:
        """The axle centres behind the offset points q at the headings."""
        self._x[:] = dynamics.offset_point(self.q, self.heading, -self.offset)

    def reset(self, q0=None) -> None:
        """Back to the start (or to the offset points q0, (N, 2)) at the initial headings, at rest,
        the flag cleared."""
        super().reset(q0)
        self.heading[:] = self._heading0
        self._vw = (np.zeros(len(self.q)), np.zeros(len(self.q)))
        self._place()
        self.at_limit = False

    @property
    def observables(self) -> dict:
        """``velocity``: (N, 2) the offset points' velocities under the last step's inputs, m/s;
        ``heading``: (N,) the headings, rad (new arrays)."""
        return {"velocity": lambda: dynamics.offset_velocity(*self._vw, self.heading, self.offset),
                "heading": self.heading.copy}

    def step(self) -> None:
        """The command converted at the current headings and limited, then the exact arc over dt;
        the offset points follow."""
        v, w = dynamics.offset_command(self._v.reshape(self.q.shape), self.heading, self.offset)
        v, w, clipped = dynamics.limit_unicycle(v, w, *self.limits)
        dynamics.unicycle_step(self._x, self.heading, v, w, self.dt)
        self.q[:] = dynamics.offset_point(self._x, self.heading, self.offset)
        self._vw = (v, w)
        self.at_limit |= clipped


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
    """The robots of ``config``, at team.initial.points (at the origin until the first reset
    draws a random start): point robots (carrying its MSM object if it has one), or double
    integrators or unicycles as team.dynamics says."""
    initial = config.team.initial
    q0 = np.zeros((config.N, config.dim)) if initial.points is None else np.array(initial.points, dtype=float)
    d = config.team.dynamics
    if config.team.model == "double_integrator":
        return DoubleIntegratorPlant(q0, config.dt, d.velocity_gain, d.max_accel,
                                     accelerations=config.law_output == "acceleration")
    if config.team.model == "unicycle":
        return UnicyclePlant(q0, config.dt, d.offset, d.headings(config.N), d.max_turn_rate, d.max_wheel_speed,
                             d.wheel_base)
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
    """(sample, derive) of a run of robots with dynamics (:func:`_dynamics_sample`, no derive)
    or carrying an MSM object (both None for point robots without one).

    With an object, ``sample(row)`` copies the particles into ``object``; ``derive(rows)``, after the loop,
    fills the object's measures (:class:`~deformbench.measures.ObjectMeasure`: gamma_obj
    against its rest shape, its boundary's self-intersections), the ghost markers (the desired
    shape H c_io + q_o of each recorded q) and the render states of the display model
    (:func:`deformbench.physics.particles.states`) a block of rows at a time.
    """
    if isinstance(plant, _Limited):
        return _dynamics_sample(plant, recorder), None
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


def _dynamics_sample(plant: DoubleIntegratorPlant | UnicyclePlant, recorder: Recorder):
    """``sample(row)``: the double integrators' velocities (``velocity``) or the unicycles'
    headings (``heading``), and whether a limit clipped an input since the previous sample
    (``at_limit``)."""
    state = plant.velocity if isinstance(plant, DoubleIntegratorPlant) else plant.heading
    key = "velocity" if isinstance(plant, DoubleIntegratorPlant) else "heading"
    states, at_limit = recorder.add(key), recorder.add("at_limit")

    def sample(row: int) -> None:
        states[row] = state
        at_limit[row] = plant.take_at_limit()

    return sample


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
    """Write the video of a recorded run carrying an MSM object, among its world's obstacles, to
    ``path`` through the physics video path (:func:`deformbench.physics.render.rerender` of the
    display model of :mod:`deformbench.physics.particles`); returns a one-line report."""
    from deformbench.physics import particles

    world = config.world_geometry
    return particles.render(config.object.particles(), config.N, config.render or RenderSection(), data, path,
                            () if world is None else world.obstacles)


SIMULATOR = sim.register(sim.Simulator(name="kinematic", config=KinematicConfig,
                                       capabilities=sim.Capabilities(render=True),
                                       plant=plant, initial=initial, recording=recording,
                                       render=render, render_shapes=render_shapes))
