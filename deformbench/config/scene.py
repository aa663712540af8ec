"""Typed, validated descriptions of a physics scene: the object, the grippers and the scene.

The object is the experiment file's own model, :class:`~deformbench.config.objects.ObjectSpec`
(pydantic: its keys, defaults and checks are the ``object`` section's, docs/schema.md); the
grippers, the floor and the scene are frozen dataclasses. Scene building consumes these (it
never parses YAML). Every invalid value raises ValueError (pydantic's ValidationError for the
object) saying what is wrong and how to fix it. Units are SI: metres, kilograms, seconds,
pascals, newtons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deformbench.config import stiffness, topology
from deformbench.config.objects import GRID_KINDS, ObjectSpec, Pixels, Step, check, rule
from deformbench.errors import SpecError
from deformbench.recordings.trajectory import PoseTrajectory
from deformbench.world import Obstacle

__all__ = ["Floor", "GripperSpec", "ObjectSpec", "SceneSpec", "ACTUATIONS", "BASE_MASS", "GRASPS"]

ACTUATIONS = ("mocap", "position", "base", "unicycle")
#: How a gripper holds the object: clamp (its vertex and the next: position and tangent) or pin
#: (its vertex alone: position; the object turns freely about it; planar objects only).
GRASPS = ("clamp", "pin")
#: The mass of an actuated base when team.dynamics.mass is not given, kg (a gripper's default too).
BASE_MASS = 1.0
#: The checks of the scene's step and frame size: the config's own (``dt``, ``render.width``).
_STEP, _PIXELS = rule(Step), rule(Pixels)


def _positive(owner: str, name: str, value, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SpecError((owner, name), f"must be a number, got {value!r}") from None
    ok = v >= 0 if allow_zero else v > 0
    if not (math.isfinite(v) and ok):
        bound = ">= 0" if allow_zero else "> 0"
        raise SpecError((owner, name), f"must be a finite number {bound}, got {value!r}")
    return v


@dataclass(frozen=True)
class GripperSpec:
    """The grippers: how velocity commands become motion.

    Attributes:
        actuation: "mocap" (kinematic: the gripper follows the commanded velocity exactly) or
            "position" (servos on the integrated velocity targets plus velocity feed-forward, so
            the object can push back: in the plane a body on slide x, slide y, hinge z; in 3D a
            free body pulled toward its own mocap target pose by Cartesian servos, see
            :mod:`deformbench.physics.scene`) or "base" (planar actuated bases of team.dynamics:
            slide x, slide y and a hinge, driven by motors with force and torque limits) or
            "unicycle" (a base that rolls along its heading, the gripper on a wrist l ahead).
        kp: position gain of the translational servos, N/m. The rotational servos get kp I / m
            (the same natural frequency).
        damping_ratio: damping ratio of the servos; kv = 2 zeta sqrt(kp m) acts on the velocity
            error (commanded minus actual), so steady motion has no lag.
        force_limit: bound on the servo force of each translational axis, N.
        torque_limit: bound on the servo torque of each rotational axis, N m.
        mass: gripper mass m, kg (position actuation, actuated bases).
        tracking_gain: actuated bases: k_v of the velocity tracking F = m k_v (u - v), 1/s (a
            MuJoCo velocity actuator); None: the bases take accelerations, F = m a (a motor).
        damping: actuated bases: viscous damping b of the slides, N s/m.
        max_accel: actuated bases: the motors' force limit per axis is m max_accel, N (None: none).
        max_torque: actuated bases: the hinge motor's torque limit, N m (None: none).
        offset, heading0, max_turn_rate, max_wheel_speed, wheel_base: unicycle bases: the
            distance l of the gripper ahead of the axle, m; the (N,) initial headings, rad; the
            limits of :func:`deformbench.dynamics.limit_unicycle`.
        grasp: "clamp" (a connect on the held vertex and one on the next along the object:
            position and tangent, the grasp carries a moment) or "pin" (one connect on the held
            vertex: position only, the object turns freely about it and the grasp carries no
            moment; planar objects: rod, ring, sheet). :data:`GRASPS`.
        hold_edge: None, or the side of a sheet or cloth (:data:`~deformbench.config.topology.SIDES`)
            the grippers clamp whole: each its run of n / N consecutive vertices of it
            (:func:`~deformbench.config.topology.clamped`), the grasp vertices their runs' middles.
        body_radius: actuated bases (base, unicycle): the radius of each base's body disc, which
            collides with the obstacles and the other bases (not the object), m (None: SIZE, the
            palm's; :func:`deformbench.physics.scene._base_body`).

    How the grippers turn is the task's (eq. 31: :class:`deformbench.control.orientation.OrientationLaw`),
    given to :meth:`deformbench.physics.MujocoPlant.apply` as turn rates.

    The grasp's connect equalities are the stiffest springs the time step allows
    (:func:`deformbench.config.stiffness.stiffest`), so the grasp holds position and tangent
    at any resolution.
    """

    actuation: str = "mocap"
    kp: float = 2.0e4
    damping_ratio: float = 1.0
    force_limit: float = 200.0
    torque_limit: float = 20.0
    mass: float = 1.0
    tracking_gain: float | None = None
    damping: float = 0.0
    max_accel: float | None = None
    max_torque: float | None = None
    offset: float | None = None
    heading0: tuple[float, ...] | None = None
    max_turn_rate: float | None = None
    max_wheel_speed: float | None = None
    wheel_base: float | None = None
    grasp: str = "clamp"
    hold_edge: str | None = None
    body_radius: float | None = None

    #: Radius of the gripper's inertia disc (the palm in assets/gripper.xml), m.
    SIZE = 0.03

    def __post_init__(self):
        own = "grippers"
        if self.actuation not in ACTUATIONS:
            raise SpecError(("grippers", "actuation"), f"must be one of {', '.join(ACTUATIONS)}, "
                             f"got {self.actuation!r}")
        if self.grasp not in GRASPS:
            raise SpecError((own, "grasp"), f"must be one of {', '.join(GRASPS)}, got {self.grasp!r}")
        if self.hold_edge is not None and self.hold_edge not in topology.SIDES:
            raise SpecError((own, "hold_edge"), f"must be one of {', '.join(topology.SIDES)} or None, got "
                            f"{self.hold_edge!r}")
        if self.hold_edge is not None and self.pinned:
            raise SpecError((own, "hold_edge"), "a pin holds one vertex, an edge is clamped whole: remove "
                            "grippers.grasp: pin or grippers.hold_edge")
        for name in ("kp", "damping_ratio", "force_limit", "torque_limit", "mass"):
            _positive(own, name, getattr(self, name))
        _positive(own, "damping", self.damping, allow_zero=True)
        if self.actuation == "unicycle" and (self.offset is None or self.heading0 is None):
            raise SpecError((own, "offset"), "a unicycle base needs its offset and initial headings")
        for name in ("tracking_gain", "max_accel", "max_torque", "offset", "max_turn_rate", "max_wheel_speed",
                     "wheel_base", "body_radius"):
            if getattr(self, name) is not None:
                _positive(own, name, getattr(self, name))

    @property
    def pinned(self) -> bool:
        """Whether each gripper pins its vertex (``grasp: pin``) instead of clamping an edge."""
        return self.grasp == "pin"

    @property
    def inertia(self) -> float:
        """Moment of inertia about the vertical axis, m r^2 / 2 with r = SIZE, kg m^2 (the same
        about every axis in 3D: the gripper's inertia is isotropic)."""
        return 0.5 * self.mass * self.SIZE**2


@dataclass(frozen=True)
class Floor:
    """A ground plane at z = 0 under the object, with gravity along -z.

    Attributes:
        friction: sliding friction coefficient (>= 0) of the object on the floor.
        gravity: gravitational acceleration, m/s^2 (> 0).
    """

    friction: float = 0.5
    gravity: float = 9.81

    def __post_init__(self):
        _positive("floor", "friction", self.friction, allow_zero=True)
        _positive("floor", "gravity", self.gravity)


@dataclass(frozen=True, eq=False)
class SceneSpec:
    """A whole physics scene: one object held by N grippers.

    Attributes:
        object: the :class:`~deformbench.config.objects.ObjectSpec` (the ``object`` section).
        robots: N, the number of grippers (>= 1; eq. 31 needs 2); must equal len(object.grasp) when given.
        grippers: the :class:`GripperSpec` shared by all grippers.
        dt: the physics step, s (at most :data:`~deformbench.config.objects.MAX_DT`).
        gravity: (3,) gravitational acceleration, m/s^2; zero by default (a top-down planar
            workspace). With a floor, gravity is (0, 0, -floor.gravity) and this must stay zero.
            A 3D object (cloth, cable) without a floor can hang in any gravity given here.
        floor: optional :class:`Floor` (enables object-floor contact, locks the rod's twist).
        width, height: the largest off-screen frame, pixels (16 to 4096, as ``render``).
        view: half the side of the square the top camera frames, m (None: fit the object).
        ghosts: add ghost markers for the desired shape.
        in_plane: hold a planar scene's vertices in the plane (flexcomp ``dof="2d"``); False
            gives them their vertical slide too (``dof="full"``, as in 3D). Zero gravity keeps
            such a rod in the plane unless contact pushes it out; MuJoCo's preconditioner of
            the flex stiffness solve converges where it fails under ``dof="2d"`` on fine, thin
            rods (docs/physics.md, "MuJoCo's warnings").
        trajectory: a :class:`~deformbench.recordings.trajectory.PoseTrajectory` of N poses whose
            poses the grippers take at every step instead of following velocity commands (3D
            mocap grippers only; ``team.trajectory``), or None.
        obstacles: the world's :class:`~deformbench.world.Obstacle` s (``world.obstacles``, a
            planar object's): upright columns that the object and the jaw pads collide with,
            static ones geoms of the world, moving ones mocap bodies moved at every step.
    """

    object: ObjectSpec = field(default_factory=ObjectSpec)
    robots: int = 4
    grippers: GripperSpec = field(default_factory=GripperSpec)
    dt: float = 0.002
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    floor: Floor | None = None
    width: int = 640
    height: int = 480
    view: float | None = None
    ghosts: bool = True
    in_plane: bool = True
    trajectory: PoseTrajectory | None = None
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self):
        if not isinstance(self.object, ObjectSpec):
            raise SpecError(("scene", "object"), f"must be an ObjectSpec, got {type(self.object).__name__}")
        if not isinstance(self.grippers, GripperSpec):
            raise SpecError(("scene", "grippers"), f"must be a GripperSpec, got {type(self.grippers).__name__}")
        if not all(isinstance(o, Obstacle) for o in self.obstacles):
            raise SpecError(("scene", "obstacles"), "must be deformbench.world.Obstacle s")
        if self.obstacles and self.object.spatial:
            raise SpecError(("world", "obstacles"), f"obstacles stand around a planar object; a "
                                                    f"{self.object.kind} has none yet")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        self._check_hold_edge()
        if self.grippers.pinned and self.object.spatial:
            raise SpecError(("grippers", "grasp"), f"a pin holds a planar object (rod, ring, sheet); a "
                            f"{self.object.kind}'s grippers clamp it (its edge or local frame): use grasp: clamp")
        if self.floor is not None and not isinstance(self.floor, Floor):
            raise SpecError(("scene", "floor"), f"must be a Floor or None, got {type(self.floor).__name__}")
        if not isinstance(self.robots, (int, np.integer)) or self.robots < 1:
            raise SpecError(("scene", "robots"), f"must be an integer >= 1, got {self.robots!r}")
        if self.object.grasp is not None and len(self.object.grasp) != self.robots:
            raise SpecError(("object", "grasp"), f"{len(self.object.grasp)} grasp vertices for a team of "
                                                 f"{self.robots} robots: give one per robot")
        check(_STEP, self.dt, "scene.dt")
        g = np.array(self.gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise SpecError(("scene", "gravity"), f"must be three finite numbers, got {self.gravity!r}")
        if self.floor is not None and np.any(g != 0):
            raise SpecError(("scene", "gravity"), "must stay zero with a floor: the floor sets gravity "
                             "(0, 0, -floor.gravity)")
        object.__setattr__(self, "gravity", tuple(float(x) for x in g))
        problem = self.object.spacing_problem(self.contact_margin)
        if problem is not None:
            raise SpecError(("object", "radius"), problem)
        edge, obj = self.edge_spring, self.object
        if edge is not None and edge.clamped and not obj.clamp:
            largest = stiffness.largest_step(edge.requested, 1.0 / obj.vertex_mass)
            raise SpecError(("scene", "dt"),
                f"{self.dt:g} s is too coarse to hold the edges' stiffness E A / l0 = "
                f"{edge.requested:.4g} N/m (vertex mass {obj.vertex_mass:.3g} kg): use dt <= "
                f"{largest:.3g} s, a heavier object or a lower young, or allow clamping "
                "(object.clamp: true)")
        self._check_trajectory()
        for name in ("width", "height"):
            check(_PIXELS, getattr(self, name), f"scene.{name}")
        if self.view is not None:
            _positive("scene", "view", self.view)

    def _check_hold_edge(self) -> None:
        """A held edge is a side of a sheet or cloth, and sets the grasp vertices itself."""
        edge, obj = self.grippers.hold_edge, self.object
        if edge is None:
            return
        if obj.kind not in GRID_KINDS:
            raise SpecError(("grippers", "hold_edge"), f"a {obj.kind} has no sides: hold_edge is for a sheet or a "
                            "cloth (remove it, or choose the vertices with object.grasp)")
        if obj.grasp is not None:
            raise SpecError(("object", "grasp"), f"grippers.hold_edge: {edge} places the grasps along that side: "
                            "remove object.grasp")
        topology.default_grasp(obj, self.robots, edge)  # its vertices split evenly among the grippers

    def _check_trajectory(self) -> None:
        """A pose trajectory drives N mocap grippers of a 3D object."""
        track = self.trajectory
        if track is None:
            return
        if not isinstance(track, PoseTrajectory):
            raise SpecError(("scene", "trajectory"), f"must be a PoseTrajectory or None, got {type(track).__name__}")
        if not self.object.spatial or self.grippers.actuation != "mocap":
            raise SpecError(("team", "trajectory"), "poses drive the mocap grippers of a 3D object (cable, cloth): "
                            "use grippers.actuation: mocap and a 3D object, or remove team.trajectory")
        if track.N != self.robots:
            raise SpecError(("team", "trajectory"), f"{track.source}: it holds poses of {track.N} grippers, the "
                            f"team has {self.robots}: give one position column per robot, in team order")

    @property
    def edge_spring(self) -> stiffness.Spring | None:
        """The rod's, ring's or cable's edge rows as a spring (None for sheet and cloth, whose
        stretching is the flex elasticity): E A / l0 ("material", clamped to the stiffest the step allows)
        or the stiffest ("inextensible"). An edge row's inverse weight (MuJoCo's diagApprox,
        ``flexedge_invweight0``) is the inverse vertex mass."""
        obj = self.object
        if obj.kind in GRID_KINDS:
            return None
        inv_vertex = 1.0 / obj.vertex_mass
        if obj.stretch == "inextensible":
            return stiffness.stiffest(inv_vertex, self.dt)
        return stiffness.spring(obj.young * obj.area / obj.spacing, inv_vertex, self.dt)

    @property
    def grasp_spring(self) -> stiffness.Spring:
        """A grasp connect as the stiffest spring the step allows. Its inverse weight is the
        vertex's plus the gripper's translational ``body_invweight0``: 0 for a mocap gripper,
        2 / (3 m) for one on two slides and a hinge (MuJoCo averages over the three axes), 1 / m
        for a free one (3D)."""
        g = self.grippers
        if g.actuation == "mocap":
            inv_gripper = 0.0
        else:
            inv_gripper = (1.0 if self.object.spatial else 2.0 / 3.0) / g.mass
        return stiffness.stiffest(1.0 / self.object.vertex_mass + inv_gripper, self.dt)

    @property
    def contact_margin(self) -> float:
        """The flex's contact margin (and gap), m: one radius for a 3D object that collides
        with anything (its contacts are found a radius early, active only at touch), else 0."""
        obj = self.object
        return obj.radius if obj.spatial and (obj.contact or self.floor is not None) else 0.0

    @property
    def axial_stiffness(self) -> float | None:
        """The edges' effective axial stiffness E A, N (rod, ring, cable; None for sheet, cloth)."""
        edge = self.edge_spring
        return None if edge is None else edge.stiffness * self.object.spacing

    @property
    def planar(self) -> bool:
        """Whether the object's vertices move in the plane only (flexcomp ``dof="2d"``): no
        floor and no vertical gravity, a planar object, and :attr:`in_plane`."""
        return self.in_plane and not self.object.spatial and self.floor is None and self.gravity[2] == 0.0

    @property
    def effective_gravity(self) -> tuple[float, float, float]:
        """The gravity vector the model uses, m/s^2."""
        if self.floor is not None:
            return (0.0, 0.0, -self.floor.gravity)
        return self.gravity
