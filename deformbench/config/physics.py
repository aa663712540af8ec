"""The MuJoCo testbed's sections of the schema: object, floor, grippers, render.

``simulator: mujoco`` selects :class:`MujocoConfig`. It validates the physics keys here and maps
them onto the physics layer's typed specs (:meth:`MujocoConfig.scene_spec`), which scene
building consumes; the physics layer is imported only for these files, so kinematic
experiments never load MuJoCo.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr, model_validator

from deformbench.config.models import (
    SIMULATORS,
    Config,
    Point,
    Section,
    Size,
    Team,
    _between,
    fail,
)

__all__ = ["MAX_SHEET_SIDE", "MIN_VERTEX_MASS", "FloorSection", "GrippersSection", "MujocoConfig",
           "ObjectSection", "RenderSection", "StartSection"]

#: Most vertices per side of a sheet. Building the scene (compile and first forward pass) took
#: 0.1, 0.5, 1.8 and 13 s at 40, 60, 80 and 120 per side (this machine), growing as the fifth
#: power of the side: an hour and a half at 400; at 160 MuJoCo's default arena overflows.
MAX_SHEET_SIDE = 80
#: Lightest object vertex, kg. MuJoCo gives each flexcomp vertex the rotational inertia m / 60000
#: kg m^2 (its inertiabox) and refuses a body whose inertia is below mjMINVAL = 1e-15: below
#: 6e-11 kg a vertex the model does not compile.
MIN_VERTEX_MASS = 1e-10
#: Numbers a sample records per gripper: ghost 2, theta, grasp_force 2, grasp_moment,
#: grasp_error, and the raw buffers grasp_connect 6, grasp_arm 6, grasp_pads 10, gripper_xpos 3,
#: gripper_yaw.
_PER_GRIPPER = 33


class StartSection(Section):
    """The object's start shape: exactly one of ``arc_deg`` (rod) or ``points``."""

    arc_deg: Annotated[_between(-350.0, 350.0) | None, Field(
        description="rod bent into a circular arc whose tangent turns counter-clockwise by this "
                    "angle, degrees, from first to last vertex (positive: a U sagging towards -y); "
                    "its chord lies on the x axis, centred at 0")] = None
    points: Annotated[list[Point] | None, Field(min_length=3, max_length=10_000, description=(
        "every vertex [x, y], m, in vertex order (rod and ring edges must keep their rest "
        "length within 2 %)"))] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.arc_deg is None) == (self.points is None):
            raise fail("give exactly one of 'arc_deg' or 'points'")
        return self


class ObjectSection(Section):
    """The deformable object the grippers hold (a MuJoCo flexcomp)."""

    kind: Annotated[Literal["rod", "ring", "sheet"], Field(
        description="rod (open elastic rod), ring (closed elastic loop) or sheet (square membrane)")] = "rod"
    length: Annotated[Size, Field(description=(
        "rest length, m: the rod's length, the ring's circumference, the sheet's side"))] = 1.0
    vertices: Annotated[int, Field(ge=3, le=400, description=(
        f"vertex count (rod, ring), or vertices per side (sheet, at most {MAX_SHEET_SIDE})"))] = 40
    radius: Annotated[Size, Field(description="tube radius (half the sheet's thickness), m")] = 0.005
    young: Annotated[_between(0.0, 1e12, lo_open=True), Field(
        description="Young's modulus, Pa: bending of rod and ring, stretching of the sheet")] = 1.0e6
    poisson: Annotated[_between(0.0, 0.5, hi_open=True), Field(description="Poisson's ratio")] = 0.3
    damping: Annotated[_between(0.0, 1e3), Field(description="elastic damping, s")] = 0.01
    mass: Annotated[_between(0.0, 1e4, lo_open=True), Field(
        description=f"total mass, kg: at least {MIN_VERTEX_MASS:g} kg a vertex")] = 0.1
    grasp: Annotated[list[Annotated[int, Field(ge=0)]] | None, Field(description=(
        "vertex each robot holds, in chain order (null: spread evenly; the sheet's corners for 4)"))] = None
    start: Annotated[StartSection | None, Field(description=(
        "start shape (null: straight rod, circular ring, flat sheet, centred at 0)"))] = None
    stretch: Annotated[Literal["material", "inextensible"], Field(description=(
        "rod and ring edges: material (axial stiffness E A / l0, A = pi r^2, clamped to the "
        "stiffest the time step allows) or inextensible (that stiffest spring)"))] = "material"
    clamp: Annotated[bool, Field(description=(
        "stretch: material only: clamp a stiffness the time step cannot hold to the stiffest "
        "it allows (noted in run.log and summary.json), or refuse the file (false)"))] = True
    contact: Annotated[bool, Field(description=(
        "the object collides with itself and with the grippers' jaw pads (false: the "
        "contact-free object of deformbench 0.1)"))] = True

    @property
    def vertex_count(self) -> int:
        """V, the number of vertices (a sheet's side squared)."""
        return self.vertices**2 if self.kind == "sheet" else self.vertices

    @model_validator(mode="after")
    def _buildable(self):
        """Refuse an object MuJoCo cannot build, or builds only in hours."""
        if self.kind == "sheet" and self.vertices > MAX_SHEET_SIDE:
            raise fail(f"a sheet of {self.vertices} x {self.vertices} vertices takes hours to build "
                       "(MuJoCo's build time grows as the fifth power of the side: 2 s at 80, an hour "
                       f"and a half at 400): use at most {MAX_SHEET_SIDE} vertices per side", "vertices")
        each = self.mass / self.vertex_count
        if each < MIN_VERTEX_MASS:
            raise fail(f"{self.mass:g} kg over {self.vertex_count} vertices is {each:.3g} kg a vertex, "
                       f"lighter than the {MIN_VERTEX_MASS:g} kg MuJoCo can simulate: use object.mass "
                       f">= {MIN_VERTEX_MASS * self.vertex_count:.3g} kg or fewer vertices", "mass")
        return self


class FloorSection(Section):
    """A floor under the object, with gravity (null: none, zero gravity: a top-down workspace)."""

    friction: Annotated[_between(0.0, 10.0), Field(description="sliding friction coefficient")] = 0.5
    gravity: Annotated[_between(0.0, 100.0, lo_open=True), Field(description="gravity, m/s^2")] = 9.81


class GrippersSection(Section):
    """How velocity commands drive the grippers, and their orientation (eq. 31)."""

    actuation: Annotated[Literal["mocap", "position"], Field(description=(
        "mocap: follow the commands exactly; position: servos on the integrated commands, so "
        "the object can push back"))] = "mocap"
    orientation_gain: Annotated[_between(0.0, 1e3), Field(
        description="k_a of eq. 31, 1/s (0 keeps the gripper angles fixed)")] = 2.0
    orientation: Annotated[Literal["law", "policy"], Field(description=(
        "law: the task turns the grippers by eq. 31; policy: the environment's action holds "
        "their turn rates (deformbench.env)"))] = "law"
    kp: Annotated[_between(0.0, 1e8, lo_open=True), Field(description="servo gain, N/m (position)")] = 2.0e4
    damping_ratio: Annotated[_between(0.0, 100.0, lo_open=True), Field(
        description="servo damping ratio (position)")] = 1.0
    force_limit: Annotated[_between(0.0, 1e6, lo_open=True), Field(
        description="servo force limit per axis, N (position)")] = 200.0
    torque_limit: Annotated[_between(0.0, 1e6, lo_open=True), Field(
        description="servo torque limit, N m (position)")] = 20.0
    mass: Annotated[_between(0.0, 1e4, lo_open=True), Field(description="gripper mass, kg (position)")] = 1.0


class RenderSection(Section):
    """video.mp4, rendered off-screen from the recorded states after the run."""

    enabled: Annotated[bool, Field(description="write video.mp4")] = False
    fps: Annotated[int, Field(ge=1, le=240, description=(
        "frames per second of simulated time; needs record.every <= 1 / fps"))] = 30
    width: Annotated[int, Field(ge=16, le=4096, description="frame width, pixels")] = 640
    height: Annotated[int, Field(ge=16, le=4096, description="frame height, pixels")] = 480
    camera: Annotated[Literal["top"], Field(description="the top-down camera")] = "top"
    shadows: Annotated[bool, Field(description="draw shadows (about 5x slower)")] = False
    forces: Annotated[bool, Field(description="draw grasp-force arrows")] = False
    view: Annotated[Size | None, Field(description=(
        "half the side of the square the camera frames, m (null: fit the object)"))] = None


class MujocoTeam(Team):
    """The grippers' team: its desired geometry; robots start at the object's grasp points."""

    initial: Annotated[Literal["from_object"], Field(
        description="robots start where they hold the object")] = "from_object"


class MujocoConfig(Config):
    """An experiment in the MuJoCo 4 testbed: N planar grippers rigidly grasping a flex object."""

    simulator: Annotated[Literal["mujoco"], Field(
        description="which simulator runs the file: mujoco (physics testbed)")] = "mujoco"
    dt: Annotated[_between(0.0, 0.01, lo_open=True), Field(description="physics step, s")]
    team: Annotated[MujocoTeam, Field(description="the robots")]
    object: Annotated[ObjectSection, Field(default_factory=ObjectSection, description="the object")]
    floor: Annotated[FloorSection | None, Field(description="floor with gravity (null: none)")] = None
    grippers: Annotated[GrippersSection, Field(default_factory=GrippersSection,
                                               description="the grippers")]
    render: Annotated[RenderSection, Field(default_factory=RenderSection, description="video")]
    _spec: object = PrivateAttr(None)
    #: 1e8 steps of a 40-vertex rod run (105 us each, docs/performance.md) are about 3 hours.
    max_steps: ClassVar[int] = 10**8
    step_time: ClassVar[float] = 105e-6

    def _resolve_simulator(self) -> None:
        """The physics keys' cross-checks, then the scene spec (whose errors name their key)."""
        period = 1.0 / self.render.fps
        if self.render.enabled and self.record.every > period * (1 + 1e-9):
            raise fail(f"{self.record.every:g} s between samples is too coarse for {self.render.fps} "
                       f"frames per second: set record.every <= {period:.4g} s or lower render.fps",
                       "record", "every")
        if self.N < 2 and self.grippers.orientation_gain > 0:
            raise fail("eq. 31 aims each gripper at its neighbours: it needs at least 2 robots; set "
                       "grippers.orientation_gain: 0 for a single gripper", "grippers", "orientation_gain")
        if self.object.grasp is not None and len(self.object.grasp) != self.N:
            raise fail(f"{len(self.object.grasp)} grasp vertices for a team of {self.N} robots: "
                       "give one per robot", "object", "grasp")
        if self.object.start is not None and self.object.start.arc_deg is not None \
                and self.object.kind != "rod":
            raise fail(f"an arc start shape is for the rod, not the {self.object.kind}: "
                       "give start.points instead", "object", "start", "arc_deg")
        try:
            self._spec = self._build_spec()
        except ValueError as exc:  # the spec's messages start with the key they are about
            raise fail(*_locate(str(exc))) from None

    def _sample_values(self) -> int:
        """The kinematic numbers of a sample plus the physics ones (deformbench.testbed): the
        render state, the vertices (V, 3), the edge strains (E,), the per-gripper readouts and
        raw buffers, the overstretched flag, the floor's force (with a floor) and the rod's
        bending energy."""
        spec = self._spec
        return (super()._sample_values() + _render_state(spec) + 3 * spec.object.vertex_count
                + _edges(spec.object) + _PER_GRIPPER * self.N + 1 + 3 * (spec.floor is not None)
                + (spec.object.kind == "rod"))

    def _recorded(self) -> str:
        """What a sample records, for messages: '4 robots and a 40-vertex rod'."""
        return f"{self.N} robots and a {self.object.vertex_count}-vertex {self.object.kind}"

    def scene_spec(self):
        """The :class:`deformbench.physics.SceneSpec` this experiment describes."""
        return self._spec

    def _build_spec(self):
        from deformbench.physics import Floor, GripperSpec, ObjectSpec, SceneSpec
        from deformbench.physics.topology import arc, default_grasp, tangent_edges

        o, g, r = self.object, self.grippers, self.render
        if o.kind == "ring":  # circumference of the V-gon with chord spacing = length / V
            size = o.length / (2.0 * o.vertices * math.sin(math.pi / o.vertices))
        else:
            size = o.length
        start = None
        if o.start is not None:
            start = (arc(o.length, o.vertices, math.radians(o.start.arc_deg))
                     if o.start.arc_deg is not None else np.array(o.start.points, dtype=float))
        spec = SceneSpec(
            object=ObjectSpec(kind=o.kind, size=size, vertices=o.vertices, radius=o.radius,
                              young=o.young, poisson=o.poisson, damping=o.damping, mass=o.mass,
                              grasp=None if o.grasp is None else tuple(o.grasp), start=start,
                              stretch=o.stretch, contact=o.contact, clamp=o.clamp),
            robots=self.N,
            grippers=GripperSpec(actuation=g.actuation, kp=g.kp, damping_ratio=g.damping_ratio,
                                 force_limit=g.force_limit, torque_limit=g.torque_limit, mass=g.mass),
            dt=self.dt,
            floor=None if self.floor is None else Floor(self.floor.friction, self.floor.gravity),
            width=r.width,
            height=r.height,
            view=r.view,
        )
        tangent_edges(spec.object, spec.object.grasp or default_grasp(spec.object, self.N))
        return spec


def _render_state(spec) -> int:
    """S, the length of the render state: qpos (2 or 3 slides per vertex, the V - 1 twist hinges
    of a rod in 3D, the x, y and yaw joints of servo grippers) and a position and a quaternion
    (7 numbers) per mocap body (the ghosts, mocap grippers)."""
    o, n = spec.object, spec.robots
    v = o.vertex_count
    qpos = (2 if spec.planar else 3) * v + (v - 1 if o.kind == "rod" and not spec.planar else 0)
    mocap = n if spec.ghosts else 0
    if spec.grippers.actuation == "mocap":
        mocap += n
    else:
        qpos += 3 * n
    return qpos + 7 * mocap


def _edges(o) -> int:
    """E, the object's edges: a rod's V - 1, a ring's V, a sheet's rows, columns and diagonals."""
    if o.kind == "sheet":
        side = o.vertices - 1
        return 2 * o.vertices * side + side * side
    return o.vertices - 1 if o.kind == "rod" else o.vertices


def _locate(message: str) -> tuple[str, ...]:
    """(message, *key path) from a physics spec error such as 'object.radius must be ...'."""
    m = re.match(r"^(object|grippers|floor|scene)(?:\.(\w+))?:? (.*)$", message, re.S)
    if m is None:
        return message, "object"
    section, key, rest = m.groups()
    if section == "scene":
        return rest, *(("team",) if key == "robots" else (key,) if key else ())
    return rest, section, *((key,) if key else ())


SIMULATORS["mujoco"] = MujocoConfig
