"""The one object spec: the deformable object of an experiment (``object:``), one pydantic
model for every kind with one defaults table, used by the configs
(:class:`~deformbench.config.physics.MujocoConfig`, :class:`~deformbench.config.kinematic.
KinematicConfig`), the scene spec and builder (:mod:`deformbench.config.scene`,
:mod:`deformbench.physics`), the kinematic simulator's particle object and the docs
(``deformbench schema``). Pure Python: loading it never imports MuJoCo.

Its ``model`` says what simulates it: ``flex`` (a MuJoCo flexcomp, ``simulator: mujoco``: rod,
ring, sheet in the plane; cloth, cable in 3D) or ``msm`` (Meshless Shape Matching particles,
:mod:`deformbench.msm`, ``simulator: kinematic``: sheet, bar, ring in the plane). Each model's
own keys (:data:`MODEL_KEYS`) are refused on the other's objects.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import ConfigDict, Field, PrivateAttr, TypeAdapter, ValidationError, model_serializer, model_validator

from deformbench import msm
from deformbench.config.models import Point, Section, Size, Velocity, _between, fail
from deformbench.errors import SpecError

__all__ = ["DEFAULT_HEIGHT", "FEWEST_VERTICES", "GRID_KINDS", "KINDS", "MATERIALS", "MAX_DT", "MAX_SHEET_SIDE",
           "MAX_VERTICES", "MIN_VERTEX_MASS", "MODELS", "MODEL_KEYS", "MODEL_SIMULATOR", "MSM_DEFAULTS", "MSM_KINDS",
           "SPATIAL_KINDS", "STRETCH", "ObjectSpec", "Pixels", "RenderSection", "StartSection", "Step", "arc", "check",
           "check_frame_rate", "rule"]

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
#: The flex object kinds: rod, ring and sheet in the plane, cloth and cable in 3D.
KINDS = ("rod", "ring", "sheet", "cloth", "cable")
#: The object models: flex (a MuJoCo flexcomp, simulator: mujoco) and msm (Meshless Shape
#: Matching particles, simulator: kinematic).
MODELS = ("flex", "msm")
#: The kinds of an MSM object, all in the plane: a sheet (a grid, or a grid clipped to a
#: polygon), a bar (a thin grid) and a ring (particles on a circle, one or two rows).
MSM_KINDS = ("sheet", "bar", "ring")
#: The keys only one model's objects take (the shared ones: model, kind, length, vertices,
#: mass, grasp, drag).
MODEL_KEYS = {"flex": ("material", "radius", "height", "young", "poisson", "damping", "start", "stretch", "clamp",
                       "contact"),
              "msm": ("alpha", "beta", "mode", "width", "rows", "polygon")}
#: Material presets (``object.material``): the object keys each sets, unless the object gives
#: them. ``dlo1``: a rope like DEFORM's DLO1 (github.com/roahmlab/DEFORM, commit b73b8b8), fitted
#: by ``deformbench calibrate`` on 2026-12-21 (docs/recordings.md "Calibrate"): young, damping
#: and drag on every second of DLO1's train recordings (27 of the 54 that replay; 90 and 105
#: start folded), started with the markers' velocity, the other keys the defaults (40 vertices,
#: r = 5 mm, 0.1 kg), the objective the free markers' mean error over 40 evaluations (42.7 mm
#: on those 27; on the 14 eval files 38.0 mm, L1 0.0132 m, with --velocity):
#: ``deformbench calibrate TRAIN... --every 2 --params young,damping,drag --velocity --budget 40
#: --workers 2 --eval DLO1/eval/*.pkl`` (TRAIN: the train files but 90.pkl and 105.pkl).
MATERIALS = {"dlo1": {"young": 5.991e6, "damping": 0.01627, "drag": 0.5475}}
#: An MSM object's defaults by kind for the keys left null: the bar's and ring's width, m,
#: and rows of particles (a sheet's grid has neither).
MSM_DEFAULTS = {"width": {"bar": 0.1, "ring": 0.05}, "rows": {"bar": 2, "ring": 1}}
#: The simulator of each object model.
MODEL_SIMULATOR = {"flex": "mujoco", "msm": "kinematic"}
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
    """The object's start shape: exactly one of ``arc_deg`` (rod, cable), ``points`` (one per
    vertex) or ``polyline`` (rod, cable: any points, resampled); optionally the vertices' start
    ``velocity`` (cable)."""

    arc_deg: Annotated[_between(-350.0, 350.0) | None, Field(
        description="rod (cable) bent into a circular arc whose tangent turns by this angle, "
                    "degrees, from first to last vertex: in the plane counter-clockwise (positive: "
                    "a U sagging towards -y); the cable's arc lies in the vertical x-z plane "
                    "(positive: a U sagging towards -z) at object.height; the chord lies along x, "
                    "centred at 0")] = None
    points: Annotated[list[Point] | None, Field(min_length=3, max_length=10_000, description=(
        "every vertex [x, y] or [x, y, z], m, in vertex order (rod, ring and cable edges must "
        "keep their rest length within 2 %)"))] = None
    polyline: Annotated[list[Point] | str | None, Field(min_length=1, max_length=100_000, description=(
        "rod, cable: a polyline [[x, y(, z)], ...] m from the first vertex to the last, or an .npz "
        "file of points (P, 3) m and optionally velocity (P, 3) m/s (a relative path is from the "
        "working directory); the vertices are put on it at equal arc length. Its length must be "
        "object.length within 2 %; the rest shape stays straight"))] = None
    velocity: Annotated[list[Velocity] | None, Field(min_length=2, max_length=100_000, description=(
        "cable: the start velocity, m/s, one [vx, vy, vz] per point of points or polyline, "
        "interpolated along the polyline at the vertices (null: at rest)"))] = None
    _polyline: np.ndarray | None = PrivateAttr(None)  # (P, 3) or (P, 2) the polyline's points
    _velocity: np.ndarray | None = PrivateAttr(None)  # (P, 3) their start velocities

    @model_validator(mode="after")
    def _one(self):
        if sum(x is not None for x in (self.arc_deg, self.points, self.polyline)) != 1:
            raise fail("give exactly one of 'arc_deg', 'points' or 'polyline'")
        if isinstance(self.polyline, str):
            self._read_polyline()
        elif self.polyline is not None:
            if len(self.polyline) < 2:
                raise fail("a polyline needs at least 2 points", "polyline")
            self._polyline = _points(self.polyline)
        if self.velocity is not None:
            self._velocity = _points(self.velocity)
        if self._velocity is not None:
            given = len(self.points) if self.points is not None else (
                len(self._polyline) if self._polyline is not None else None)
            if given is None:
                raise fail("a start velocity goes with points or polyline (one per point), not arc_deg", "velocity")
            if len(self._velocity) != given or self._velocity.shape[1] != 3:
                raise fail(f"{len(self._velocity)} velocities of {self._velocity.shape[1]} components for {given} "
                           "points: give one [vx, vy, vz] per point, m/s", "velocity")
        return self

    def _read_polyline(self) -> None:
        """polyline's .npz file: points (P, 3) and optionally velocity (P, 3); the path made absolute."""
        path = Path(self.polyline).expanduser().absolute()
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {key: npz[key] for key in npz.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise fail(f"{path}: cannot read it as an .npz of arrays ({exc})", "polyline") from None
        if set(arrays) - {"points", "velocity"} or "points" not in arrays:
            raise fail(f"{path}: a polyline file holds points (P, 3) and optionally velocity (P, 3); this one has "
                       f"{', '.join(sorted(arrays)) or 'no arrays'}", "polyline")
        for key, value in arrays.items():
            if value.ndim != 2 or value.shape[1] != 3 or len(value) < 2 or value.dtype.kind not in "iuf" \
                    or not np.isfinite(value).all():
                raise fail(f"{path}: {key} must be (P, 3) finite numbers with P >= 2, got {value.dtype} of shape "
                           f"{value.shape}", "polyline")
        if "velocity" in arrays and self.velocity is not None:
            raise fail(f"{path} holds a velocity and start.velocity gives one too: keep one", "velocity")
        object.__setattr__(self, "polyline", str(path))
        self._polyline = arrays["points"].astype(float)
        self._velocity = arrays["velocity"].astype(float) if "velocity" in arrays else None

    def resampled(self, vertices: int) -> tuple[np.ndarray, np.ndarray | None, float]:
        """The polyline's ``vertices`` points at equal arc length (V, dim), their interpolated
        velocities (V, 3) or None, and the polyline's length, m."""
        p = self._polyline
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        at = np.linspace(0.0, s[-1], vertices)
        out = np.column_stack([np.interp(at, s, p[:, k]) for k in range(p.shape[1])])
        v = None if self._velocity is None else np.column_stack([np.interp(at, s, self._velocity[:, k])
                                                                 for k in range(3)])
        return out, v, float(s[-1])


def _points(rows) -> np.ndarray:
    """(P, dim) float array of a list of points."""
    return np.array(rows, dtype=float)


class ObjectSpec(Section):
    """The deformable object the grippers hold (a MuJoCo flexcomp); the physics layer builds
    this same model (deformbench.physics.SceneSpec), at rest in the plane z = radius + height."""

    material: Annotated[Literal[tuple(MATERIALS)] | None, Field(description=(
        "flex: a material preset, the keys it sets unless given (dlo1: a rope like DEFORM's DLO1, "
        "fitted by deformbench calibrate: " + ", ".join(f"{k} {v:.4g}" for k, v in MATERIALS["dlo1"].items())
        + "; null: none)"))] = None
    model: Annotated[Literal[MODELS], Field(description=(
        "flex: a MuJoCo flexcomp (simulator: mujoco); msm: Meshless Shape Matching particles "
        "(simulator: kinematic, docs/msm.md)"))] = "flex"
    kind: Annotated[Literal[(*KINDS, "bar")], Field(
        description="flex, in the plane (a team with 2D desired points): rod (open elastic rod), ring "
                    "(closed elastic loop) or sheet (square membrane); in 3D (3D desired points, "
                    "gravity on): cloth (square sheet that stretches and bends, lying on the "
                    "floor at the start) or cable (open elastic rod). msm, in the plane: sheet "
                    "(square grid, or a grid clipped to polygon), bar (a thin grid along x) or "
                    "ring (particles on a circle)")] = "rod"
    length: Annotated[Size, Field(description=(
        "rest length, m: the rod's, bar's or cable's length, the ring's circumference, the sheet's "
        "or cloth's side (msm with polygon: the grid spacing times vertices - 1)"))] = 1.0
    vertices: Annotated[int, Field(ge=3, le=MAX_VERTICES, description=(
        f"vertex count (rod, ring: at least {FEWEST_VERTICES['ring']}, cable; msm bar and ring: per "
        f"row), or vertices per side (sheet, cloth, at most {MAX_SHEET_SIDE} for flex)"))] = 40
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
    alpha: Annotated[_between(0.0, 1.0), Field(description=(
        "msm: stiffness alpha, the fraction of the way to its goal position a particle is pulled "
        "per step (1: rigid in one step)"))] = 0.5
    beta: Annotated[_between(0.0, 1.0), Field(description=(
        "msm: blend beta of the linear (quadratic) fit with the rotation, beta A + (1 - beta) R "
        "(0: rigid goals; ignored in mode rigid)"))] = 0.5
    mode: Annotated[Literal[msm.MODES], Field(description=(
        "msm: the goal positions' deformation: rigid, linear or quadratic (Mueller et al. 2005, "
        "Secs. 4.1-4.3)"))] = "linear"
    drag: Annotated[_between(0.0, 1e4), Field(description=(
        "velocity drag c, 1/s: a force -c m v on each vertex (particle) of mass m moving at v, "
        "so a free object's motion decays as exp(-c t). flex: a damper on each vertex's slide "
        "joints (integrated implicitly); msm: each step removes c dt of the velocity (0: the "
        "paper's update; c dt <= 1)"))] = 0.0
    width: Annotated[Size | None, Field(description=(
        "msm: the bar's width, or the gap between a ring's two rows, m (null: "
        f"{MSM_DEFAULTS['width']['bar']:g} for the bar, {MSM_DEFAULTS['width']['ring']:g} for the ring)"))] = None
    rows: Annotated[int | None, Field(ge=1, le=MAX_VERTICES, description=(
        "msm: rows of particles across the bar (at least 2 unless mode: rigid) or around the "
        f"ring (1 or 2) (null: {MSM_DEFAULTS['rows']['bar']} for the bar, {MSM_DEFAULTS['rows']['ring']} "
        "for the ring)"))] = None
    polygon: Annotated[list[Annotated[list[_between(-1e3, 1e3)], Field(min_length=2, max_length=2)]] | None,
                       Field(min_length=3, max_length=1000, description=(
        "msm sheet: the outline [[x, y], ...], m, the grid (spacing length / (vertices - 1)) is "
        "clipped to (null: the square of side length, centred at 0)"))] = None

    @property
    def spatial(self) -> bool:
        """Whether this is a 3D object (cloth, cable): grippers move and turn in 3D."""
        return self.kind in SPATIAL_KINDS

    @property
    def vertex_count(self) -> int:
        """V, the number of vertices (a flex sheet's or cloth's side squared; an MSM object's
        particles)."""
        if self.model == "msm":
            return len(self.particles())
        return self.vertices**2 if self.kind in GRID_KINDS else self.vertices

    def msm_key(self, key: str):
        """An MSM object's ``width`` or ``rows``: as given, or :data:`MSM_DEFAULTS` for its kind."""
        value = getattr(self, key)
        return MSM_DEFAULTS[key].get(self.kind) if value is None else value

    def particles(self) -> np.ndarray:
        """(V, 2) an MSM object's rest particle positions, m, centred at 0 (a polygon's where
        it lies): :func:`deformbench.msm.sheet`, :func:`~deformbench.msm.bar`,
        :func:`~deformbench.msm.ring`."""
        if self.kind == "sheet":
            return msm.sheet(self.length, self.vertices, None if self.polygon is None else np.array(self.polygon))
        if self.kind == "bar":
            return msm.bar(self.length, self.msm_key("width"), self.vertices, self.msm_key("rows"))
        return msm.ring(self.length, self.vertices, self.msm_key("rows"), self.msm_key("width"))

    def msm_body(self, dt: float) -> msm.Body:
        """The :class:`deformbench.msm.Body` of an MSM object at rest, the mass spread evenly;
        ValueError when its rest shape cannot be fitted in its mode, or c dt > 1."""
        if self.drag * dt > 1.0:
            raise ValueError(f"drag {self.drag:g} 1/s removes {self.drag * dt:g} of the velocity per step "
                             f"of {dt:g} s, more than all of it: use drag <= {1.0 / dt:g}")
        x0 = self.particles()
        return msm.Body(x0, np.full(len(x0), self.mass / len(x0)), self.alpha, self.beta, self.mode, self.drag)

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
        if s.polyline is not None:
            out = s.resampled(self.vertices)[0]
            out = np.column_stack([out, np.full(len(out), z)]) if out.shape[1] == 2 else out
        elif s.arc_deg is None:
            out = np.array([[*p, z] if len(p) == 2 else p for p in s.points], dtype=float)
        else:
            xy = arc(self.length, self.vertices, math.radians(s.arc_deg))
            if self.kind == "cable":  # the arc's plane is x-z
                out = np.column_stack([xy[:, 0], np.zeros(len(xy)), z + xy[:, 1]])
            else:
                out = np.column_stack([xy, np.full(len(xy), z)])
        out.flags.writeable = False
        return out

    def start_velocities(self) -> np.ndarray | None:
        """(V, 3) read-only start velocities of the vertices, m/s, or None (at rest):
        ``start.velocity`` (or the polyline file's) at the vertices."""
        s = self.start
        if s is None or s._velocity is None:
            return None
        out = s._velocity if s.points is not None else s.resampled(self.vertices)[1]
        out = np.array(out, dtype=float)
        out.flags.writeable = False
        return out

    @property
    def _fewest(self) -> int:
        """The fewest vertices of this kind (per side for sheet and cloth)."""
        return FEWEST_VERTICES.get(self.kind, 3)

    @model_serializer(mode="wrap")
    def _own_keys(self, handler):
        """The object as a mapping of its own model's keys (a dump, config.yaml, loads back)."""
        other = MODEL_KEYS[MODELS[1 - MODELS.index(self.model)]]
        return {k: v for k, v in handler(self).items() if k not in other}

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data):
        """The keys of ``material``'s preset under those the object gives."""
        if isinstance(data, dict) and isinstance(data.get("material"), str) and data["material"] in MATERIALS:
            return MATERIALS[data["material"]] | data
        return data

    @model_validator(mode="after")
    def _buildable(self):
        """Refuse a key of the other model; an MSM object that cannot be fitted; an object
        MuJoCo cannot build, or builds only in hours."""
        other = MODELS[1 - MODELS.index(self.model)]
        for key in MODEL_KEYS[other]:
            if key in self.model_fields_set:
                raise fail(f"{key} is a key of {other} objects (simulator: {MODEL_SIMULATOR[other]}); this is "
                           f"a {self.model} object (model: {self.model}), which takes "
                           f"{', '.join(MODEL_KEYS[self.model])}: remove it", key)
        if self.model == "msm":
            self._check_msm()
            self._check_grasp()
            return self
        if self.kind not in KINDS:
            raise fail(f"a {self.kind} is an MSM object: set object.model: msm (simulator: kinematic), or "
                       f"give a flex kind: {', '.join(KINDS)}", "kind")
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

    def _check_msm(self) -> None:
        """An MSM kind, polygon only for the sheet, a ring of 1 or 2 rows whose inner row has a
        radius, at least 3 particles, a rest shape its mode can fit."""
        if self.kind not in MSM_KINDS:
            raise fail(f"a {self.kind} is not an MSM object: give kind {', '.join(MSM_KINDS)} (or model: "
                       "flex under simulator: mujoco)", "kind")
        for key, kinds in (("polygon", ("sheet",)), ("width", ("bar", "ring")), ("rows", ("bar", "ring"))):
            if getattr(self, key) is not None and self.kind not in kinds:
                raise fail(f"{key} is for the msm {' and '.join(kinds)}, not the {self.kind}: remove it", key)
        if self.kind == "ring" and self.msm_key("rows") > 2:
            raise fail(f"a ring has 1 or 2 rows of particles, got {self.rows}", "rows")
        if self.kind == "ring" and self.msm_key("rows") == 2 and self.msm_key("width") >= self.ring_circle:
            raise fail(f"the inner row {self.msm_key('width'):g} m inside a ring of radius {self.ring_circle:.4g} m "
                       "has no radius: lower width or lengthen the ring", "width")
        count = self.vertex_count
        if count < 3:
            raise fail(f"the polygon holds {count} grid points of spacing {self.length / (self.vertices - 1):.4g} m: "
                       "raise vertices (a finer grid) or widen the polygon", "polygon")
        try:
            self.msm_body(dt=0.0)
        except ValueError as exc:
            raise fail(f"{exc}: use mode: rigid, or a shape with particles off one line"
                       + (" (rows >= 2)" if self.kind == "bar" else ""), "mode") from None

    @property
    def ring_circle(self) -> float:
        """An MSM ring's outer radius, m: of the circle whose circumference is ``length``."""
        return self.length / (2.0 * math.pi)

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
        if self.start.polyline is not None and self.kind not in ("rod", "cable"):
            raise fail(f"a polyline start shape is for the rod and the cable, not the {self.kind}: give "
                       "start.points instead", "start", "polyline")
        if self.start._velocity is not None and self.kind != "cable":
            raise fail(f"a start velocity is for the cable, not the {self.kind}: remove start.velocity",
                       "start", "velocity")
        if self.start.polyline is not None:
            long = self.start.resampled(self.vertices)[2]
            if abs(long / self.length - 1.0) > 0.02:
                raise fail(f"the polyline is {long:.4g} m long, object.length is {self.length:.4g} m: they must "
                           "agree within 2 % (the vertices sit on it at equal arc length)", "start", "polyline")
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


class RenderSection(Section):
    """video.mp4, rendered off-screen from the recorded states after the run."""

    enabled: Annotated[bool, Field(description="write video.mp4")] = False
    fps: Annotated[int, Field(ge=1, le=240, description=(
        "frames per second of simulated time; needs record.every <= 1 / fps"))] = 30
    width: Annotated[Pixels, Field(description="frame width, pixels")] = 640
    height: Annotated[Pixels, Field(description="frame height, pixels")] = 480
    camera: Annotated[Literal["top", "perspective"] | None, Field(description=(
        "top (looking down) or perspective (from the front and above at 35 degrees); null: top "
        "in the plane, perspective in 3D"))] = None
    shadows: Annotated[bool, Field(description="draw shadows (about 5x slower)")] = False
    samples: Annotated[int, Field(ge=0, le=16, description=(
        "multisample anti-aliasing, samples per pixel (0: off; 4 smooths edges at about 2.5x the "
        "rendering time with software OpenGL)"))] = 0
    forces: Annotated[bool, Field(description="draw grasp-force arrows")] = False
    view: Annotated[Size | None, Field(description=(
        "half the side of the square the camera frames, m (null: fit the object); the "
        "perspective camera frames about the same region"))] = None

    def chosen(self, spatial: bool) -> str:
        """The camera's name in the scene: ``camera``, or its default."""
        return self.camera or ("perspective" if spatial else "top")


def check_frame_rate(render: RenderSection, every: float) -> None:
    """Refuse a recording too coarse for the video: ``every`` s between samples must be at most
    1 / render.fps when render.enabled."""
    period = 1.0 / render.fps
    if render.enabled and every > period * (1 + 1e-9):
        raise fail(f"{every:g} s between samples is too coarse for {render.fps} frames per second: set "
                   f"record.every <= {period:.4g} s or lower render.fps", "record", "every")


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
