"""The experiment schema (docs/design.md section 5) as typed pydantic models.

Every section forbids unknown keys and range-checks every number. Values are stored as the
user wrote them (so a dump is a valid, fully resolved file); what the simulation needs is
converted once, when a model is validated, and exposed as read-only properties: the desired
geometry ``team.shape.c`` ((N, d) array, d = 2 or 3), target scales ``s_1`` from sizes in
metres (eq. 7) and angles in radians from degrees.

A simulator is one subclass of :class:`Config` registered in :data:`SIMULATORS`; it fixes
``simulator`` to its name and adds its own sections (the MuJoCo layer adds object, grippers and
render, and an initial team taken from the object), its cross-key checks
(``_resolve_simulator``), what one recorded sample holds (``_sample_values``, for the memory
guard) and the cost of its step (``_step_cost``, for the run budget).

What would not finish is refused here too: a run whose estimated wall time (its steps times the
step cost of :mod:`deformbench.config.cost`) exceeds ``budget_hours``, a recording larger than
:data:`MAX_RECORD_BYTES`.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    ValidationInfo,
    model_validator,
)
from pydantic_core import PydanticCustomError

from deformbench import control, laws, seeds, world
from deformbench.config import cost, grid
from deformbench.config.overrides import path_of
from deformbench.shape import Shape, direction, distances, proper_rotation, rotation

__all__ = [
    "MAX_BUDGET_HOURS",
    "MAX_RECORD_BYTES",
    "SHORTENED_BY",
    "SIMULATORS",
    "STRATEGIES",
    "Bias",
    "BoundsSection",
    "CompareSection",
    "Config",
    "ControllerSection",
    "DecoupledPhase",
    "DynamicsSection",
    "FixSizePhase",
    "ForceFeedbackSection",
    "KinematicInitial",
    "KinematicTeam",
    "NoiseSection",
    "ObstacleSection",
    "Phase",
    "PhaseBase",
    "Polygon",
    "RandomInitial",
    "RecordSection",
    "RotatePhase",
    "SafetySection",
    "Section",
    "ShapeSection",
    "SpinPhase",
    "StandardPhase",
    "SweepRange",
    "SweepSection",
    "Team",
    "TrackPhase",
    "Waypoint",
    "WorldSection",
]

#: Relative tolerance for "an integer multiple of" checks on periods.
_PERIOD_RTOL = 1e-9
#: Largest recording a config may ask for, bytes (:attr:`Config.record_bytes`: timeseries.npz
#: and the physics buffers it is derived from); a guard against typos in record.every. A run
#: needs 2.5 to 5 times its recording at its peak, when it derives the records after the loop
#: (tracemalloc, tests/test_hostile_input.py), so 1 GiB keeps a run within about 5 GiB.
MAX_RECORD_BYTES = 2**30
#: Key of the validation context naming the override that set ``duration`` (its phases are then
#: fitted into it: :meth:`Config._shorten`).
SHORTENED_BY = "shortened_by"
#: The largest run budget, hours (``budget_hours``): about a year.
MAX_BUDGET_HOURS = 1e4
#: The one law and strategy a team of one robot runs (:meth:`Config._check_single`).
SINGLE_LAW, SINGLE_STRATEGY = "deformation", "standard"
#: Most robots a safety filter takes: its program has a row per pair, solved every control step
#: (7 ms at N = 20, 29 ms at 50, 0.12 s at 100 on this project's machines).
MAX_SAFETY_ROBOTS = 100


def fail(message: str, *at: str | int) -> PydanticCustomError:
    """A validation error ``message`` located at the relative key path ``at``."""
    return PydanticCustomError("config", message, {"at": at})


class Section(BaseModel):
    """Base of every section: unknown keys and non-finite numbers are errors, no coercion."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            for key in data:
                if key not in cls.model_fields:
                    raise PydanticCustomError(
                        "unknown_key", "unknown key", {"key": str(key), "allowed": list(cls.model_fields)}
                    )
        return data


def _between(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False, **kw):
    """A float field bounded by [lo, hi] (ends open on request)."""
    lower = {"gt": lo} if lo_open else {"ge": lo}
    upper = {"lt": hi} if hi_open else {"le": hi}
    return Annotated[float, Field(**lower, **upper, **kw)]


Coordinate = _between(-1e4, 1e4)
#: A point [x, y] of a planar team, or [x, y, z] of a 3D one.
Point = Annotated[list[Coordinate], Field(min_length=2, max_length=3)]
#: A point [x, y] of the plane (a world's).
Point2 = Annotated[list[Coordinate], Field(min_length=2, max_length=2)]
Velocity = Annotated[list[_between(-1e3, 1e3)], Field(min_length=2, max_length=3)]
#: A rotation axis [x, y, z] (any nonzero length).
Axis = Annotated[list[_between(-1e3, 1e3)], Field(min_length=3, max_length=3)]
#: A rotation matrix, three rows [[r11, r12, r13], ...].
Matrix3 = Annotated[list[Annotated[list[_between(-2.0, 2.0)], Field(min_length=3, max_length=3)]],
                    Field(min_length=3, max_length=3)]
Gain = _between(0.0, 1e3, lo_open=True)
#: A speed limit, m/s.
Speed = _between(0.0, 1e3, lo_open=True)
Size = _between(0.0, 1e4, lo_open=True)
AngleDeg = _between(-360.0, 360.0)
Time = _between(0.0, 1e6, lo_open=True)


def _one_or_per_robot(item):
    """One ``item`` for every robot, or a list of them, one per robot (its length is checked
    against the team by :func:`_per_robot_count`)."""
    return Annotated[
        Annotated[item, Tag("as:number")] | Annotated[list[item], Field(min_length=1), Tag("as:list")],
        Discriminator(lambda v: "as:list" if isinstance(v, list) else "as:number")]


def _per_robot_count(value, n: int, noun: str, *at: str) -> None:
    """Refuse a per-robot list (``noun`` its items, e.g. "gain") whose length is not the team's n."""
    if isinstance(value, list) and len(value) != n:
        raise fail(f"{len(value)} {noun}s for a team of {n} robots: give one {noun}, or one per robot", *at)


def _same_dimension(points: list[list[float]], what: str, key: str) -> None:
    """Refuse a list that mixes points [x, y] and [x, y, z]."""
    d = len(points[0])
    for i, p in enumerate(points):
        if len(p) != d:
            raise fail(f"{what} {i} has {len(p)} coordinates but {what} 0 has {d}: give every point "
                       "[x, y] (a planar team) or every one [x, y, z] (a 3D team)", key, i)


def _dimension_mismatch(key: str, got: int, dim: int) -> str:
    """The message for a vector of ``got`` coordinates given to a team in ``dim`` dimensions."""
    team = "a 3D team (desired points [x, y, z])" if dim == 3 else "a planar team (desired points [x, y])"
    return f"{key} has {got} coordinates but the team is {team}: give {dim}"


class Polygon(Section):
    """A regular polygon: vertex i at radius (cos a_i, sin a_i), a_i = angle + 2 pi i / sides."""

    sides: Annotated[int, Field(ge=3, le=1000, description="number of vertices N (one robot each)")]
    radius: Annotated[Size, Field(description="circumradius, m")] = 1.0
    angle_deg: Annotated[AngleDeg, Field(description="direction of vertex 0 from the centre, degrees "
                                                     "(counter-clockwise from +x)")] = 90.0

    def points(self) -> np.ndarray:
        """(sides, 2) vertices, counter-clockwise."""
        a = math.radians(self.angle_deg) + 2.0 * math.pi * np.arange(self.sides) / self.sides
        return self.radius * np.stack([np.cos(a), np.sin(a)], axis=1)


class ShapeSection(Section):
    """The desired geometry {c_i}: exactly one of ``polygon`` or ``points``. Points with three
    coordinates make a 3D team (robots in R^3, eq. 1)."""

    polygon: Annotated[Polygon | None, Field(description="a regular polygon (planar team)")] = None
    points: Annotated[list[Point] | None, Field(min_length=1, max_length=1000, description=(
        "N points [[x, y], ...] (planar team) or [[x, y, z], ...] (3D team), m; one point is a single "
        "robot (gamma = 0, H = I: docs/physics.md, \"A single gripper\")"))] = None
    _shape: Shape = PrivateAttr()

    @model_validator(mode="after")
    def _build(self):
        if (self.polygon is None) == (self.points is None):
            raise fail("give exactly one of 'polygon' or 'points'")
        key = "polygon" if self.points is None else "points"
        if self.points is not None:
            _same_dimension(self.points, "desired point", "points")
        c = self.polygon.points() if self.points is None else np.array(self.points, dtype=float)
        d = distances(c)
        np.fill_diagonal(d, np.inf)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        if d[i, j] <= 1e-9 * max(1.0, float(np.max(np.abs(c)))):
            i, j = sorted((int(i), int(j)))
            raise fail(f"desired points {i} and {j} coincide at {c[i].tolist()}: "
                       "every robot needs its own desired position", key)
        self._shape = Shape(c)
        return self

    @property
    def geometry(self) -> Shape:
        """The validated desired geometry (N, d) with its constants (c_s, c_io, ...)."""
        return self._shape

    @property
    def c(self) -> np.ndarray:
        """(N, d) desired points c_i (d = 2 or 3), read-only."""
        return self._shape.c


#: A positive limit or rate of a robot's dynamics (null: none).
Limit = _between(0.0, 1e6, lo_open=True)
#: The keys of :class:`DynamicsSection` each model takes beyond ``model`` (docs/dynamics.md).
DYNAMICS_KEYS = {
    "single_integrator": (),
    "double_integrator": ("velocity_gain", "max_accel", "mass", "damping", "max_torque"),
    "unicycle": ("offset", "max_turn_rate", "max_wheel_speed", "wheel_base", "heading0_deg", "mass"),
}
#: The double integrator's keys that only MuJoCo's actuated bases take (docs/dynamics.md, "In MuJoCo").
MUJOCO_DYNAMICS_KEYS = ("mass", "damping", "max_torque")  # mass also a unicycle base's
#: The key each model cannot run without (a double integrator's velocity_gain: under a velocity law,
#: :meth:`Config._check_dynamics`).
_DYNAMICS_NEEDS = {"unicycle": "offset"}


class DynamicsSection(Section):
    """How each robot moves under the law's velocity command u (docs/dynamics.md): the paper's
    single integrator (dq/dt = u), a double integrator tracking u (a = k_v (u - v), clipped to
    max_accel; under a law that outputs accelerations, herguedas, driven by them directly) or a
    unicycle steering its offset point at u (the Robotarium's diffeomorphism, then the turn-rate
    and wheel-speed limits). Unicycles in the plane; under simulator: mujoco, planar teams only
    (actuated bases: mass, damping and max_torque are theirs)."""

    model: Annotated[Literal["single_integrator", "double_integrator", "unicycle"], Field(description=(
        "single_integrator: the velocity as commanded (eq. 1); double_integrator: dv/dt = a; unicycle: "
        "forward speed and turn rate"))] = "single_integrator"
    velocity_gain: Annotated[Limit | None, Field(description=(
        "double_integrator: k_v of the velocity tracking a = k_v (u - v), 1/s; at most 1 / dt under simulator: "
        "kinematic (MuJoCo's tracking is implicit: any k_v); required under a velocity law, refused under one "
        "that outputs accelerations (herguedas)"))] = None
    max_accel: Annotated[Limit | None, Field(description=(
        "double_integrator: the largest |a| of each robot, m/s^2, direction kept (null: none)"))] = None
    mass: Annotated[Limit | None, Field(description=(
        "simulator: mujoco: each actuated base's mass m, kg (null: 1 kg); a double integrator's motors' force "
        "limit is m max_accel per axis, a velocity law is tracked with force m velocity_gain (u - v)"))] = None
    damping: Annotated[_between(0.0, 1e6) | None, Field(description=(
        "double_integrator, simulator: mujoco: the viscous damping b of each base's slide joints, N s/m: "
        "m dv/dt = F - b v (null: 0)"))] = None
    max_torque: Annotated[Limit | None, Field(description=(
        "double_integrator, simulator: mujoco: the torque limit of each base's hinge (the gripper's turn), "
        "N m (null: none)"))] = None
    offset: Annotated[Limit | None, Field(description=(
        "unicycle: the distance l of the steered point ahead of the wheels' axle centre, m: "
        "v = cos th ux + sin th uy, w = (-sin th ux + cos th uy) / l"))] = None
    max_turn_rate: Annotated[Limit | None, Field(description=(
        "unicycle: the largest |w|, rad/s (null: none)"))] = None
    max_wheel_speed: Annotated[Limit | None, Field(description=(
        "unicycle: the largest wheel speed |v +- w wheel_base / 2|, m/s, v and w scaled down together "
        "(null: none)"))] = None
    wheel_base: Annotated[Limit | None, Field(description=(
        "unicycle: the distance between the wheels, m (with max_wheel_speed)"))] = None
    heading0_deg: Annotated[_one_or_per_robot(AngleDeg) | None, Field(description=(
        "unicycle: the initial heading of every robot, or a list of N, degrees (counter-clockwise "
        "from +x; null: 0)"))] = None

    @model_validator(mode="after")
    def _keys(self):
        takes = DYNAMICS_KEYS[self.model]
        for key in sorted(self.model_fields_set - {"model"} - set(takes)):
            owner = next(m for m, keys in DYNAMICS_KEYS.items() if key in keys)
            raise fail(f"{key} is a {owner} key, and model is {self.model}: remove it or set model: {owner}", key)
        need = _DYNAMICS_NEEDS.get(self.model)
        if need is not None and getattr(self, need) is None:
            raise fail(f"missing: a {self.model} needs {need} ({type(self).model_fields[need].description})", need)
        if (self.max_wheel_speed is None) != (self.wheel_base is None):
            given, other = ("max_wheel_speed", "wheel_base") if self.wheel_base is None else \
                ("wheel_base", "max_wheel_speed")
            raise fail(f"{given} needs {other}: the wheel speeds are v +- w wheel_base / 2; give both or "
                       "neither", other)
        return self

    def headings(self, n: int) -> np.ndarray:
        """(n,) the initial headings, rad."""
        heading = 0.0 if self.heading0_deg is None else self.heading0_deg
        return np.radians(np.broadcast_to(np.asarray(heading, dtype=float), (n,))).copy()


class Team(Section):
    """The robots: their desired geometry, an optional speed limit and their dynamics."""

    shape: Annotated[ShapeSection, Field(description="desired geometry {c_i}")]
    max_speed: Annotated[_one_or_per_robot(Speed) | None, Field(description=(
        "speed limit, m/s: one for every robot, or a list of N (robot i's limit); a faster "
        "command is scaled down to it, its direction kept (null: none)"))] = None
    dynamics: Annotated[DynamicsSection | None, Field(description=(
        "how each robot moves under the velocity command (docs/dynamics.md; null: a single integrator, "
        "eq. 1)"))] = None
    radius: Annotated[_between(0.0, 1e3) | None, Field(description=(
        "each robot's radius for the violation counters, m: robots i and j collide when |q_i - q_j| < "
        "2 radius (null or 0: points, which collide only where they coincide; docs/world.md)"))] = None

    @model_validator(mode="after")
    def _dynamics(self):
        dynamics = self.dynamics
        if dynamics is None:
            return self
        if dynamics.model == "unicycle" and self.dim != 2:
            raise fail("a unicycle drives in the plane: give team.shape 2D points [x, y], or use model: "
                       "double_integrator for a 3D team", "dynamics", "model")
        _per_robot_count(dynamics.heading0_deg, self.N, "initial heading", "dynamics", "heading0_deg")
        return self

    @property
    def model(self) -> str:
        """The robots' dynamics model (single_integrator without a dynamics section)."""
        return "single_integrator" if self.dynamics is None else self.dynamics.model

    @property
    def N(self) -> int:
        """Number of robots."""
        return self.shape.geometry.N

    @property
    def dim(self) -> int:
        """Space dimension d: 2, or 3 for desired points [x, y, z]."""
        return self.shape.geometry.dim


class RandomInitial(Section):
    """Initial positions drawn uniformly in a square (planar team) or a cube (3D team), from
    the run's seed."""

    spread: Annotated[Size, Field(description="side of the square or cube, m")]
    center: Annotated[Point | None, Field(description=(
        "its centre [x, y] or [x, y, z], m (null: the origin)"))] = None
    min_distance: Annotated[_between(0.0, 1e4) | None, Field(description=(
        "redraw until no two robots are closer than this, m (null: any draw)"))] = None

    def origin(self, dim: int) -> np.ndarray:
        """The (dim,) centre of the draw."""
        return np.zeros(dim) if self.center is None else np.array(self.center, dtype=float)


class KinematicInitial(Section):
    """Initial robot positions: exactly one of ``points`` or ``random``."""

    points: Annotated[list[Point] | None, Field(min_length=1, max_length=1000, description=(
        "N positions [[x, y], ...], or [[x, y, z], ...] for a 3D team, m"))] = None
    random: Annotated[RandomInitial | None, Field(description="positions drawn from the seed")] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.points is None) == (self.random is None):
            raise fail("give exactly one of 'points' or 'random'")
        if self.points is not None:
            _same_dimension(self.points, "initial point", "points")
        return self


class KinematicTeam(Team):
    """The team of point robots (eq. 1)."""

    initial: Annotated[KinematicInitial, Field(description="initial positions q_i(0)")]

    @model_validator(mode="after")
    def _count(self):
        points, random = self.initial.points, self.initial.random
        if points is not None and len(points) != self.N:
            key = ("polygon", "sides") if self.shape.polygon is not None else ("points",)
            raise fail(f"the desired shape has {self.N} points but team.initial.points places "
                       f"{len(points)} robots: give one desired point per robot",
                       "shape", *key)
        if points is not None and len(points[0]) != self.dim:
            raise fail(_dimension_mismatch("team.initial.points", len(points[0]), self.dim),
                       "initial", "points")
        if random is not None and random.center is not None and len(random.center) != self.dim:
            raise fail(_dimension_mismatch("team.initial.random.center", len(random.center), self.dim),
                       "initial", "random", "center")
        return self


#: A sensing-graph edge [i, j] between two robots (0-based).
Edge = Annotated[list[Annotated[int, Field(ge=0, le=999)]], Field(min_length=2, max_length=2)]


class ControllerSection(Section):
    """The team law, its gains and, for the baselines, their sensing graph."""

    law: Annotated[str, Field(description="team law: " + ", ".join(laws.available()) +
                              "; the baselines support the standard and fix_size phases only")] = "deformation"
    gain: Annotated[
        _one_or_per_robot(Gain),
        Field(description="k_c, or a list of N individual gains k_i (eq. 11); "
                          "keep gain * control_dt < 1 (the Euler-discretised law diverges at >= 2)"),
    ] = 1.0
    edges: Annotated[list[Edge] | None, Field(min_length=1, max_length=500_000, description=(
        "sensing graph of the baseline laws: undirected pairs [i, j] of robots, unit weights, "
        "connected (null: the complete graph); the deformation law fits every robot at once and "
        "takes none; affine needs the complete graph"))] = None

    @model_validator(mode="after")
    def _law(self):
        try:
            laws.get(self.law)
        except ValueError as exc:
            raise fail(str(exc), "law") from None
        return self


class PhaseBase(Section):
    """Fields common to every phase."""

    strategy: Annotated[str, Field(description="what the team does: one of the strategies below")]
    until: Annotated[Time | None, Field(description="end time, s; phase i runs while t < until; "
                                                    "the last may omit it (= duration)")] = None
    centroid_velocity: Annotated[Velocity | None, Field(
        description="[vx, vy] (3D team: [vx, vy, vz]) m/s added to every robot's command: moves "
                    "the team without changing H or gamma (transport)")] = None

    def _check_dimension(self, dim: int) -> None:
        """Refuse options of the other dimension (the config calls this with the team's d)."""
        v = self.centroid_velocity
        if v is not None and len(v) != dim:
            raise fail(_dimension_mismatch("centroid_velocity", len(v), dim), "centroid_velocity")

    def _check_shape(self, shape: Shape) -> None:
        """Refuse options the desired shape cannot serve (the config calls this with it; none here)."""


class _Turning(PhaseBase):
    """A phase whose rotation is about z for a planar team and about ``axis`` for a 3D one."""

    axis: Annotated[Axis | None, Field(description=(
        "3D teams: the rotation axis [x, y, z] (any nonzero length, right-handed); planar teams "
        "turn about z and take none"))] = None
    _axis: np.ndarray | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _direction(self):
        if self.axis is not None:
            try:
                self._axis = direction(self.axis)
            except ValueError as exc:
                raise fail(str(exc), "axis") from None
        return self

    def _check_dimension(self, dim: int) -> None:
        super()._check_dimension(dim)
        if dim == 2 and self.axis is not None:
            raise fail("a planar team turns about z: remove axis (it is for teams with desired "
                       "points [x, y, z])", "axis")
        if dim == 3 and self.axis is None and self._needs_axis():
            raise fail(f"a 3D team needs the axis of the {self._turn}: add axis: [x, y, z]", "axis")

    _turn: ClassVar[str] = "rotation"

    def _needs_axis(self) -> bool:
        return True


class StandardPhase(PhaseBase):
    """Standard law (eq. 11): H and the centroid stay constant (Prop. 2, eq. 17)."""

    strategy: Literal["standard"]


class FixSizePhase(PhaseBase):
    """S1: drive the team size to ``size`` without rotating (eq. 20, Sec. V-B)."""

    strategy: Literal["fix_size"]
    size: Annotated[Size, Field(description="target team size s_d, m (eq. 7)")]
    _s_1: float = PrivateAttr(math.nan)

    @property
    def s_1(self) -> float:
        """Target scale s_h = size / sqrt(c_s / N) (eq. 7), set at load."""
        return self._s_1


class RotatePhase(_Turning):
    """S2: rotate the team to a target without rescaling (eq. 24, Sec. V-B; 3D: docs/spatial.md).

    Planar teams: the target angle ``angle_deg`` of H. 3D teams: the target rotation of H,
    ``angle_deg`` about ``axis``, or the matrix ``rotation``."""

    strategy: Literal["rotate"]
    angle_deg: Annotated[AngleDeg | None, Field(description=(
        "target angle alpha_1 of H, degrees (eq. 6); 3D teams: the angle about axis"))] = None
    rotation: Annotated[Matrix3 | None, Field(description=(
        "3D teams: the target rotation of H as three rows [[r11, r12, r13], ...] (instead of "
        "angle_deg and axis)"))] = None
    k_r: Annotated[_between(-1e3, 0.0, hi_open=True), Field(description="rotation gain, < 0")] = -1.0
    _angle: float = PrivateAttr(math.nan)
    _target: np.ndarray | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _targets(self):
        if self.rotation is not None:
            if self.angle_deg is not None or self.axis is not None:
                raise fail("give the target as angle_deg (with axis in 3D) or as rotation, not both",
                           "rotation")
            self._target = _proper_rotation(self.rotation)
            return self
        if self.angle_deg is None:
            raise fail("missing: the target angle_deg (or, for a 3D team, a rotation matrix)", "angle_deg")
        self._angle = math.radians(self.angle_deg)
        if self._axis is not None:
            self._target = rotation(self._axis, self._angle)
        return self

    def _check_dimension(self, dim: int) -> None:
        if dim == 2 and self.rotation is not None:
            raise fail("a planar team's target is angle_deg: rotation is for 3D teams", "rotation")
        super()._check_dimension(dim)

    def _needs_axis(self) -> bool:
        return self.rotation is None

    @property
    def angle(self) -> float:
        """Target angle alpha_1, radians (planar teams)."""
        return self._angle

    @property
    def target(self) -> np.ndarray | None:
        """The (3, 3) target rotation R_1 of a 3D team (None for a planar one)."""
        return self._target


class TrackPhase(_Turning):
    """Special robot 0 enforces H_1 = s_1 R(angle) (eq. 28, Prop. 6); the others run eq. 11.
    3D teams: H_1 = s_1 R(axis, angle), the scale by robot 0 (S1) and the rotation by the team
    (S2) at once (docs/spatial.md)."""

    strategy: Literal["track"]
    size: Annotated[Size, Field(description="target team size s_d, m (eq. 7)")]
    angle_deg: Annotated[AngleDeg, Field(description=(
        "target angle of H, degrees (eq. 6); 3D teams: about axis"))] = 0.0
    k_r: Annotated[_between(-1e3, 0.0, hi_open=True) | None, Field(description=(
        "3D teams: the rotation gain of the turn to the target, < 0 (null: -1)"))] = None
    _s_1: float = PrivateAttr(math.nan)
    _angle: float = PrivateAttr()

    def model_post_init(self, context) -> None:
        self._angle = math.radians(self.angle_deg)

    def _needs_axis(self) -> bool:
        return self.angle_deg != 0.0

    def _check_dimension(self, dim: int) -> None:
        if dim == 2 and self.k_r is not None:
            raise fail("a planar team tracks H_1 by eq. 28 at the rate k_f1 of Prop. 6: remove k_r "
                       "(it is for 3D teams)", "k_r")
        super()._check_dimension(dim)

    @property
    def rotation_gain(self) -> float:
        """k_r of a 3D team's turn to the target (-1 by default)."""
        return -1.0 if self.k_r is None else self.k_r

    @property
    def target(self) -> np.ndarray:
        """The (3, 3) rotation of H_1 for a 3D team (the identity without an axis)."""
        return np.eye(3) if self._axis is None else rotation(self._axis, self._angle)

    @property
    def s_1(self) -> float:
        """Target scale s_h = size / sqrt(c_s / N) (eq. 7), set at load."""
        return self._s_1

    @property
    def angle(self) -> float:
        """Target angle, radians."""
        return self._angle


class SpinPhase(_Turning):
    """Scale-preserving gyration at ``rate_deg_s`` (eq. 24, Prop. 5; 3D: about ``axis``)."""

    strategy: Literal["spin"]
    rate_deg_s: Annotated[_between(-3600.0, 3600.0), Field(description=(
        "angular rate of alpha_h, degrees/s (counter-clockwise > 0); 3D teams: about axis, "
        "right-handed"))]
    _rate: float = PrivateAttr()
    _turn: ClassVar[str] = "spin"

    def model_post_init(self, context) -> None:
        self._rate = math.radians(self.rate_deg_s)

    @property
    def omega(self) -> np.ndarray | None:
        """The (3,) angular velocity rate * axis of a 3D team, rad/s (None for a planar one)."""
        return None if self._axis is None else self._rate * self._axis

    @property
    def rate(self) -> float:
        """Angular rate, rad/s."""
        return self._rate


Weight = _between(0.0, 1e3)
#: The target centroid and size of the decoupled and herguedas phases.
TargetCentroid = Annotated[Point | None, Field(description="target centroid q_0d, m (null: free)")]
TargetSize = Annotated[Size | None, Field(description=(
    "target team size, m: the scale s_d = size / sqrt(c_s / N) (eq. 7; null: free)"))]


class _Targeted(PhaseBase):
    """A phase with the targets ``centroid``, ``angle_deg`` and ``size`` (each null: free) and the
    affine weight ``alpha_g``: the decoupled and herguedas phases, which declare those fields."""

    _angle: float | None = PrivateAttr(None)
    _s_1: float = PrivateAttr(math.nan)

    @model_validator(mode="after")
    def _radians(self):
        if self.angle_deg is not None:
            self._angle = math.radians(self.angle_deg)
        return self

    def _check_dimension(self, dim: int) -> None:
        super()._check_dimension(dim)
        if self.centroid is not None and len(self.centroid) != dim:
            raise fail(_dimension_mismatch("centroid", len(self.centroid), dim), "centroid")

    def _check_shape(self, shape: Shape) -> None:
        """Refuse the affine term on a desired shape of rank below d (its G = Q_b C_b^+ needs C_b^+)."""
        if self.alpha_g > 0:
            try:
                control.decoupled.affine_basis(shape)
            except ValueError as exc:
                raise fail(str(exc), "alpha_g") from None

    @property
    def angle(self) -> float | None:
        """Target angle theta_d, radians (None: free)."""
        return self._angle

    @property
    def s_1(self) -> float:
        """Target scale s_d = size / sqrt(c_s / N) (eq. 7), set at load (nan without size)."""
        return self._s_1


class DecoupledPhase(_Targeted, _Turning):
    """The journal's decoupled full controller U_f (Aranda et al. 2022, eqs. 12, 15-21;
    docs/journal.md), for ``controller.law: decoupled``: U_H and U_G shape the team while U_0,
    U_theta and U_s drive the centroid, the angle and the size to their targets, each at its own
    rate. A weight of 0 switches its term off; a target left out (null) leaves that variable free.
    3D teams: R_h by Kabsch, the rotation by U_Hd to ``angle_deg`` about ``axis`` (U_theta is
    planar)."""

    strategy: Literal["decoupled"]
    alpha_h: Annotated[Weight, Field(description="weight of U_H = H C_b - Q_b (eq. 9), 1/s")] = 1.0
    alpha_g: Annotated[Weight, Field(description=(
        "weight of the affine term U_G = G C_b - Q_b, G = Q_b C_b^+ (eqs. 10-11), 1/s; > 0 needs a "
        "desired shape that is not collinear (3D: not coplanar)"))] = 0.0
    alpha_0: Annotated[Weight, Field(description="rate of U_0 (eq. 15) to the target centroid, 1/s")] = 1.0
    alpha_theta: Annotated[Weight | None, Field(description=(
        "rate of U_theta (eq. 16, or eq. 19 with rotation_term: q) to the target angle_deg, 1/s "
        "(null: 1; planar teams only)"))] = None
    alpha_s: Annotated[Weight, Field(description=(
        "rate of U_s (eq. 17, or eq. 20 with scale_term: q) to the target size, 1/s"))] = 1.0
    alpha_hd: Annotated[Weight, Field(description=(
        "weight of U_Hd = H_d C_b - Q_b (eq. 21), H_d = s_d R_d from size and angle_deg (3D: about "
        "axis), 1/s; the journal's rotation and size control for 3D teams"))] = 0.0
    centroid: TargetCentroid = None
    angle_deg: Annotated[AngleDeg | None, Field(description=(
        "target angle theta_d of H, degrees (null: free); 3D teams: of R_d about axis"))] = None
    size: TargetSize = None
    rotation_term: Annotated[Literal["h", "q"], Field(description=(
        "h: U_theta turns the fitted shape H C_b (eq. 16, decoupled); q: it turns the current shape "
        "Q_b (eq. 19)"))] = "h"
    scale_term: Annotated[Literal["h", "q"], Field(description=(
        "h: U_s scales the fitted shape H C_b (eq. 17, decoupled); q: it scales the current shape "
        "Q_b (eq. 20)"))] = "h"

    @model_validator(mode="after")
    def _targets(self):
        if self.alpha_hd > 0 and (self.size is None or self.angle_deg is None):
            missing = " and ".join(k for k in ("size", "angle_deg") if getattr(self, k) is None)
            raise fail(f"alpha_hd > 0 steers H to the similarity H_d = s_d R_d (eq. 21): give its {missing}, "
                       "or set alpha_hd: 0", "alpha_hd")
        if self.alpha_0 > 0 and self.centroid is not None and self.centroid_velocity is not None:
            raise fail("U_0 holds the centroid at the target centroid, which centroid_velocity would keep "
                       "moving: give one of them (or set alpha_0: 0)", "centroid_velocity")
        return self

    def _needs_axis(self) -> bool:
        return self.angle_deg not in (None, 0.0)

    def _check_dimension(self, dim: int) -> None:
        super()._check_dimension(dim)
        if dim == 3 and self.alpha_theta is not None and self.alpha_theta > 0:
            raise fail("U_theta (eqs. 16, 19) turns the team by the planar quarter turn S, which a 3D team does "
                       "not have (the journal's Sec. V-D uses eqs. 15, 17, 20 and 21 there): remove alpha_theta "
                       "and steer the rotation with alpha_hd > 0, angle_deg and axis", "alpha_theta")
        if dim == 3 and self.rotation_term != "h":
            raise fail("rotation_term: q is U_theta_q (eq. 19), a planar term: remove it for a 3D team "
                       "(use alpha_hd, angle_deg and axis)", "rotation_term")

    @property
    def theta_gain(self) -> float:
        """alpha_theta of a planar team (1 when left null)."""
        return 1.0 if self.alpha_theta is None else self.alpha_theta

    @property
    def target(self) -> np.ndarray | None:
        """The (3, 3) target rotation R_d of a 3D team (the identity without an axis), or None
        without angle_deg."""
        if self._angle is None:
            return None
        return np.eye(3) if self._axis is None else rotation(self._axis, self._angle)


#: (k1, k2) of a term of the herguedas law: its proportional and damping gains.
ShapeGains = Annotated[list[_between(-1e3, 1e3)], Field(min_length=2, max_length=2)]
RateGains = Annotated[list[Gain], Field(min_length=2, max_length=2)]


class HerguedasPhase(_Targeted):
    """Herguedas et al.'s controller for double integrators (ICRA 2022, eqs. 8-10, 17, 19, 20;
    docs/dynamics.md), for ``controller.law: herguedas``: accelerations whose shape terms U_H
    and U_G (weights alpha_h, alpha_g) shape the team while U_s, U_g and U_theta drive the size,
    centroid and angle to their targets, each term with a proportional gain k1 and a damping
    gain k2: [k1, k2]. U_gamma's gains must pass the Hurwitz check of eqs. 11-15. A target left
    out (null) switches its term off. Planar teams of double integrators."""

    strategy: Literal["herguedas"]
    alpha_h: Annotated[Weight, Field(description="weight alpha_H of U_H (eq. 10)")] = 1.0
    alpha_g: Annotated[Weight, Field(description=(
        "weight alpha_G of the affine term U_G (eq. 10); > 0 needs a desired shape that is not collinear"))] = 10.0
    k_h: Annotated[ShapeGains, Field(description=(
        "[k1H, k2H] of U_H = k1H (H C_b - P_b) + k2H (dH/dt C_b - dP_b/dt) (eq. 8), 1/s^2 and 1/s"))] = [4.0, 2.0]
    k_g: Annotated[ShapeGains, Field(description=(
        "[k1G, k2G] of U_G, the affine term of eq. 9, 1/s^2 and 1/s"))] = [4.0, 2.0]
    k_0: Annotated[RateGains, Field(description=(
        "[k1g, k2g] of U_g = -k1g e_g - k2g dP/dt (eq. 19) to the target centroid, 1/s^2 and 1/s"))] = [0.2, 1.0]
    k_s: Annotated[RateGains, Field(description=(
        "[k1s, k2s] of U_s = -k1s e_s (1/s) H C_b - k2s dP_b/dt (eq. 17) to the target size, 1/s^2 and "
        "1/s"))] = [3.0, 1.0]
    k_theta: Annotated[RateGains, Field(description=(
        "[k1t, k2t] of U_theta = -k1t e_theta S H C_b - k2t dP_b/dt (eq. 20) to the target angle, 1/s^2 "
        "and 1/s"))] = [3.0, 1.0]
    centroid: TargetCentroid = None
    angle_deg: Annotated[AngleDeg | None, Field(description=(
        "target angle theta_d of H, degrees (null: free)"))] = None
    size: TargetSize = None

    @model_validator(mode="after")
    def _accelerations(self):
        if self.centroid_velocity is not None:
            raise fail("the herguedas law outputs accelerations, and centroid_velocity is added to velocity "
                       "commands: remove it and steer the centroid with centroid and k_0", "centroid_velocity")
        return self

    def _check_dimension(self, dim: int) -> None:
        if dim != 2:
            raise fail("the herguedas law is planar (U_theta turns by the quarter turn S, eq. 20): give team.shape "
                       "2D points [x, y]", "strategy")
        super()._check_dimension(dim)

    def _check_shape(self, shape: Shape) -> None:
        """The affine term's rank (:class:`_Targeted`), then the Hurwitz check of eqs. 11-15."""
        super()._check_shape(shape)
        problem = control.herguedas.unstable(shape, self.alpha_h, self.alpha_g, self.k_h, self.k_g)
        if problem is not None:
            raise fail(problem, "k_h")


#: Phase strategy name -> its model.
STRATEGIES: dict[str, type[PhaseBase]] = {
    "standard": StandardPhase,
    "fix_size": FixSizePhase,
    "rotate": RotatePhase,
    "track": TrackPhase,
    "spin": SpinPhase,
    "decoupled": DecoupledPhase,
    "herguedas": HerguedasPhase,
}


def _strategy_tag(value) -> str | None:
    s = value.get("strategy") if isinstance(value, dict) else getattr(value, "strategy", None)
    return f"strategy:{s}" if isinstance(s, str) and s in STRATEGIES else None


Phase = Annotated[
    Annotated[StandardPhase, Tag("strategy:standard")]
    | Annotated[FixSizePhase, Tag("strategy:fix_size")]
    | Annotated[RotatePhase, Tag("strategy:rotate")]
    | Annotated[TrackPhase, Tag("strategy:track")]
    | Annotated[SpinPhase, Tag("strategy:spin")]
    | Annotated[DecoupledPhase, Tag("strategy:decoupled")]
    | Annotated[HerguedasPhase, Tag("strategy:herguedas")],
    Discriminator(_strategy_tag, custom_error_type="strategy", custom_error_message="unknown strategy",
                  custom_error_context={"allowed": list(STRATEGIES)}),
]


class Bias(Section):
    """A systematic velocity error on one robot (the paper's Fig. 3)."""

    robot: Annotated[int, Field(ge=0, le=999, description="index of the robot (0-based)")]
    velocity: Annotated[list[_between(-100.0, 100.0)], Field(min_length=2, max_length=3, description=(
        "[vx, vy] (3D team: [vx, vy, vz]) added to its velocity, m/s"))]


class NoiseSection(Section):
    """Perturbations between plant and controller (the paper's Fig. 3)."""

    measurement_std: Annotated[_between(0.0, 10.0), Field(
        description="std of Gaussian noise on every measured coordinate, m")] = 0.0
    actuation_std: Annotated[_between(0.0, 10.0), Field(
        description=("std of Gaussian noise on every commanded velocity coordinate, m/s (on every "
                     "acceleration coordinate, m/s^2, under a law that outputs accelerations)"))] = 0.0
    bias: Annotated[Bias | None, Field(description="systematic velocity error of one robot")] = None


class RecordSection(Section):
    """Sampling of timeseries.npz."""

    every: Annotated[Time | None, Field(
        description="sampling period, s: an integer multiple of control_dt (null: control_dt); a "
                    f"run's recording may take at most {MAX_RECORD_BYTES / 2**30:g} GiB")] = None


class RewardSection(Section):
    """The environment's reward (deformbench.env): r = -(gamma_weight gamma + strain_weight
    max_e |strain_e| + force_weight max_i |f_i|), gamma of the true positions (eq. 4); the step
    that diverges gets ``diverged`` instead."""

    gamma: Annotated[_between(0.0, 1e6), Field(description="weight of the deformation gamma, 1/m^2")] = 1.0
    strain: Annotated[_between(0.0, 1e6), Field(
        description="weight of the largest edge strain (physics only)")] = 0.0
    force: Annotated[_between(0.0, 1e6), Field(
        description="weight of the largest grasp force, 1/N (physics only)")] = 0.0
    diverged: Annotated[_between(-1e9, 0.0), Field(
        description="reward of the step on which the simulation diverges (the episode ends)")] = -1000.0


class SafetySection(Section):
    """The safety filter on every command of every law (deformbench.control.safety): the
    smallest change of the command that keeps the inter-robot distances within bounds and the
    speeds below a limit, by control-barrier constraints solved as a conic program."""

    min_distance: Annotated[Size | None, Field(description=(
        "smallest distance between any two robots, m (collision avoidance; null: none)"))] = None
    max_distance: Annotated[Annotated[
        Annotated[Size, Tag("as:metres")] | Annotated[Literal["object"], Tag("as:object")],
        Discriminator(lambda v: "as:object" if v == "object" else "as:metres")] | None, Field(description=(
            "largest distance between any two robots, m, or 'object' (physics: for each pair of "
            "grippers the rest length of the object between their grasps, so it is never asked to "
            "stretch); null: none"))] = None
    max_speed: Annotated[_one_or_per_robot(Speed) | None, Field(description=(
        "speed limit, m/s: one for every robot, or a list of N (robot i's limit); null: "
        "team.max_speed, if set"))] = None
    rate: Annotated[_between(0.0, 1.0, lo_open=True) | None, Field(description=(
        "barrier rate as a fraction of 1 / control_dt: the share of its remaining margin a pair "
        "may close in one control period (velocity commands; null: 0.5)"))] = None
    clearance: Annotated[Size | None, Field(description=(
        "least distance from a robot's centre to an obstacle's surface or a side of world.bounds, m "
        "(null: team.radius; needed with a world)"))] = None
    barrier_gain: Annotated[_between(0.0, 1e3, lo_open=True) | None, Field(description=(
        "gamma of the braking-distance barriers dh/dt >= -gamma h on robots, obstacles and sides, 1/s "
        "(double integrators under an acceleration law; null: 3, Herguedas et al. 2022's)"))] = None
    stretch_gain: Annotated[_between(0.0, 1e3, lo_open=True) | None, Field(description=(
        "gamma of the maximum-distance barriers, 1/s (double integrators under an acceleration law; "
        "null: 1, Herguedas et al. 2022's)"))] = None
    virtual_agents: Annotated[Annotated[int, Field(ge=0, le=1000)] | None, Field(description=(
        "virtual agents evenly spaced on each edge of the team polygon (robots in order, closed), "
        "kept clearance off every obstacle so an obstacle cannot enter between two robots "
        "(Herguedas et al. 2022 eq. 30: their 16 on four edges is 4; either filter; null: 0, none)"))] = None

    #: The keys that act on velocity commands only, and those on accelerations only (null when
    #: left out, so a resolved config written back out validates the same).
    VELOCITY_KEYS: ClassVar[tuple[str, ...]] = ("max_speed", "rate")
    ACCELERATION_KEYS: ClassVar[tuple[str, ...]] = ("barrier_gain", "stretch_gain")
    #: The value of each of these keys left out (null).
    DEFAULTS: ClassVar[dict[str, float]] = {"rate": 0.5, "barrier_gain": 3.0, "stretch_gain": 1.0,
                                            "virtual_agents": 0}

    def value(self, key: str) -> float:
        """The number ``key`` of :data:`DEFAULTS` holds: as given, or its default when left out."""
        given = getattr(self, key)
        return self.DEFAULTS[key] if given is None else given

    @model_validator(mode="before")
    @classmethod
    def _max_distance(cls, data):
        value = data.get("max_distance") if isinstance(data, dict) else None
        if isinstance(value, str) and value != "object" or isinstance(value, bool):
            raise fail(f"expected a number of metres or 'object', got {value!r}", "max_distance")
        if isinstance(value, float) and not math.isfinite(value):  # null is the one "no bound"
            raise fail(f"{value!r} is not a distance: give a number of metres or 'object', or leave "
                       "max_distance out (null) for no maximum", "max_distance")
        return data

    @model_validator(mode="after")
    def _something(self):
        if self.min_distance is None and self.max_distance is None and self.max_speed is None \
                and self.clearance is None:
            raise fail("the safety section bounds nothing: give min_distance, max_distance, max_speed "
                       "or clearance (or remove the section)")
        if isinstance(self.max_distance, float) and self.min_distance is not None \
                and self.min_distance >= self.max_distance:
            raise fail(f"min_distance {self.min_distance:g} m is not below max_distance "
                       f"{self.max_distance:g} m: no two robots could satisfy both", "min_distance")
        return self


class ForceFeedbackSection(Section):
    """Force feedback on the team's scale for any law (deformbench.control.force): the law runs
    in a world scaled by sigma, which yields while a grasp force passes the limit."""

    limit: Annotated[_between(0.0, 1e6, lo_open=True), Field(description="largest grasp force to allow, N")]
    gain: Annotated[_between(0.0, 1e3, lo_open=True), Field(description=(
        "how fast the scale yields above the limit, 1/s (per unit of relative excess force)"))] = 1.0
    recover: Annotated[_between(0.0, 1e3), Field(description=(
        "how fast the scale returns to the nominal one below the limit, 1/s"))] = 0.2
    compliance: Annotated[_between(0.0, 1e3), Field(description=(
        "how fast each gripper yields to its own grasp force's excess over the limit, (m/s)/N "
        "(0: the scale alone)"))] = 0.2


class SweepRange(Section):
    """Integers start, start + step, ... below stop (as Python's range), e.g. seeds."""

    start: Annotated[int, Field(ge=-2**31, le=2**32, description="first value")] = 0
    stop: Annotated[int, Field(ge=-2**31, le=2**32, description="end, excluded")]
    step: Annotated[int, Field(ge=1, le=2**32, description="increment")] = 1


#: The values of one grid axis: a list, or a range of integers.
AxisValues = Annotated[
    Annotated[list[Any], Field(min_length=1), Tag("as:list")] | Annotated[SweepRange, Tag("as:range")],
    Discriminator(lambda v: "as:list" if isinstance(v, list) else "as:range" if isinstance(v, (dict, SweepRange))
                  else None, custom_error_type="axis_values",
                  custom_error_message="expected a list of values or a range {start, stop, step}"),
]


class SweepSection(Section):
    """The grid ``deformbench sweep`` runs when no ``--grid`` is given (``deformbench run`` ignores it)."""

    grid: Annotated[dict[str, AxisValues], Field(min_length=1, max_length=32, description=(
        "key path (as for --set: controller.gain, phases[0].size, seed) -> its values: a list, "
        "or {start, stop, step} for integers; every combination runs, the last key varying fastest"))]

    @model_validator(mode="after")
    def _axes(self):
        for key in self.grid:
            try:
                self._axis(key)
            except ValueError as exc:
                raise fail(str(exc), "grid", key) from None
        try:
            grid.check_size(self.axes())
        except ValueError as exc:
            raise fail(str(exc), "grid") from None
        return self

    def _axis(self, key: str) -> tuple[str, list]:
        v = self.grid[key]
        return grid.axis(key, v if isinstance(v, list) else grid.int_range(v.start, v.stop, v.step))

    def axes(self) -> list[tuple[str, list]]:
        """The grid as (key path, values) axes, in file order."""
        return [self._axis(key) for key in self.grid]


#: Key paths an arm may not set: the seeds are ``--seeds``, and a point is one run.
_NOT_PER_ARM = ("seed", "name", "compare", "sweep")
#: Most arms, and most snapshots, of a comparison.
MAX_ARMS = 100
MAX_SNAPSHOTS = 8
_ARM_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,39}")


class CompareSection(Section):
    """What ``deformbench compare`` compares and draws (``deformbench run`` and ``sweep`` ignore it):
    named arms, each the file with its own overrides, in place of the laws; the times of the
    snapshots of snapshots.png."""

    arms: Annotated[dict[str, dict[str, Any]] | None,
                    Field(min_length=1, max_length=MAX_ARMS, description=(
                        "arm name (letters, digits, '_', '.', '+', '-') -> its overrides: key path (as for "
                        "--set: controller.law, phases, phases[0].alpha_g) -> value; `deformbench compare` "
                        "runs every arm at every seed, a column each, in file order (null: every law)"))] = None
    snapshots: Annotated[list[_between(0.0, 1e6)] | None, Field(min_length=1, max_length=MAX_SNAPSHOTS,
                                                                 description=(
        "times of the team snapshots in snapshots.png, s, increasing, within the run (null: 0 and "
        "1/27, 1/9, 1/3 and all of the duration)"))] = None

    @model_validator(mode="after")
    def _checked(self):
        for name, sets in (self.arms or {}).items():
            if not _ARM_NAME.fullmatch(name):
                raise fail(f"the arm name {name[:60]!r} is a column, a folder name and a --laws name: use "
                           "at most 40 letters, digits, '_', '.', '+' and '-', starting with a letter or digit",
                           "arms", name[:60])
            for key in sets:
                parts = path_of(key)
                if parts is None:
                    raise fail(f"{key!r} is not a key path: use names joined by dots and [index] for list "
                               "items, as --set takes (controller.law, phases[0].alpha_g)", "arms", name, key)
                if parts[0] in _NOT_PER_ARM:
                    raise fail(f"an arm cannot set {parts[0]}: every arm runs the seeds of --seeds, as one "
                               "experiment; set the other keys", "arms", name, key)
        times = self.snapshots or []
        for k in range(1, len(times)):
            if times[k] <= times[k - 1]:
                raise fail(f"{times[k]:g} s does not come after {times[k - 1]:g} s: give increasing times",
                           "snapshots", k)
        return self


#: Most obstacles a world holds (every recorded sample measures each robot against each).
MAX_OBSTACLES = 100
#: Most waypoints of a moving obstacle.
MAX_WAYPOINTS = 1000


class Waypoint(Section):
    """Where a moving obstacle's centre is at a time."""

    t: Annotated[_between(0.0, 1e6), Field(description="time, s")]
    at: Annotated[Point2, Field(description="the centre [x, y] at time t, m")]


#: The keys of :class:`ObstacleSection` each shape takes beyond its centre and motion.
SHAPE_KEYS = {"circle": ("radius",), "box": ("size", "angle_deg")}


class ObstacleSection(Section):
    """A circle or a box (docs/world.md), static at ``center``, moving from it at ``velocity``,
    or following ``waypoints`` (piecewise linear in time, held before the first and after the
    last; no ``center`` then)."""

    shape: Annotated[Literal["circle", "box"], Field(description="circle (radius) or box (size, angle_deg)")]
    center: Annotated[Point2 | None, Field(description=(
        "the centre [x, y] at t = 0, m (null: with waypoints)"))] = None
    radius: Annotated[Size | None, Field(description="circle: its radius, m")] = None
    size: Annotated[Annotated[list[Size], Field(min_length=2, max_length=2)] | None, Field(description=(
        "box: its sides [w, h] along its own axes, m"))] = None
    angle_deg: Annotated[AngleDeg | None, Field(description=(
        "box: the turn of its w side from +x, degrees (counter-clockwise; null: 0)"))] = None
    velocity: Annotated[Annotated[list[_between(-1e3, 1e3)], Field(min_length=2, max_length=2)] | None, Field(
        description="a constant velocity [vx, vy] of its centre, m/s (null: none)")] = None
    waypoints: Annotated[list[Waypoint] | None, Field(min_length=1, max_length=MAX_WAYPOINTS, description=(
        "the centre's path: [{t: 0, at: [x, y]}, ...], times increasing (null: none)"))] = None

    @model_validator(mode="after")
    def _keys(self):
        for key in sorted(self.model_fields_set & {k for keys in SHAPE_KEYS.values() for k in keys}
                          - set(SHAPE_KEYS[self.shape])):
            raise fail(f"{key} is a key of a {'box' if self.shape == 'circle' else 'circle'}, and shape is "
                       f"{self.shape}: remove it", key)
        need = "radius" if self.shape == "circle" else "size"
        if getattr(self, need) is None:
            raise fail(f"missing: a {self.shape} needs {need} ({type(self).model_fields[need].description})", need)
        if self.waypoints is None and self.center is None:
            raise fail("missing: give the obstacle's center [x, y] (or its waypoints)", "center")
        if self.waypoints is not None:
            if self.center is not None or self.velocity is not None:
                given = "center" if self.center is not None else "velocity"
                raise fail(f"waypoints place the obstacle at every time: remove {given}", given)
            times = [w.t for w in self.waypoints]
            for k in range(1, len(times)):
                if times[k] <= times[k - 1]:
                    raise fail(f"{times[k]:g} s does not come after {times[k - 1]:g} s: give increasing times",
                               "waypoints", k, "t")
        return self

    def obstacle(self) -> world.Obstacle:
        """The core geometry (:class:`deformbench.world.Obstacle`) of this section."""
        if self.waypoints is not None:
            motion = world.Motion.waypoints([w.t for w in self.waypoints], [w.at for w in self.waypoints])
        elif self.velocity is not None:
            motion = world.Motion.constant(self.center, self.velocity)
        else:
            motion = world.Motion.static(self.center)
        if self.shape == "circle":
            return world.Obstacle(motion, radius=self.radius)
        return world.Obstacle(motion, half=0.5 * np.array(self.size, dtype=float),
                              angle=math.radians(self.angle_deg or 0.0))


class BoundsSection(Section):
    """The arena: a robot outside [min, max] counts as a boundary exit."""

    min: Annotated[Point2, Field(description="its lower corner [x, y], m")]
    max: Annotated[Point2, Field(description="its upper corner [x, y], m")]

    @model_validator(mode="after")
    def _order(self):
        for k, axis in enumerate("xy"):
            if self.max[k] <= self.min[k]:
                raise fail(f"max {axis} = {self.max[k]:g} is not above min {axis} = {self.min[k]:g}: give "
                           "max above min on both axes", "max", k)
        return self


class WorldSection(Section):
    """Obstacles and bounds of a planar world (docs/world.md): geometry for the violation
    counters of every run (and the figures)."""

    obstacles: Annotated[list[ObstacleSection], Field(default_factory=list, max_length=MAX_OBSTACLES,
                                                      description="circles and boxes (empty: none)")]
    bounds: Annotated[BoundsSection | None, Field(description="the arena (null: unbounded)")] = None

    def geometry(self) -> world.World:
        """The core geometry (:class:`deformbench.world.World`) of this section."""
        bounds = None if self.bounds is None else world.Bounds(np.array(self.bounds.min, dtype=float),
                                                               np.array(self.bounds.max, dtype=float))
        return world.World(tuple(o.obstacle() for o in self.obstacles), bounds)


class Config(Section):
    """An experiment, common to every simulator (docs/design.md section 5)."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=100,
                               description="run name (default: the file's stem)")] = "experiment"
    description: Annotated[str, Field(pattern=r"^[^\n]*$", max_length=200,
                                      description="one line shown by `deformbench list`")] = ""
    seed: Annotated[int, BeforeValidator(seeds.plain),  # a NumPy integer is the integer it holds
                    Field(ge=0, le=seeds.MAX_SEED, description="seed of every random draw")] = 0
    duration: Annotated[Time, Field(description="simulated time, s: a whole number of steps dt, as many "
                                                "as fit in budget_hours")]
    budget_hours: Annotated[_between(0.0, MAX_BUDGET_HOURS, lo_open=True), Field(description=(
        "the longest a run may take, hours of wall time: a run whose estimated step cost "
        "(docs/physics.md, the cost model) times its steps exceeds it is refused before it starts"))] = 3.0
    simulator: Annotated[str, Field(description="which simulator runs the file (a key of SIMULATORS)")]
    dt: Annotated[_between(0.0, 1.0, lo_open=True), Field(description="integration step, s")]
    control_dt: Annotated[_between(0.0, 10.0, lo_open=True) | None, Field(
        description="controller period, s: an integer multiple of dt (null: dt)")] = None
    team: Annotated[Team, Field(description="the robots")]
    controller: Annotated[ControllerSection, Field(default_factory=ControllerSection,
                                                   description="the team law")]
    phases: Annotated[list[Phase], Field(default_factory=list, max_length=1000, description=(
        "strategies over time (empty: one standard phase for the whole run)"))]
    noise: Annotated[NoiseSection, Field(default_factory=NoiseSection,
                                         description="sensing and actuation perturbations")]
    record: Annotated[RecordSection, Field(default_factory=RecordSection,
                                           description="sampling of timeseries.npz")]
    reward: Annotated[RewardSection, Field(default_factory=RewardSection,
                                           description="the reward of deformbench.env")]
    safety: Annotated[SafetySection | None, Field(description="a safety filter on every command (null: none)")] = None
    force_feedback: Annotated[ForceFeedbackSection | None, Field(description=(
        "force feedback on the team's scale (simulator: mujoco; null: none)"))] = None
    sweep: Annotated[SweepSection | None, Field(description=(
        "parameter grid for `deformbench sweep` (null: none; `--grid` replaces it)"))] = None
    compare: Annotated[CompareSection | None, Field(description=(
        "the arms and snapshots of `deformbench compare` (null: every law, default snapshots)"))] = None
    world: Annotated[WorldSection | None, Field(description=(
        "obstacles and bounds, counted as violations (docs/world.md; null: none)"))] = None
    _notes: tuple[str, ...] = PrivateAttr(())
    #: The controller validation built (:meth:`_check_law`), until a run takes it
    #: (:meth:`controller_for_run`); shallow copies of the config share this list, so only one
    #: of them takes it.
    _built: list[control.Phased] = PrivateAttr(default_factory=list)

    @property
    def notes(self) -> tuple[str, ...]:
        """What loading changed that the file does not say, one line each: the phases that a
        shorter ``duration`` override cut or dropped (the CLI prints these)."""
        return self._notes

    @model_validator(mode="after")
    def _resolve(self, info: ValidationInfo):
        """Cross-key checks; fill the defaults that depend on other keys; convert sizes.

        With ``context={SHORTENED_BY: option}`` (the loader's, when an override sets
        ``duration``) the phases are fitted into the new duration rather than refused."""
        n = self.team.N
        shortened_by = (info.context or {}).get(SHORTENED_BY)
        if shortened_by is not None:
            self._shorten(shortened_by)
        _set(self, "control_dt", self.dt if self.control_dt is None else self.control_dt)
        _multiple(self.duration, self.dt, "duration", "dt")
        self._check_budget()
        _multiple(self.control_dt, self.dt, "control_dt", "dt")
        _set(self.record, "every", self.control_dt if self.record.every is None else self.record.every)
        if self.record.every > self.duration:
            raise fail(f"{self.record.every:g} s is longer than the run (duration {self.duration:g} s)",
                       "record", "every")
        _multiple(self.record.every, self.control_dt, "record.every", "control_dt")
        _per_robot_count(self.controller.gain, n, "gain", "controller", "gain")
        _per_robot_count(self.team.max_speed, n, "speed limit", "team", "max_speed")
        if self.safety is not None:
            _per_robot_count(self.safety.max_speed, n, "speed limit", "safety", "max_speed")
        bias = self.noise.bias
        if bias is not None and bias.robot >= n:
            raise fail(f"robot {bias.robot} does not exist: the team has robots 0..{n - 1}",
                       "noise", "bias", "robot")
        if bias is not None and len(bias.velocity) != self.dim:
            raise fail(_dimension_mismatch("noise.bias.velocity", len(bias.velocity), self.dim),
                       "noise", "bias", "velocity")
        self._resolve_phases()
        self._check_snapshots()
        self._resolve_simulator()
        self._check_safety()
        self._check_world()
        if self.record_bytes > MAX_RECORD_BYTES:
            raise fail(f"{self.samples} samples of {self._recorded()} need {self.record_bytes / 2**30:.1f} "
                       f"GiB: raise record.every or shorten the run (duration {self.duration:g} s; a "
                       f"recording takes at most {MAX_RECORD_BYTES / 2**30:g} GiB)", "record", "every")
        return self

    def _check_snapshots(self) -> None:
        """Refuse a snapshot time after the end of the run."""
        times = [] if self.compare is None else self.compare.snapshots or []
        if times and times[-1] > self.duration:
            raise fail(f"{times[-1]:g} s is after the end of the run (duration {self.duration:g} s)",
                       "compare", "snapshots", len(times) - 1)

    def _check_budget(self) -> None:
        """Refuse a run whose estimated wall time (steps times :meth:`_step_cost`) exceeds
        ``budget_hours``."""
        each, what, smaller = self._step_cost()
        hours = self.steps * each / 3600
        if hours <= self.budget_hours:
            return
        if hours <= MAX_BUDGET_HOURS:
            more = f" or raise budget_hours (to {cost.round_up(hours)} for this one)"
        else:
            more = f" (budget_hours is at most {MAX_BUDGET_HOURS:g})"
        raise fail(f"{self.duration:g} s in steps of dt = {self.dt:g} s is {self.steps:.3g} steps; at an "
                   f"estimated {cost.duration(each)} a step ({what}) that is {hours:.3g} hours, more than "
                   f"budget_hours = {self.budget_hours:g}: raise dt, shorten the run{smaller}{more}", "duration")

    def _step_cost(self) -> tuple[float, str, str]:
        """(estimated wall seconds of a step, what it is the cost of, ', ' and how to make a step
        cheaper, for messages): point robots here (:data:`deformbench.config.cost.KINEMATIC_STEP`)."""
        return cost.KINEMATIC_STEP, "point robots, the fastest measured", ""

    def _check_safety(self) -> None:
        """Refuse distance bounds that no placement of two robots meets (a pair's max_distance at
        or below min_distance), that the desired shape cannot meet at any size (the bounds'
        ratio narrower than the shape's), or at the sizes the phases aim at; each names the
        pair of robots and the numbers."""
        safety = self.safety
        if safety is None:
            return
        self._check_safety_keys()
        if self.N > MAX_SAFETY_ROBOTS:
            raise fail(f"the safety filter solves a program over every pair of robots at each control step: "
                       f"{self.N} robots are {self.N * (self.N - 1) // 2} pairs; it takes at most "
                       f"{MAX_SAFETY_ROBOTS} robots (0.12 s a step at 100)", "safety")
        pairs = np.triu_indices(self.N, 1)
        c = distances(self.team.shape.c)[pairs]
        low, high = safety.min_distance, self.max_distances()
        bound = None if high is None else high[pairs]

        def pair(k) -> str:
            return f"robots {pairs[0][k]} and {pairs[1][k]}"

        near = int(np.argmin(c))  # the pair a min_distance binds first
        if low is not None and bound is not None:
            tight = int(np.argmin(bound))
            if bound[tight] <= low:
                raise fail(f"safety.max_distance ({safety.max_distance}) allows {pair(tight)} at most "
                           f"{bound[tight]:.3g} m apart, not above safety.min_distance {low:g} m: no two "
                           "robots could satisfy both; lower min_distance", "safety", "min_distance")
            far = int(np.argmin(bound / c))  # the pair a max_distance binds first
            if bound[far] / low < c[far] / c[near]:
                raise fail(f"the desired shape's distances span a ratio of {c[far] / c[near]:.3g} (from "
                           f"{c[near]:.3g} m, {pair(near)}, to {c[far]:.3g} m, {pair(far)}, at scale 1), more "
                           f"than their max_distance / min_distance = {bound[far] / low:.3g}: no size of the "
                           "shape meets both bounds", "safety")
        for i, phase in enumerate(self.phases):
            if not isinstance(phase, (FixSizePhase, TrackPhase, DecoupledPhase)) or phase.size is None:
                continue
            scale = phase.s_1
            if low is not None and scale * c[near] < low:
                raise fail(f"at the target size {phase.size:g} m of phases[{i}] the desired shape puts "
                           f"{pair(near)} {scale * c[near]:.3g} m apart, below safety.min_distance {low:g} m: "
                           "raise the size or lower the bound", "safety", "min_distance")
            over = scale * c - (np.inf if bound is None else bound)
            if np.any(over > 0):
                k = int(np.argmax(over))
                raise fail(f"at the target size {phase.size:g} m of phases[{i}] the desired shape puts {pair(k)} "
                           f"{scale * c[k]:.3g} m apart, above their safety.max_distance "
                           f"{bound[k]:.3g} m: lower the size or raise the bound", "safety", "max_distance")

    def _check_safety_keys(self) -> None:
        """Refuse the safety keys of the other kind of command: the velocity filter's (max_speed,
        rate) under a law that outputs accelerations, the barriers' gains under one that outputs
        velocities; and a barrier filter without team.dynamics.max_accel (its braking bound)."""
        accelerations = self.law_output == "acceleration"
        law = self.controller.law
        if accelerations:
            wrong, why = SafetySection.VELOCITY_KEYS, (f"controller.law {law} outputs accelerations, filtered by "
                                                       "braking-distance barriers (docs/safety.md)")
        else:
            wrong, why = SafetySection.ACCELERATION_KEYS, (f"controller.law {law} outputs velocity commands "
                                                           "(its filter is the velocity one, docs/safety.md)")
        for key in (k for k in wrong if getattr(self.safety, k) is not None):
            raise fail(f"safety.{key} is a key of the {'velocity' if accelerations else 'acceleration'} filter, "
                       f"and {why}: remove it", "safety", key)
        if accelerations and self.team.dynamics.max_accel is None:
            raise fail(f"the braking-distance barriers brake at each robot's largest acceleration, and controller.law "
                       f"{law} outputs accelerations with none set: give team.dynamics.max_accel (m/s^2)",
                       "team", "dynamics", "max_accel")

    @property
    def safety_clearance(self) -> float:
        """The safety filter's least distance from a robot's centre to the world's obstacles and
        sides, m: safety.clearance, else team.radius, else 0."""
        given = None if self.safety is None else self.safety.clearance
        return given if given is not None else (self.team.radius or 0.0)

    def _check_world(self) -> None:
        """Refuse a world around a 3D team (worlds are planar for now)."""
        if self.world is not None and self.dim != 2:
            raise fail("a world is planar (obstacles and bounds [x, y]) and this team is 3D: remove the world "
                       "section or give team.shape 2D points", "world")

    @property
    def world_geometry(self) -> world.World | None:
        """The world's core geometry (:class:`deformbench.world.World`), None without one."""
        return None if self.world is None else self.world.geometry()

    def max_distances(self) -> np.ndarray | None:
        """(N, N) the safety filter's largest distance of each pair, m (inf on the diagonal and
        on unbounded pairs), or None without one."""
        high = None if self.safety is None else self.safety.max_distance
        if high is None:
            return None
        if high == "object":
            raise fail("point robots hold no object: give max_distance in metres (or 'object' with "
                       "simulator: mujoco)", "safety", "max_distance")
        D = np.full((self.N, self.N), float(high))
        np.fill_diagonal(D, np.inf)
        return D

    #: Whether runs of this simulator record the physics testbed's keys (grasp forces, strain
    #: ...: :mod:`deformbench.timeseries`, ``when`` physics).
    records_object: ClassVar[bool] = False

    @property
    def holds_object(self) -> bool:
        """Whether the team holds an object whose vertices, render states and ghost markers
        its runs record (:mod:`deformbench.timeseries`, ``when`` object): none for the base."""
        return False

    def record_sizes(self) -> dict[str, int]:
        """The sizes of the recorded arrays' symbols beyond N and d (:func:`deformbench.
        timeseries.sizes`): none for the base."""
        return {}

    def _resolve_simulator(self) -> None:
        """A simulator's own cross-key checks, after the common ones and before the recording's
        size is checked (none for the base)."""

    def _sample_values(self) -> int:
        """Numbers one sample of the recording holds (8 bytes each, :class:`~deformbench.recorder.
        Recorder`): t, phase, q and u, the fit (gamma, s_h, s_d, s_q, alpha_h or the 3D rotation
        vector, centroid, H), the N x N distances with their Prop. 3 bounds, the team polygon's
        self-intersection flag and, with a safety filter, its change and slack, with force
        feedback its scale."""
        n, d = self.N, self.dim
        return (3 * n * n + 2 * n * d + 7 + (1 if d == 2 else 3) + d + d * d + 2 * (self.safety is not None)
                + (self.force_feedback is not None))

    def _recorded(self) -> str:
        """What a sample records, for messages: '4 robots'."""
        return f"{self.N} robots"

    def _shorten(self, option: str) -> None:
        """Run the phases up to ``duration``: a phase ending after it ends there, a phase that
        would start at or after it is dropped, and so is a ``compare.snapshots`` time after it;
        :attr:`notes` names each one and ``option``."""
        kept, changed, start = [], [], 0.0
        for i, phase in enumerate(self.phases):
            label, end = f"phases[{i}] ({phase.strategy})", phase.until
            if start >= self.duration:
                changed.append(f"{label}, from {start:g} s, dropped")
            else:
                if end is not None and end > self.duration:
                    changed.append(f"{label} cut at {self.duration:g} s (was until {end:g} s)")
                    _set(phase, "until", self.duration)
                kept.append(phase)
            start = self.duration if end is None else end
        if changed:
            _set(self, "phases", kept)
        times = [] if self.compare is None else self.compare.snapshots or []
        late = [s for s in times if s > self.duration]
        if late:  # the snapshots the shorter run reaches (none: compare's default times)
            _set(self.compare, "snapshots", [s for s in times if s <= self.duration] or None)
            changed.append(f"compare.snapshots at {', '.join(f'{s:g}' for s in late)} s dropped")
        if changed:
            self._notes = (f"{option}: the run ends at {self.duration:g} s: {'; '.join(changed)}",)

    def _resolve_phases(self) -> None:
        if not self.phases:
            _set(self, "phases", [StandardPhase(strategy="standard")])
        self._check_single()
        law = laws.get(self.controller.law)
        last = len(self.phases) - 1
        previous = 0.0
        shape = self.team.shape.geometry
        for i, phase in enumerate(self.phases):
            if phase.strategy not in law.strategies:
                having = [name for name in laws.available() if phase.strategy in laws.get(name).strategies]
                raise fail(f"strategy {phase.strategy!r} is not available with controller.law {law.name!r} "
                           f"(laws that have it: {', '.join(having)}); {law.name} supports: "
                           f"{', '.join(law.strategies)}", "phases", i, "strategy")
            if phase.until is None:
                if i != last:
                    raise fail("missing: every phase but the last needs an end time", "phases", i, "until")
                _set(phase, "until", self.duration)
            if phase.until <= previous:
                raise fail(f"{phase.until:g} s does not come after the previous phase's end "
                           f"({previous:g} s): until times must increase strictly", "phases", i, "until")
            if phase.until > self.duration:
                raise fail(f"{phase.until:g} s is after the end of the run (duration {self.duration:g} s)",
                           "phases", i, "until")
            previous = phase.until
            try:
                phase._check_dimension(self.dim)
                phase._check_shape(shape)
            except PydanticCustomError as exc:
                raise fail(exc.message(), "phases", i, *exc.context["at"]) from None
            _check_observable(phase, shape, i)
            if isinstance(phase, (FixSizePhase, TrackPhase, _Targeted)) and phase.size is not None:
                phase._s_1 = shape.scale_of(phase.size)
        self._check_law(law, shape)

    def _check_single(self) -> None:
        """Refuse what a team of one robot cannot run: a single point is similar to any other
        (gamma = 0, team size 0, H = I for every position: :mod:`deformbench.shape`), so there is
        no shape, size or rotation to steer and no pair to keep apart. It runs the deformation
        law's standard strategy (u = 0) moved by centroid_velocity (or, in MuJoCo,
        team.trajectory); any other law or strategy, the safety filter and force feedback are
        refused, each at its key."""
        if self.N > 1:
            return
        why = "a single robot has no shape to steer (gamma = 0, team size 0, H = I wherever it is)"
        if self.controller.law != SINGLE_LAW:
            raise fail(f"{why}, so controller.law {self.controller.law} has nothing to do: remove controller.law "
                       f"(or set it to {SINGLE_LAW}) and move the robot with the phases' centroid_velocity",
                       "controller", "law")
        for i, phase in enumerate(self.phases):
            if phase.strategy != SINGLE_STRATEGY:
                raise fail(f"{why}, so strategy {phase.strategy} has nothing to do: use strategy: "
                           f"{SINGLE_STRATEGY} and move the robot with centroid_velocity", "phases", i, "strategy")
        if self.safety is not None:
            raise fail("the safety filter keeps pairs of robots apart and a single robot has none: remove safety "
                       "(team.max_speed limits its speed)", "safety")
        if self.force_feedback is not None:
            raise fail(f"force feedback yields the team's scale, and {why}: remove force_feedback",
                       "force_feedback")

    def _check_law(self, law: laws.Law, shape: Shape) -> None:
        """What a law that outputs accelerations needs (:meth:`_check_accelerations`), the sensing
        graph, then the phases' controllers built, once: what the law refuses (affine with N < 4,
        say) is a config error here rather than a failed run later, and the first run of this
        config takes them (:meth:`controller_for_run`)."""
        if law.output == "acceleration":
            self._check_accelerations(law)
        edges = self.controller.edges
        if edges is not None:
            if not law.graph:
                raise fail(f"the {law.name} law fits every robot at once (eq. 3) and takes no sensing "
                           "graph: remove controller.edges or pick a baseline law", "controller", "edges")
            try:
                control.adjacency(self.N, edges)
            except ValueError as exc:
                raise fail(str(exc), "controller", "edges") from None
        try:
            self._built[:] = [self._phased(law, shape)]
        except ValueError as exc:
            raise fail(str(exc), "controller", "law") from None

    def _check_accelerations(self, law: laws.Law) -> None:
        """Refuse what cannot take a law's accelerations: robots other than double integrators,
        and the options that act on velocity commands (the shared gain, a speed limit and a bias;
        the safety filter's velocity keys: :meth:`_check_safety`). Actuation noise perturbs the
        accelerations."""
        if self.team.model != "double_integrator":
            raise fail(f"controller.law {law.name} outputs accelerations, which drive double integrators: set "
                       f"team.dynamics: {{model: double_integrator}} (a "
                       f"{self.team.model} takes velocity commands)",
                       "team", "dynamics", *(("model",) if self.team.dynamics is not None else ()))
        refused = [
            (self.controller.gain != 1.0, ("controller", "gain"), f"the {law.name} law sets its gains per term"),
            (self.team.max_speed is not None, ("team", "max_speed"),
             "a speed limit bounds velocity commands (bound the accelerations with team.dynamics.max_accel)"),
            (self.team.dynamics.velocity_gain is not None, ("team", "dynamics", "velocity_gain"),
             "nothing is tracked: the accelerations drive the robots directly"),
            (self.noise.bias is not None, ("noise", "bias"), "a bias is a velocity error"),
        ]
        for given, at, why in refused:
            if given:
                raise fail(f"{why}, and controller.law {law.name} outputs accelerations: remove "
                           f"{'.'.join(at)}", *at)

    def _check_tracking(self) -> None:
        """Refuse a double-integrator team under a velocity law without the tracking gain."""
        dynamics = self.team.dynamics
        if self.team.model == "double_integrator" and dynamics.velocity_gain is None and self.law_output == "velocity":
            raise fail("missing: a double_integrator needs velocity_gain "
                       f"({type(dynamics).model_fields['velocity_gain'].description}) to track a velocity law's "
                       "commands", "team", "dynamics", "velocity_gain")

    @property
    def law_output(self) -> str:
        """What the team law outputs: "velocity" or "acceleration" (:attr:`deformbench.laws.Law.output`)."""
        return laws.get(self.controller.law).output

    def _phased(self, law: laws.Law, shape: Shape) -> control.Phased:
        """The phases' controllers under ``law`` for the desired ``shape``, as one
        :class:`~deformbench.control.Phased` (ValueError: what the law refuses)."""
        return law.phased(self.phases, shape, gain=self.controller.gain, max_speed=self.team.max_speed,
                          edges=self.controller.edges)

    def controller_for_run(self) -> control.Phased:
        """The phases as one :class:`~deformbench.control.Phased` controller, never called yet:
        the first call takes the one validation built, so a run builds none of its own; a later
        call (another environment of the same config) builds a new one, so no two runs share
        a controller's state."""
        try:
            return self._built.pop()
        except IndexError:
            return self._phased(laws.get(self.controller.law), self.team.shape.geometry)

    @property
    def N(self) -> int:
        """Number of robots."""
        return self.team.N

    @property
    def dim(self) -> int:
        """Space dimension d of the team: 2, or 3 when the desired points have three coordinates."""
        return self.team.dim

    @property
    def steps(self) -> int:
        """Number of integration steps, duration / dt."""
        return round(self.duration / self.dt)

    @property
    def control_every(self) -> int:
        """Controller period in steps."""
        return round(self.control_dt / self.dt)

    @property
    def record_every(self) -> int:
        """Sampling period in steps."""
        return round(self.record.every / self.dt)

    @property
    def samples(self) -> int:
        """Number of rows of a completed run's timeseries.npz: every record.every, and the final
        state at the duration when record.every does not divide it."""
        return self.steps // self.record_every + 1 + (self.steps % self.record_every > 0)

    @property
    def record_bytes(self) -> int:
        """Bytes of a complete run's recording, allocated when the run starts: timeseries.npz
        and, for physics, the raw buffers its records are derived from."""
        return 8 * self.samples * self._sample_values()


#: Simulator name -> its config model. ``simulator`` picks the model a file is validated with
#: (filled by the simulators' config modules: :mod:`deformbench.config.kinematic`, then
#: :mod:`deformbench.config.physics`).
SIMULATORS: dict[str, type[Config]] = {}


def _check_observable(phase: PhaseBase, shape: Shape, i: int) -> None:
    """Refuse a 3D target rotation about a collinear desired shape's own line (docs/spatial.md,
    "Collinear shapes"): H c_io is then blind to it, so the fit cannot tell it from no turn."""
    if shape.dim != 3 or not isinstance(phase, (RotatePhase, TrackPhase, DecoupledPhase)) or shape.line is None \
            or phase.target is None:
        return
    a, R = shape.line, phase.target
    if np.allclose(R, np.eye(3), atol=1e-9) or not np.allclose(R @ a, a, atol=1e-9):
        return
    key = "rotation" if getattr(phase, "rotation", None) is not None else "axis"
    line = "[" + ", ".join(f"{x:.4g}" for x in a + 0.0) + "]"
    raise fail(f"a rotation about a collinear shape's own axis is unobservable: every desired point lies on "
               f"the line along {line}, and this target turns about that line, so the fit cannot tell it from "
               "no rotation and the team would never reach it; turn about an axis across the line, or give "
               "team.shape a point off the line", "phases", i, key)


def _proper_rotation(rows: list[list[float]]) -> np.ndarray:
    """The (3, 3) rotation a user wrote as three rows, made exactly orthonormal (its polar
    factor), if it is one to 1e-6; else a located error."""
    R = np.array(rows, dtype=float)
    error = float(np.max(np.abs(R @ R.T - np.eye(3))))
    if error > 1e-6 or np.linalg.det(R) <= 0:
        what = "a reflection (det < 0)" if error <= 1e-6 else f"not orthonormal (R R^T - I up to {error:.2g})"
        raise fail(f"rotation is {what}: give the rows of a proper rotation matrix, or the target "
                   "as angle_deg about axis", "rotation")
    return proper_rotation(R)[0]


def _set(model: BaseModel, key: str, value) -> None:
    """Fill a default that depends on other keys, at validation (models are frozen after)."""
    object.__setattr__(model, key, value)


def _multiple(value: float, period: float, what: str, of: str) -> int:
    """value / period when it is a whole number >= 1, else a located error."""
    ratio = value / period
    k = round(ratio)
    if k < 1 or abs(ratio - k) > _PERIOD_RTOL * max(1.0, ratio):
        raise fail(f"{value:g} s is not an integer multiple of {of} = {period:g} s "
                   f"(ratio {ratio:.6g}); use a multiple such as {max(k, 1) * period:g}", *what.split("."))
    return k
