"""The MuJoCo testbed's sections of the schema: object, floor, grippers, render.

``simulator: mujoco`` selects :class:`MujocoConfig`. It validates the physics keys here and maps
them onto the scene spec (:class:`~deformbench.config.scene.SceneSpec`, :meth:`MujocoConfig.
scene_spec`), which the physics layer's scene builder consumes. The object is the one object
spec of :mod:`deformbench.config.objects`; the spec, its topology and its stiffness are pure
Python, so loading any experiment never imports MuJoCo (the physics layer imports them, never
the other way round).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr, model_validator

from deformbench import timeseries
from deformbench.config import cost
from deformbench.config.models import SIMULATORS, Config, Point2, Section, Team, _between, _set, fail
from deformbench.config.objects import (
    GRID_KINDS,
    MODEL_SIMULATOR,
    SPATIAL_KINDS,
    ObjectSpec,
    RenderSection,
    Step,
    check_frame_rate,
)
from deformbench.config.scene import BASE_MASS, GRASPS, Floor, GripperSpec, SceneSpec
from deformbench.config.topology import SIDES, grasp_rest_distances, held
from deformbench.errors import RecordingError, SpecError
from deformbench.recordings import trajectory

__all__ = ["FloorSection", "GrippersSection", "MujocoConfig", "RenderSection"]



class FloorSection(Section):
    """A floor at z = 0 under the object, with gravity (null: none and zero gravity in the plane,
    a top-down workspace; in 3D the default floor, gravity on)."""

    enabled: Annotated[bool, Field(description=(
        "false: no floor; a 3D object still feels the gravity below (in the plane: use floor: null)"))] = True
    friction: Annotated[_between(0.0, 10.0), Field(description="sliding friction coefficient")] = 0.5
    gravity: Annotated[_between(0.0, 100.0, lo_open=True), Field(description="gravity, m/s^2")] = 9.81


class GrippersSection(Section):
    """How velocity commands drive the grippers, and their orientation (eq. 31 in the plane; in
    3D each keeps its start orientation relative to the team's fitted rotation)."""

    actuation: Annotated[Literal["mocap", "position"], Field(description=(
        "mocap: follow the commands exactly; position: servos on the integrated commands, so "
        "the object can push back (in 3D: a free gripper pulled toward its target pose by six "
        "Cartesian servos)"))] = "mocap"
    orientation_gain: Annotated[_between(0.0, 1e3), Field(
        description="k_a of the orientation law, 1/s (eq. 31 in the plane; in 3D omega_i = "
                    "k_a log(R_h B_i R_i^T), docs/physics.md; 0 keeps the orientations fixed)")] = 2.0
    orientation: Annotated[Literal["law", "policy"], Field(description=(
        "law: the task turns the grippers by eq. 31; policy: the environment's action holds "
        "their turn rates (deformbench.env)"))] = "law"
    kp: Annotated[_between(0.0, 1e8, lo_open=True), Field(
        description="servo gain, N/m (position; rotations get kp I / m)")] = 2.0e4
    damping_ratio: Annotated[_between(0.0, 100.0, lo_open=True), Field(
        description="servo damping ratio (position)")] = 1.0
    force_limit: Annotated[_between(0.0, 1e6, lo_open=True), Field(
        description="servo force limit per axis, N (position)")] = 200.0
    torque_limit: Annotated[_between(0.0, 1e6, lo_open=True), Field(
        description="servo torque limit per axis, N m (position)")] = 20.0
    mass: Annotated[_between(0.0, 1e4, lo_open=True), Field(description="gripper mass, kg (position)")] = 1.0
    grasp: Annotated[Literal[GRASPS], Field(description=(
        "clamp: each gripper holds its vertex and the next one (position and tangent: the grasp "
        "carries a moment); pin: its vertex alone, and the object turns freely about it (no "
        "moment, no jaw pads; rod, ring and sheet only; docs/physics.md, \"The grasp\")"))] = "clamp"
    hold_edge: Annotated[Literal[SIDES] | None, Field(description=(
        "sheet, cloth: the side the grippers clamp whole, bottom (y = -S/2), right (x = +S/2), top "
        "(y = +S/2) or left (x = -S/2) of the rest sheet: each gripper its run of n / N consecutive "
        "vertices (a cloth's also the neighbour inward of its grasp vertex), held at the run's "
        "middle; object.vertices a multiple of N, no object.grasp (null: grasps at single vertices)"))] = None


class MujocoTeam(Team):
    """The grippers' team: its desired geometry; robots start at the object's grasp points."""

    initial: Annotated[Literal["from_object"], Field(
        description="robots start where they hold the object")] = "from_object"
    trajectory: Annotated[str | None, Field(min_length=1, description=(
        "an .npz of gripper poses that drive the grippers instead of the velocity commands (3D, "
        "mocap grippers): t (T,) s, position (T, N, 3) m, optionally rotation (T, N, 3, 3), each "
        "gripper's rotation since its world-aligned rest; linear in position, normalised-linear "
        "quaternions between samples, held after the last; times must cover 0 .. duration. A "
        "relative path is from the working directory (config.yaml keeps it absolute; "
        "docs/recordings.md)"))] = None

    @model_validator(mode="after")
    def _actuated_bases(self):
        if self.model == "double_integrator" and self.dim != 2:
            raise fail("MuJoCo's actuated bases move in the plane (slides x, y and a hinge): a 3D team's grippers "
                       "are mocap or position servos; remove team.dynamics, or give team.shape 2D points",
                       "dynamics", "model")
        return self


class MujocoConfig(Config):
    """An experiment in the MuJoCo 4 testbed: N grippers rigidly grasping a flex object, in the
    plane (rod, ring, sheet) or in 3D (cloth, cable; the team's desired points have 3
    coordinates)."""

    simulator: Annotated[Literal["mujoco"], Field(
        description="which simulator runs the file: mujoco (physics testbed)")] = "mujoco"
    dt: Annotated[Step, Field(description="physics step, s")]
    team: Annotated[MujocoTeam, Field(description="the robots")]
    object: Annotated[ObjectSpec, Field(default_factory=ObjectSpec, description="the object")]
    floor: Annotated[FloorSection | None, Field(description=(
        "floor with gravity (null: none in the plane; the default floor in 3D)"))] = None
    gravity: Annotated[Point2 | None, Field(description=(
        "gravity in the plane of a planar object, [g_x, g_y] m/s^2: a vertical workspace seen from "
        "the side, e.g. [0, -9.81] (null: none; not with a floor, whose gravity is along -z)"))] = None
    grippers: Annotated[GrippersSection, Field(default_factory=GrippersSection,
                                               description="the grippers")]
    render: Annotated[RenderSection, Field(default_factory=RenderSection, description="video")]
    _spec: object = PrivateAttr(None)
    _trajectory: object = PrivateAttr(None)  # the PoseTrajectory read from team.trajectory
    _clamps: int = PrivateAttr(0)  # K, the vertices each gripper clamps (topology.clamped)

    def _resolve_simulator(self) -> None:
        """The physics keys' cross-checks, then the scene spec (whose errors name their key)."""
        check_frame_rate(self.render, self.record.every)
        if self.object.model != "flex":
            raise fail(f"an {self.object.model} object runs under simulator: {MODEL_SIMULATOR[self.object.model]}; "
                       "MuJoCo simulates flex objects: set object.model: flex (or remove it), or change the "
                       "simulator", "object", "model")
        self._check_dimension()
        self._check_tracking()
        if self.team.model != "single_integrator" and self.grippers.actuation != "mocap":
            raise fail(f"team.dynamics gives the grippers actuated bases of their own, which replace "
                       f"grippers.actuation: {self.grippers.actuation}: remove grippers.actuation (or team.dynamics)",
                       "grippers", "actuation")
        if self.force_feedback is not None and self.grippers.orientation == "policy":
            raise fail("force feedback is a policy of its own and turns the grippers by the law: set "
                       "grippers.orientation: law", "force_feedback")
        if self.N < 2 and self.grippers.orientation_gain > 0:
            raise fail("eq. 31 aims each gripper at its neighbours: it needs at least 2 robots; set "
                       "grippers.orientation_gain: 0 for a single gripper", "grippers", "orientation_gain")
        start = self.object.start
        for key in ("points", "polyline"):
            given = None if start is None else getattr(start, key)
            if isinstance(given, list) and not self.spatial and any(len(p) == 3 for p in given):
                raise fail(f"a {self.object.kind} lies in the plane: give its start {key} as [x, y]",
                           "object", "start", key)
        self._read_trajectory()
        try:
            self._spec = self._build_spec()
        except SpecError as exc:
            raise fail(exc.reason, *_config_key(exc.at)) from None
        except ValueError as exc:  # a rule without a key of its own (the start arc, say)
            raise fail(str(exc), "object") from None

    def _read_trajectory(self) -> None:
        """team.trajectory's file read and checked against the team and the duration (its path
        made absolute, so config.yaml reruns from anywhere)."""
        name = self.team.trajectory
        if name is None:
            return
        path = Path(name).expanduser().absolute()
        try:
            track = trajectory.read(path)
            track.check_run(self.N, self.duration)
        except RecordingError as exc:
            raise fail(f"{exc}", "team", "trajectory") from None
        _set(self.team, "trajectory", str(path))
        self._trajectory = track

    @property
    def spatial(self) -> bool:
        """Whether this is a 3D experiment (the team's desired points have 3 coordinates)."""
        return self.dim == 3

    def _check_dimension(self) -> None:
        """cloth and cable need a 3D team, rod, ring and sheet a planar one."""
        kind, dim = self.object.kind, self.dim
        if kind in SPATIAL_KINDS and dim != 3:
            raise fail(f"a {kind} is a 3D object: give team.shape.points with 3 coordinates [x, y, z] "
                       "(or use a rod, ring or sheet in the plane)", "object", "kind")
        if kind not in SPATIAL_KINDS and dim != 2:
            raise fail(f"a {kind} lies in the plane: give team.shape 2D points [x, y] (or use a cloth "
                       "or cable in 3D)", "object", "kind")
        if self.floor is not None and not self.floor.enabled and kind not in SPATIAL_KINDS:
            raise fail("floor.enabled: false is for 3D objects; in the plane use floor: null",
                       "floor", "enabled")
        if self.gravity is not None and (kind in SPATIAL_KINDS or self.floor is not None):
            raise fail("gravity in the plane is for a planar object without a floor: remove gravity (a floor "
                       "or a 3D object has gravity along -z: floor.gravity)", "gravity")

    def _sample_values(self) -> int:
        """The kinematic numbers of a sample plus the physics ones (deformbench.testbed): the
        render state, the vertices (V, 3), the edge strains (E,), the per-gripper readouts and
        raw buffers (:func:`deformbench.timeseries.robot_values` per gripper), the overstretched
        flag, the object's measures (gamma_obj, gamma_obj_rigid, its boundary's
        self-intersection flag), the floor's force (with a floor), the rod's or cable's bending
        energy and a 3D object's sag."""
        spec = self._spec
        o = spec.object
        return (super()._sample_values() + _render_state(spec) + 3 * o.vertex_count
                + _edges(o) + timeseries.robot_values(self) * self.N + 4 + 3 * (spec.floor is not None)
                + (o.kind in ("rod", "cable")) + o.spatial)

    def _step_cost(self) -> tuple[float, str, str]:
        """The cost model's estimate for this object (:func:`deformbench.config.cost.step_seconds`),
        on its floor (the default one of a 3D object) or none."""
        o = self.object
        floor = self.floor.enabled if self.floor is not None else o.kind in SPATIAL_KINDS
        return (cost.step_seconds(o.kind, o.vertex_count, floor),
                f"{cost.describe(o.kind, o.vertex_count, floor)}: docs/physics.md, the cost model",
                ", use fewer object.vertices")

    def _recorded(self) -> str:
        """What a sample records, for messages: '4 robots and a 40-vertex rod'."""
        return f"{self.N} robots and a {self.object.vertex_count}-vertex {self.object.kind}"

    def scene_spec(self):
        """The :class:`deformbench.physics.SceneSpec` this experiment describes."""
        return self._spec

    records_object: ClassVar[bool] = True
    @property
    def holds_object(self) -> bool:
        """A MuJoCo team always holds its flex object."""
        return True

    def record_sizes(self) -> dict[str, int]:
        """V (object vertices), E (edges) and S (render state) of the recorded arrays, and K
        (the vertices each gripper clamps) of the raw buffers (:data:`deformbench.timeseries.RAW`)."""
        return {"V": self._spec.object.vertex_count, "E": _edges(self.object), "S": self.render_state_size(),
                "K": self._clamps}

    def render_state_size(self) -> int:
        """S, the numbers of one recorded render state (timeseries.npz ``render_state``)."""
        return _render_state(self._spec)

    def max_distances(self) -> np.ndarray | None:
        """As for every simulator; ``max_distance: object`` is, for each pair of grippers, the
        object's rest length between their grasps (:func:`~deformbench.config.topology.
        grasp_rest_distances`)."""
        if self.safety is None or self.safety.max_distance != "object":
            return super().max_distances()
        return grasp_rest_distances(self._spec)

    def _gripper_spec(self) -> GripperSpec:
        """The grippers section's spec, or actuated bases under team.dynamics (:func:`_base_spec`)."""
        if self.team.model != "single_integrator":
            return _base_spec(self)
        g = self.grippers
        return GripperSpec(actuation=g.actuation, kp=g.kp, damping_ratio=g.damping_ratio,
                           force_limit=g.force_limit, torque_limit=g.torque_limit, mass=g.mass, grasp=g.grasp,
                           hold_edge=g.hold_edge)

    def _plane_gravity(self) -> tuple[float, float, float]:
        """(g_x, g_y, 0) of the ``gravity`` key, m/s^2 (zero without one)."""
        gx, gy = self.gravity or (0.0, 0.0)
        return (float(gx), float(gy), 0.0)

    def _build_spec(self):
        r = self.render
        floor = self.floor if self.floor is not None else (FloorSection() if self.spatial else None)
        on = floor is not None and floor.enabled
        spec = SceneSpec(
            object=self.object,
            robots=self.N,
            grippers=self._gripper_spec(),
            dt=self.dt,
            floor=Floor(floor.friction, floor.gravity) if on else None,
            gravity=(0.0, 0.0, -floor.gravity) if floor is not None and not on else self._plane_gravity(),
            width=r.width,
            height=r.height,
            view=r.view,
            trajectory=self._trajectory,
            obstacles=() if self.world is None else self.world_geometry.obstacles,
        )
        self._clamps = held(spec)[2].shape[1]
        return spec


def _base_spec(config: MujocoConfig):
    """The :class:`GripperSpec` of actuated bases from ``config.team.dynamics``: double
    integrators or unicycles, their body discs of radius ``team.radius`` (unset or 0: the palm's)."""
    d, body = config.team.dynamics, config.team.radius or None  # the body disc: team.radius, else the palm's
    if d.model == "unicycle":
        return GripperSpec(actuation="unicycle", mass=BASE_MASS if d.mass is None else d.mass, offset=d.offset,
                           heading0=tuple(d.headings(config.N).tolist()), max_turn_rate=d.max_turn_rate,
                           max_wheel_speed=d.max_wheel_speed, wheel_base=d.wheel_base, grasp=config.grippers.grasp,
                           hold_edge=config.grippers.hold_edge, body_radius=body)
    return GripperSpec(actuation="base", mass=BASE_MASS if d.mass is None else d.mass,
                       tracking_gain=d.velocity_gain if config.law_output == "velocity" else None,
                       damping=d.damping or 0.0, max_accel=d.max_accel, max_torque=d.max_torque,
                       grasp=config.grippers.grasp, hold_edge=config.grippers.hold_edge, body_radius=body)


def _render_state(spec) -> int:
    """S, the length of the render state: qpos (2 or 3 slides per vertex, the V - 1 twist hinges
    of a rod or cable in 3D, the x, y and yaw joints of planar servo grippers, the free joints
    (7 numbers) of 3D ones, a unicycle base's x, y, heading and wrist) and a position and a
    quaternion (7 numbers) per mocap body (the ghosts, mocap grippers, the targets of 3D servo
    grippers, moving obstacles)."""
    o, n = spec.object, spec.robots
    v = o.vertex_count
    qpos = (2 if spec.planar else 3) * v + (v - 1 if o.kind in ("rod", "cable") and not spec.planar else 0)
    mocap = (n if spec.ghosts else 0) + sum(ob.motion.moves for ob in spec.obstacles)
    if spec.grippers.actuation == "mocap":
        mocap += n
    elif o.spatial:
        qpos += 7 * n
        mocap += n
    else:  # slides x, y and a hinge; a unicycle's wrist hinge too
        qpos += (4 if spec.grippers.actuation == "unicycle" else 3) * n
    return qpos + 7 * mocap


def _edges(o) -> int:
    """E, the object's edges: a rod's or cable's V - 1, a ring's V, a sheet's or cloth's rows,
    columns and diagonals."""
    if o.kind in GRID_KINDS:
        side = o.vertices - 1
        return 2 * o.vertices * side + side * side
    return o.vertices if o.kind == "ring" else o.vertices - 1


def _config_key(at: tuple[str, ...]) -> tuple[str, ...]:
    """The experiment's key path of a physics spec key path (:attr:`SpecError.at`): the scene's
    keys are the experiment's own (its robots the team), the other sections are sections."""
    section, *key = at
    if section == "scene":
        return ("team",) if key == ["robots"] else tuple(key)
    return at


SIMULATORS["mujoco"] = MujocoConfig
