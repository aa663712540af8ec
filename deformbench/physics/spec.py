"""Typed, validated descriptions of a physics scene: the object, the grippers and the scene.

These frozen dataclasses are what scene building consumes; a config layer maps its keys onto
them (scene building never parses YAML). Every invalid value raises ValueError saying what is
wrong and how to fix it. Units are SI: metres, kilograms, seconds, pascals, newtons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deformbench.errors import SpecError
from deformbench.physics import stiffness

__all__ = ["Floor", "GripperSpec", "ObjectSpec", "SceneSpec", "KINDS", "ACTUATIONS", "GRIDS", "SPATIAL",
           "STRETCH"]

KINDS = ("rod", "ring", "sheet", "cloth", "cable")
#: The 3D objects: they hang and drape under gravity, held by grippers that move and turn in 3D.
SPATIAL = ("cloth", "cable")
#: The objects made of vertices on a square grid (vertices per side).
GRIDS = ("sheet", "cloth")
ACTUATIONS = ("mocap", "position")
#: How rod and ring edges resist stretching: E A / l0 from the material, or the stiffest the
#: time step allows (see :mod:`deformbench.physics.stiffness`).
STRETCH = ("material", "inextensible")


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


@dataclass(frozen=True, eq=False)
class ObjectSpec:
    """The deformable object: a 1D rod, a closed ring or a 2D sheet in the plane (MuJoCo
    flexcomp), or, in 3D, a cloth or a cable.

    Attributes:
        kind: "rod" (open elastic rod), "ring" (closed elastic loop) or "sheet" (square
            elastic sheet, in-plane stretching), planar; "cloth" (square 2D flex in 3D that
            stretches and bends) or "cable" (open 1D flex in 3D), spatial (:data:`SPATIAL`).
        size: the rod's or cable's length, the ring's radius or the sheet's or cloth's side, m.
        vertices: vertex count (rod, ring, cable), or vertices per side (sheet, cloth:
            vertices**2 in all).
        radius: tube radius of rod, ring and cable, half the thickness of sheet and cloth, m.
            The vertex spacing must exceed 2 * radius (plus the contact margin, one radius,
            for a colliding 3D object: :attr:`SceneSpec.contact_margin`).
        young: Young's modulus E, Pa (bending and stretching of rod, ring and cable, stretching
            of the sheet, stretching and bending of the cloth).
        poisson: Poisson's ratio in [0, 0.5).
        damping: Rayleigh damping of the elasticity, s (>= 0).
        mass: total mass, kg, spread evenly over the vertices.
        grasp: the vertex each robot holds, one per robot in chain order (None: spread along the
            object; see :func:`deformbench.physics.topology.default_grasp`).
        start: optional (V, 2) or (V, 3) vertex positions of the start shape (rod, ring and
            cable edges must keep their rest length within 2 %); None starts straight (rod,
            cable), circular (ring) or flat (sheet, cloth), centred at the origin.
        height: height of the rest shape above its resting height, m (>= 0): the object's rest
            plane is z = radius + height (0: lying on the floor).
        stretch: "material" (rod, ring and cable edges are springs of axial stiffness E A / l0,
            A = pi r^2, clamped to the stiffest the time step allows) or "inextensible" (that
            stiffest spring); the sheet's and cloth's stretching always comes from E.
        contact: whether the object collides with itself and with the grippers' jaws (it
            always collides with a floor). False reproduces the contact-free object of
            deformbench 0.1.
        clamp: with ``stretch="material"``, whether a stiffness the time step cannot hold is
            clamped to the stiffest it allows (True) or refused (False: :class:`SceneSpec`
            raises ValueError naming the step that would hold it).
    """

    kind: str = "rod"
    size: float = 1.0
    vertices: int = 41
    radius: float = 0.01
    young: float = 1.0e7
    poisson: float = 0.3
    damping: float = 0.01
    mass: float = 0.1
    grasp: tuple[int, ...] | None = None
    start: np.ndarray | None = field(default=None, repr=False)
    height: float = 0.0
    stretch: str = "material"
    contact: bool = True
    clamp: bool = True

    def __post_init__(self):
        own = "object"
        if self.kind not in KINDS:
            raise SpecError(("object", "kind"), f"must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.stretch not in STRETCH:
            raise SpecError(("object", "stretch"), f"must be one of {', '.join(STRETCH)}, got {self.stretch!r}")
        for name in ("contact", "clamp"):
            if not isinstance(getattr(self, name), bool):
                raise SpecError(("object", name), f"must be true or false, got {getattr(self, name)!r}")
        _positive(own, "size", self.size)
        _positive(own, "radius", self.radius)
        _positive(own, "young", self.young)
        _positive(own, "damping", self.damping, allow_zero=True)
        _positive(own, "mass", self.mass)
        _positive(own, "height", self.height, allow_zero=True)
        if not (isinstance(self.poisson, (int, float)) and 0.0 <= self.poisson < 0.5):
            raise SpecError(("object", "poisson"), f"must be in [0, 0.5), got {self.poisson!r}")
        least = 6 if self.kind == "ring" else 3
        if not isinstance(self.vertices, (int, np.integer)) or self.vertices < least:
            per = " per side" if self.kind in GRIDS else ""
            raise SpecError(("object", "vertices"), f"({self.kind}) must be an integer >= {least}{per}, "
                             f"got {self.vertices!r}")
        self.check_spacing(0.0)
        if self.grasp is not None:
            g = tuple(self.grasp)
            if not all(isinstance(v, (int, np.integer)) and 0 <= v < self.vertex_count for v in g):
                raise SpecError(("object", "grasp"), f"must list vertex indices in 0..{self.vertex_count - 1}, "
                                 f"got {self.grasp!r}")
            if len(set(g)) != len(g):
                raise SpecError(("object", "grasp"), f"holds a vertex twice: {self.grasp!r}; one vertex per robot")
            object.__setattr__(self, "grasp", tuple(int(v) for v in g))
        if self.start is not None:
            object.__setattr__(self, "start", self._checked_start(self.start))

    @property
    def spatial(self) -> bool:
        """Whether this is a 3D object (cloth, cable): grippers move and turn in 3D."""
        return self.kind in SPATIAL

    @property
    def vertex_count(self) -> int:
        """V, the number of flex vertices."""
        return self.vertices**2 if self.kind in GRIDS else self.vertices

    @property
    def vertex_mass(self) -> float:
        """Mass of one vertex, kg (the total spread evenly)."""
        return self.mass / self.vertex_count

    @property
    def area(self) -> float:
        """Cross-section area A = pi r^2 of rod and ring, m^2."""
        return math.pi * self.radius**2

    @property
    def spacing(self) -> float:
        """Rest distance between neighbouring vertices (the grid step of sheet and cloth), m."""
        if self.kind == "ring":
            return 2.0 * self.size * math.sin(math.pi / self.vertices)
        return self.size / (self.vertices - 1)

    def most_vertices(self, spacing: float) -> int:
        """The most vertices (per side for sheet and cloth) whose spacing still exceeds
        ``spacing`` m at this size (0 if none does)."""
        if self.kind == "ring":  # chord 2 size sin(pi / V) > spacing
            x = spacing / (2.0 * self.size)
            return 0 if x >= 1.0 else math.ceil(math.pi / math.asin(x)) - 1
        return math.ceil(self.size / spacing)  # size / (V - 1) > spacing

    def check_spacing(self, margin: float) -> None:
        """MuJoCo's rule for a flexcomp (its compiler's "Spacing must be larger than geometry
        size"): the vertex spacing must reach 2 * radius + margin, the flex's contact margin, m
        (0, or one radius: :attr:`SceneSpec.contact_margin`; the radius that fits scales it
        with the radius). ValueError (naming the radius and vertices that would do) unless the
        spacing exceeds it (equality too)."""
        need = 2.0 * self.radius + margin
        if self.spacing > need:
            return
        rule = "2 * radius" + (f" + the contact margin {margin:.4g} m" if margin else "")
        per = " per side" if self.kind in GRIDS else ""
        most = self.most_vertices(need)
        fewer = (f", at most {most} object.vertices{per}" if most >= (6 if self.kind == "ring" else 3)
                 else "")
        raise SpecError(("object", "radius"),
            f"{self.radius:.4g} m is too thick for the vertex spacing {self.spacing:.4g} m of "
            f"{self.vertices} vertices{per}: the spacing must exceed {rule} = {need:.4g} m (MuJoCo's "
            f"flexcomp rule): use object.radius < {self.radius * self.spacing / need:.4g} m{fewer} or a "
            "longer object")

    def _checked_start(self, start) -> np.ndarray:
        try:
            a = np.array(start, dtype=float)
        except (TypeError, ValueError):
            raise SpecError(("object", "start"), "must be a (V, 2) or (V, 3) array of vertex positions") from None
        V = self.vertex_count
        if a.ndim != 2 or a.shape[0] != V or a.shape[1] not in (2, 3):
            raise SpecError(("object", "start"), f"must have shape ({V}, 2) or ({V}, 3) (one row per vertex), "
                             f"got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise SpecError(("object", "start"), "must be finite")
        if a.shape[1] == 2:
            a = np.column_stack([a, np.full(V, self.radius + self.height)])
        if self.kind not in GRIDS:
            loop = np.vstack([a, a[:1]]) if self.kind == "ring" else a
            stretch = np.linalg.norm(np.diff(loop, axis=0), axis=1) / self.spacing - 1.0
            worst = int(np.argmax(np.abs(stretch)))
            if abs(stretch[worst]) > 0.02:
                raise SpecError(("object", "start"),
                    f"edge {worst} has length {(1 + stretch[worst]) * self.spacing:.4g} m, "
                    f"the rest length is {self.spacing:.4g} m; resample the start shape at equal "
                    "arc-length spacing (the edges are inextensible)"
                )
        a.flags.writeable = False
        return a


@dataclass(frozen=True)
class GripperSpec:
    """The grippers: how velocity commands become motion.

    Attributes:
        actuation: "mocap" (kinematic: the gripper follows the commanded velocity exactly) or
            "position" (servos on the integrated velocity targets plus velocity feed-forward, so
            the object can push back: in the plane a body on slide x, slide y, hinge z; in 3D a
            free body pulled toward its own mocap target pose by Cartesian servos, see
            :mod:`deformbench.physics.scene`).
        kp: position gain of the translational servos, N/m. The rotational servos get kp I / m
            (the same natural frequency).
        damping_ratio: damping ratio of the servos; kv = 2 zeta sqrt(kp m) acts on the velocity
            error (commanded minus actual), so steady motion has no lag.
        force_limit: bound on the servo force of each translational axis, N.
        torque_limit: bound on the servo torque of each rotational axis, N m.
        mass: gripper mass m, kg (position actuation).

    How the grippers turn is the task's (eq. 31: :class:`deformbench.control.orientation.OrientationLaw`),
    given to :meth:`deformbench.physics.MujocoPlant.apply` as turn rates.

    The grasp's connect equalities are the stiffest springs the time step allows
    (:func:`deformbench.physics.stiffness.stiffest`), so the grasp holds position and tangent
    at any resolution.
    """

    actuation: str = "mocap"
    kp: float = 2.0e4
    damping_ratio: float = 1.0
    force_limit: float = 200.0
    torque_limit: float = 20.0
    mass: float = 1.0

    #: Radius of the gripper's inertia disc (the palm in assets/gripper.xml), m.
    SIZE = 0.03

    def __post_init__(self):
        own = "grippers"
        if self.actuation not in ACTUATIONS:
            raise SpecError(("grippers", "actuation"), f"must be one of {', '.join(ACTUATIONS)}, "
                             f"got {self.actuation!r}")
        for name in ("kp", "damping_ratio", "force_limit", "torque_limit", "mass"):
            _positive(own, name, getattr(self, name))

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
        object: the :class:`ObjectSpec`.
        robots: N, the number of grippers (>= 1; eq. 31 needs 2); must equal len(object.grasp) when given.
        grippers: the :class:`GripperSpec` shared by all grippers.
        dt: the physics step, s.
        gravity: (3,) gravitational acceleration, m/s^2; zero by default (a top-down planar
            workspace). With a floor, gravity is (0, 0, -floor.gravity) and this must stay zero.
            A 3D object (cloth, cable) without a floor can hang in any gravity given here.
        floor: optional :class:`Floor` (enables object-floor contact, locks the rod's twist).
        width, height: the largest off-screen frame, pixels.
        view: half the side of the square the top camera frames, m (None: fit the object).
        ghosts: add ghost markers for the desired shape.
        in_plane: hold a planar scene's vertices in the plane (flexcomp ``dof="2d"``); False
            gives them their vertical slide too (``dof="full"``, as in 3D). Zero gravity keeps
            such a rod in the plane unless contact pushes it out; MuJoCo's preconditioner of
            the flex stiffness solve converges where it fails under ``dof="2d"`` on fine, thin
            rods (docs/physics.md, "MuJoCo's warnings").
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

    def __post_init__(self):
        if not isinstance(self.object, ObjectSpec):
            raise SpecError(("scene", "object"), f"must be an ObjectSpec, got {type(self.object).__name__}")
        if not isinstance(self.grippers, GripperSpec):
            raise SpecError(("scene", "grippers"), f"must be a GripperSpec, got {type(self.grippers).__name__}")
        if self.floor is not None and not isinstance(self.floor, Floor):
            raise SpecError(("scene", "floor"), f"must be a Floor or None, got {type(self.floor).__name__}")
        if not isinstance(self.robots, (int, np.integer)) or self.robots < 1:
            raise SpecError(("scene", "robots"), f"must be an integer >= 1, got {self.robots!r}")
        if self.object.grasp is not None and len(self.object.grasp) != self.robots:
            raise SpecError(("object", "grasp"), f"lists {len(self.object.grasp)} vertices for "
                             f"{self.robots} robots: give one grasp vertex per robot")
        _positive("scene", "dt", self.dt)
        if self.dt > 0.01:
            raise SpecError(("scene", "dt"), f"{self.dt} s is too coarse for the flex; use <= 0.01 s")
        g = np.array(self.gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise SpecError(("scene", "gravity"), f"must be three finite numbers, got {self.gravity!r}")
        if self.floor is not None and np.any(g != 0):
            raise SpecError(("scene", "gravity"), "must stay zero with a floor: the floor sets gravity "
                             "(0, 0, -floor.gravity)")
        object.__setattr__(self, "gravity", tuple(float(x) for x in g))
        self.object.check_spacing(self.contact_margin)
        edge, obj = self.edge_spring, self.object
        if edge is not None and edge.clamped and not obj.clamp:
            largest = stiffness.largest_step(edge.requested, 1.0 / obj.vertex_mass)
            raise SpecError(("scene", "dt"),
                f"{self.dt:g} s is too coarse to hold the edges' stiffness E A / l0 = "
                f"{edge.requested:.4g} N/m (vertex mass {obj.vertex_mass:.3g} kg): use dt <= "
                f"{largest:.3g} s, a heavier object or a lower young, or allow clamping "
                "(object.clamp: true)")
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or not 16 <= v <= 4096:
                raise SpecError(("scene", name), f"must be an integer number of pixels in 16..4096, got {v!r}")
        if self.view is not None:
            _positive("scene", "view", self.view)

    @property
    def edge_spring(self) -> stiffness.Spring | None:
        """The rod's, ring's or cable's edge rows as a spring (None for sheet and cloth, whose
        stretching is the flex elasticity): E A / l0 ("material", clamped to the stiffest the step allows)
        or the stiffest ("inextensible"). An edge row's inverse weight (MuJoCo's diagApprox,
        ``flexedge_invweight0``) is the inverse vertex mass."""
        obj = self.object
        if obj.kind in GRIDS:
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
