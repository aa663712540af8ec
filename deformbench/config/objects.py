"""The one object spec: the deformable object of a MuJoCo experiment (``object:``), one
pydantic model for every kind (rod, ring, sheet in the plane; cloth, cable in 3D) with one
defaults table, used by the config (:class:`~deformbench.config.physics.MujocoConfig`), the scene
spec and builder (:mod:`deformbench.config.scene`, :mod:`deformbench.physics`) and the docs
(``deformbench schema``). Pure Python: loading it never imports MuJoCo.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from deformbench.config.models import Point, Section, Size, _between, fail
from deformbench.errors import SpecError

__all__ = ["DEFAULT_HEIGHT", "FEWEST_VERTICES", "GRID_KINDS", "KINDS", "MAX_DT", "MAX_SHEET_SIDE", "MAX_VERTICES",
           "MIN_VERTEX_MASS", "SPATIAL_KINDS", "STRETCH", "ObjectSpec", "Pixels", "StartSection", "Step", "arc",
           "check", "rule"]

#: Most vertices per side of a sheet. Building the scene (compile and first forward pass) took
#: 0.1, 0.5, 1.8 and 13 s at 40, 60, 80 and 120 per side (this machine), growing as the fifth
#: power of the side: an hour and a half at 400; at 160 MuJoCo's default arena overflows.
MAX_SHEET_SIDE = 80
#: Most vertices of a rod, ring or cable.
MAX_VERTICES = 400
#: Lightest object vertex, kg. MuJoCo gives each flexcomp vertex the rotational inertia m / 60000
#: kg m^2 (its inertiabox) and refuses a body whose inertia is below mjMINVAL = 1e-15: below
#: 6e-11 kg a vertex the model does not compile.
MIN_VERTEX_MASS = 1e-10
#: A 3D object's default height of its rest shape above the floor, m: the cloth lies on it,
#: the cable starts straight at this height.
DEFAULT_HEIGHT = {"cloth": 0.0, "cable": 0.3}
#: The object kinds: rod, ring and sheet in the plane, cloth and cable in 3D.
KINDS = ("rod", "ring", "sheet", "cloth", "cable")
#: The 3D objects: they hang and drape under gravity, held by grippers that move and turn in 3D
#: (a team whose desired points have 3 coordinates).
SPATIAL_KINDS = ("cloth", "cable")
#: The objects made of vertices on a square grid (``vertices`` per side).
GRID_KINDS = ("sheet", "cloth")
#: How rod, ring and cable edges resist stretching: E A / l0 from the material, or the stiffest
#: the time step allows (:mod:`deformbench.physics.stiffness`).
STRETCH = ("material", "inextensible")
#: Fewest vertices of a kind (a ring of fewer is no loop MuJoCo's circle flexcomp builds well).
FEWEST_VERTICES = {"ring": 6}
#: The coarsest physics step, s: coarser steps lose the flex.
MAX_DT = 0.01
#: The physics step, s (``dt`` of a MuJoCo experiment, ``SceneSpec.dt``).
Step = _between(0.0, MAX_DT, lo_open=True)
#: An off-screen frame's width or height, pixels (``render``, ``SceneSpec``).
Pixels = Annotated[int, Field(ge=16, le=4096)]


class StartSection(Section):
    """The object's start shape: exactly one of ``arc_deg`` (rod) or ``points``."""

    arc_deg: Annotated[_between(-350.0, 350.0) | None, Field(
        description="rod (cable) bent into a circular arc whose tangent turns by this angle, "
                    "degrees, from first to last vertex: in the plane counter-clockwise (positive: "
                    "a U sagging towards -y); the cable's arc lies in the vertical x-z plane "
                    "(positive: a U sagging towards -z) at object.height; the chord lies along x, "
                    "centred at 0")] = None
    points: Annotated[list[Point] | None, Field(min_length=3, max_length=10_000, description=(
        "every vertex [x, y] or [x, y, z], m, in vertex order (rod, ring and cable edges must "
        "keep their rest length within 2 %)"))] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.arc_deg is None) == (self.points is None):
            raise fail("give exactly one of 'arc_deg' or 'points'")
        return self


class ObjectSpec(Section):
    """The deformable object the grippers hold (a MuJoCo flexcomp); the physics layer builds
    this same model (deformbench.physics.SceneSpec), at rest in the plane z = radius + height."""

    kind: Annotated[Literal[KINDS], Field(
        description="in the plane (a team with 2D desired points): rod (open elastic rod), ring "
                    "(closed elastic loop) or sheet (square membrane); in 3D (3D desired points, "
                    "gravity on): cloth (square sheet that stretches and bends, lying on the "
                    "floor at the start) or cable (open elastic rod)")] = "rod"
    length: Annotated[Size, Field(description=(
        "rest length, m: the rod's or cable's length, the ring's circumference, the sheet's or "
        "cloth's side"))] = 1.0
    vertices: Annotated[int, Field(ge=3, le=MAX_VERTICES, description=(
        f"vertex count (rod, ring: at least {FEWEST_VERTICES['ring']}, cable), or vertices per side "
        f"(sheet, cloth, at most {MAX_SHEET_SIDE})"))] = 40
    radius: Annotated[Size, Field(description="tube radius (half the sheet's or cloth's thickness), m")] = 0.005
    height: Annotated[_between(0.0, 100.0) | None, Field(description=(
        "height of the rest shape above the floor, m (null: 0 in the plane and for the cloth, "
        "which lies on the floor; 0.3 for the cable)"))] = None
    young: Annotated[_between(0.0, 1e12, lo_open=True), Field(
        description="Young's modulus, Pa: bending of rod, ring and cable, stretching of the "
                    "sheet, stretching and bending of the cloth")] = 1.0e6
    poisson: Annotated[_between(0.0, 0.5, hi_open=True), Field(description="Poisson's ratio")] = 0.3
    damping: Annotated[_between(0.0, 1e3), Field(description="elastic damping, s")] = 0.01
    mass: Annotated[_between(0.0, 1e4, lo_open=True), Field(
        description=f"total mass, kg: at least {MIN_VERTEX_MASS:g} kg a vertex")] = 0.1
    grasp: Annotated[list[Annotated[int, Field(ge=0)]] | None, Field(description=(
        "vertex each robot holds, in chain order (null: spread evenly; the sheet's corners for 4)"))] = None
    start: Annotated[StartSection | None, Field(description=(
        "start shape (null: straight rod, circular ring, flat sheet, centred at 0)"))] = None
    stretch: Annotated[Literal[STRETCH], Field(description=(
        "rod, ring and cable edges: material (axial stiffness E A / l0, A = pi r^2, clamped to the "
        "stiffest the time step allows) or inextensible (that stiffest spring)"))] = "material"
    clamp: Annotated[bool, Field(description=(
        "stretch: material only: clamp a stiffness the time step cannot hold to the stiffest "
        "it allows (noted in run.log and summary.json), or refuse the file (false)"))] = True
    contact: Annotated[bool, Field(description=(
        "the object collides with itself and with the grippers' jaw pads (false: the "
        "contact-free object of deformbench 0.1)"))] = True

    @property
    def spatial(self) -> bool:
        """Whether this is a 3D object (cloth, cable): grippers move and turn in 3D."""
        return self.kind in SPATIAL_KINDS

    @property
    def vertex_count(self) -> int:
        """V, the number of vertices (a sheet's or cloth's side squared)."""
        return self.vertices**2 if self.kind in GRID_KINDS else self.vertices

    @property
    def vertex_mass(self) -> float:
        """Mass of one vertex, kg (the total spread evenly)."""
        return self.mass / self.vertex_count

    @property
    def rest_height(self) -> float:
        """The rest shape's height above the floor, m (``height``, or its default)."""
        return self.height if self.height is not None else DEFAULT_HEIGHT.get(self.kind, 0.0)

    @property
    def ring_radius(self) -> float:
        """The ring's radius R, m: of the V-gon whose chords (the vertex spacing) are length / V."""
        return self.length / (2.0 * self.vertices * math.sin(math.pi / self.vertices))

    @property
    def area(self) -> float:
        """Cross-section area A = pi r^2 of rod, ring and cable, m^2."""
        return math.pi * self.radius**2

    @property
    def spacing(self) -> float:
        """Rest distance between neighbouring vertices (the grid step of sheet and cloth), m."""
        if self.kind == "ring":
            return 2.0 * self.ring_radius * math.sin(math.pi / self.vertices)
        return self.length / (self.vertices - 1)

    def most_vertices(self, spacing: float) -> int:
        """The most vertices (per side for sheet and cloth) whose spacing still exceeds
        ``spacing`` m at this length (0 if none does)."""
        if self.kind == "ring":  # chord 2 R sin(pi / V) > spacing
            x = spacing / (2.0 * self.ring_radius)
            return 0 if x >= 1.0 else math.ceil(math.pi / math.asin(x)) - 1
        return math.ceil(self.length / spacing)  # length / (V - 1) > spacing

    def spacing_problem(self, margin: float) -> str | None:
        """What breaks MuJoCo's rule for a flexcomp (its compiler's "Spacing must be larger
        than geometry size"), said to ``object.radius``, or None: the vertex spacing must
        exceed 2 * radius + margin, the flex's contact margin, m (0, or one radius:
        :attr:`deformbench.physics.SceneSpec.contact_margin`; the radius that fits scales it
        with the radius). The message names the radius and vertices that would do."""
        need = 2.0 * self.radius + margin
        if self.spacing > need:
            return None
        rule = "2 * radius" + (f" + the contact margin {margin:.4g} m" if margin else "")
        per = " per side" if self.kind in GRID_KINDS else ""
        most = self.most_vertices(need)
        fewer = f", at most {most} object.vertices{per}" if most >= self._fewest else ""
        return (f"{self.radius:.4g} m is too thick for the vertex spacing {self.spacing:.4g} m of "
                f"{self.vertices} vertices{per}: the spacing must exceed {rule} = {need:.4g} m (MuJoCo's "
                f"flexcomp rule): use object.radius < {self.radius * self.spacing / need:.4g} m{fewer} or "
                "a longer object")

    def start_vertices(self) -> np.ndarray | None:
        """(V, 3) read-only vertex positions of the start shape, m, or None (start at rest):
        2D points at z = radius + :attr:`rest_height`; a rod's arc in that plane, a cable's in
        the vertical x-z plane raised by it."""
        s, z = self.start, self.radius + self.rest_height
        if s is None:
            return None
        if s.arc_deg is None:
            out = np.array([[*p, z] if len(p) == 2 else p for p in s.points], dtype=float)
        else:
            xy = arc(self.length, self.vertices, math.radians(s.arc_deg))
            if self.kind == "cable":  # the arc's plane is x-z
                out = np.column_stack([xy[:, 0], np.zeros(len(xy)), z + xy[:, 1]])
            else:
                out = np.column_stack([xy, np.full(len(xy), z)])
        out.flags.writeable = False
        return out

    @property
    def _fewest(self) -> int:
        """The fewest vertices of this kind (per side for sheet and cloth)."""
        return FEWEST_VERTICES.get(self.kind, 3)

    @model_validator(mode="after")
    def _buildable(self):
        """Refuse an object MuJoCo cannot build, or builds only in hours."""
        self._check_vertices()
        each = self.vertex_mass
        if each < MIN_VERTEX_MASS:
            raise fail(f"{self.mass:g} kg over {self.vertex_count} vertices is {each:.3g} kg a vertex, "
                       f"lighter than the {MIN_VERTEX_MASS:g} kg MuJoCo can simulate: use object.mass "
                       f">= {MIN_VERTEX_MASS * self.vertex_count:.3g} kg or fewer vertices", "mass")
        problem = self.spacing_problem(0.0)
        if problem is not None:
            raise fail(problem, "radius")
        self._check_grasp()
        self._check_start()
        return self

    def _check_vertices(self) -> None:
        """At least the kind's fewest vertices; a grid that builds in seconds."""
        if self.vertices < self._fewest:
            raise fail(f"a {self.kind} needs at least {self._fewest} vertices, got {self.vertices}",
                       "vertices")
        if self.kind in GRID_KINDS and self.vertices > MAX_SHEET_SIDE:
            raise fail(f"a {self.kind} of {self.vertices} x {self.vertices} vertices takes hours to build "
                       "(MuJoCo's build time grows as the fifth power of the side: 2 s at 80, an hour "
                       f"and a half at 400): use at most {MAX_SHEET_SIDE} vertices per side", "vertices")

    def _check_grasp(self) -> None:
        """Grasp vertices that exist, each held once."""
        if self.grasp is None:
            return
        if max(self.grasp) >= self.vertex_count:
            raise fail(f"vertex {max(self.grasp)} is not on this {self.kind}: give vertex indices in "
                       f"0..{self.vertex_count - 1}", "grasp")
        if len(set(self.grasp)) != len(self.grasp):
            raise fail(f"{self.grasp} holds a vertex twice: give one vertex per robot", "grasp")

    def _check_start(self) -> None:
        """A start shape of this kind with a point per vertex, its chain's edges at their rest
        length within 2 %."""
        if self.start is None:
            return
        if self.start.arc_deg is not None and self.kind not in ("rod", "cable"):
            raise fail(f"an arc start shape is for the rod and the cable, not the {self.kind}: "
                       "give start.points instead", "start", "arc_deg")
        a = self.start_vertices()
        if len(a) != self.vertex_count:
            raise fail(f"{len(a)} start points for the {self.vertex_count} vertices of this {self.kind}: "
                       "give one point per vertex, in vertex order", "start", "points")
        if self.kind in GRID_KINDS:
            return
        loop = np.vstack([a, a[:1]]) if self.kind == "ring" else a
        stretch = np.linalg.norm(np.diff(loop, axis=0), axis=1) / self.spacing - 1.0
        worst = int(np.argmax(np.abs(stretch)))
        if abs(stretch[worst]) > 0.02:
            raise fail(f"edge {worst} has length {(1 + stretch[worst]) * self.spacing:.4g} m, the rest "
                       f"length is {self.spacing:.4g} m; resample the start shape at equal arc-length "
                       "spacing (the edges are inextensible)", "start")


def arc(length: float, vertices: int, turn: float) -> np.ndarray:
    """(V, 2) vertices of a rod bent into a circular arc that turns by ``turn`` radians.

    The vertices sit at equal arc length ``length / (V - 1)`` (so the edges keep their rest
    length up to the chord-to-arc ratio) and the chord lies on the x axis, centred at 0. The
    turn is the counter-clockwise turning of the tangent from the first vertex to the last: a
    positive turn sags towards -y (a U), a negative one bulges towards +y. 0 is straight.
    """
    s = np.linspace(-length / 2, length / 2, vertices)
    if turn == 0:
        return np.column_stack([s, np.zeros(vertices)])
    R = length / abs(turn)
    sign = math.copysign(1.0, turn)
    x = R * np.sin(s / R)
    y = -sign * R * (np.cos(s / R) - math.cos(length / (2 * R)))
    return np.column_stack([x, y])


def check(rule: TypeAdapter, value, key: str):
    """``value`` checked by ``rule``, the rule of a config key (``TypeAdapter`` of :data:`Step`
    or :data:`Pixels`), for a physics spec built in Python: the value, or a SpecError at
    ``key`` (dotted, e.g. "scene.dt"): '<key>: <what is allowed>, got <value>'."""
    try:
        return rule.validate_python(value)
    except ValidationError as exc:
        raise SpecError(tuple(key.split(".")), f"{exc.errors()[0]['msg']}, got {value!r}") from None


def rule(annotated) -> TypeAdapter:
    """The :func:`check` rule of an annotated type, as strict as the config's sections."""
    return TypeAdapter(annotated, config=ConfigDict(strict=True, allow_inf_nan=False))
