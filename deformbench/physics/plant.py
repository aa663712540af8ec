"""The MuJoCo plant: a built scene stepped with velocity commands (the loop's Plant protocol).

:class:`FlexPlant` is what every MuJoCo plant shares (stepping under held commands, the grasp
wrench from the connect rows and contact sensors, warnings, snapshots); :class:`MujocoPlant`
is the planar one described here, :class:`deformbench.physics.plant3d.SpatialPlant` the 3D one.

Velocity commands u_i (eq. 1), shape (N, 2) in m/s, are held until the next :meth:`apply`.

Gripper turn rates omega_i, (N,) rad/s, come with them (zero when not given); the
environment's task computes them with the orientation law of eq. 31
(:class:`deformbench.control.orientation.OrientationLaw`) unless the policy turns the grippers.

- ``mocap`` grippers follow the commands exactly: each step adds dt u_i to the mocap position
  and dt omega_i to the gripper angle (written into the mocap quaternion).
- ``position`` grippers have servos on the integral of the commanded velocity (an integrator
  actuator per joint: MuJoCo integrates the setpoint) and the velocity fed forward; the servos
  have the spec's gain and force/torque limits, so the object can push back.
- ``base`` grippers (team.dynamics: double_integrator) are actuated bases on the same joints:
  their motors track the commanded velocities (force m k_v (u - v)) or, under a law that
  outputs accelerations (``input == "acceleration"``), apply m a; the hinge tracks the turn
  rate. Forces within m max_accel per axis, the hinge's torque within max_torque
  (:func:`deformbench.physics.scene._base_motors`); :meth:`MujocoPlant.at_limit` says whether
  one is at its limit.

:meth:`advance` takes the n physics steps of one controller period: servo grippers and bases in one
``mj_step(model, data, n)`` call; for mocap grippers the poses of all n steps are computed at
once, so each step costs one copy into MjData and ``mj_step``. After them, the
model's own warning counters (``MjData.warning``) are read: a warning of bad physics (bad qpos,
qvel or qacc: MuJoCo found the simulation unstable) raises :class:`deformbench.errors.Diverged`.

Readouts: :meth:`raw` copies the state a run records per sample (cheap: no arithmetic beyond
gathers), :meth:`readouts` derives the forces, strain and grasp errors from raw records of any
number of samples at once (:mod:`deformbench.physics.readout`), and :meth:`sample` is both
together for the current state.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from deformbench import timeseries
from deformbench.config import topology
from deformbench.control.orientation import wrap
from deformbench.errors import Diverged
from deformbench.physics import log, readout
from deformbench.physics import scene as names
from deformbench.physics.energy import rod_bending_energy
from deformbench.physics.scene import Scene

__all__ = ["BENDING", "GRASP_ERROR_LIMIT", "FlexPlant", "MujocoPlant", "PlantState", "RAW_ONLY", "RENDER_STATE",
           "STRAIN_LIMIT"]

#: mjtState signature of what a frame depends on: qpos and the mocap poses (grippers, ghosts).
RENDER_STATE = int(mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_MOCAP_POS
                   | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
_INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
_BAD = {int(getattr(mujoco.mjtWarning, f"mjWARN_{k}")): k for k in ("BADQPOS", "BADQVEL", "BADQACC")}
_EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)

#: Documented over-stretch thresholds (see :meth:`MujocoPlant.overstretched`). Past 1 % of edge
#: strain a rod or ring leaves the range in which ``deformbench check-physics`` validates its
#: axial law (axial force = E A strain), and an "inextensible" one is being torn. A sheet's
#: limit marks a large membrane deformation (10 %).
STRAIN_LIMIT = {"rod": 0.01, "ring": 0.01, "sheet": 0.10, "cable": 0.01, "cloth": 0.10}
#: Objects whose bending energy :func:`~deformbench.physics.energy.rod_bending_energy` gives
#: (open 1D flexes with a straight rest shape).
BENDING = ("rod", "cable")
GRASP_ERROR_LIMIT = 0.005  # m

#: Keys of :meth:`MujocoPlant.raw` that only feed :meth:`MujocoPlant.readouts` (not written to
#: timeseries.npz): the planar raw buffers declared in :data:`deformbench.timeseries.RAW`.
RAW_ONLY = timeseries.raw_keys(2)


@dataclass(frozen=True, eq=False)
class PlantState:
    """A snapshot of a :class:`MujocoPlant` (``save``/``restore``).

    Attributes:
        physics: the mjSTATE_INTEGRATION vector (includes mjSTATE_PLASTIC: a rod's twist frames).
        command: (N, C) held command (planar: vx, vy, omega; 3D: v (3), omega (3)).
        pose: (N, P) exact orientation state of mocap grippers (planar: the yaw theta - theta0,
            kept exactly, not via quaternions; 3D: the unit quaternion w, x, y, z).
        k: the step count.
        warnings: MjData's warning counters (a restored state has the warnings it had).
    """

    physics: np.ndarray
    command: np.ndarray
    pose: np.ndarray
    k: int
    warnings: np.ndarray


def _geom_mask(m: mujoco.MjModel, names_: list[str]) -> np.ndarray:
    """(ngeom + 1,) bool: True at the ids of the geoms named ``names_``; the last entry, False,
    is what a contact's geom id -1 (its flex side) reads, so ``mask[contact.geom]`` (ncon, 2)
    says which sides are those geoms without a search."""
    mask = np.zeros(m.ngeom + 1, dtype=bool)
    mask[[m.geom(name).id for name in names_]] = True
    return mask


def _rows_of(values: np.ndarray, index: np.ndarray, what: str) -> np.ndarray:
    """``values[index]`` as a view: index (N, k) consecutive addresses into the flat MjData
    array ``values``, row by row (RuntimeError otherwise; ``what`` names the array). A read of
    the view costs no gather."""
    first = int(index[0, 0])
    if not np.array_equal(index, first + np.arange(index.size).reshape(index.shape)):
        raise RuntimeError(f"the gripper joints must sit consecutively in {what}, gripper by gripper "
                           "(scene builder change?)")
    return values[first:first + index.size].reshape(index.shape)


class FlexPlant:
    """What every MuJoCo plant shares: a built scene compiled and stepped under held commands,
    with its grasp readouts, warnings and snapshots. :class:`MujocoPlant` (planar grippers) and
    :class:`deformbench.physics.plant3d.SpatialPlant` (3D grippers) add how commands move the
    grippers and what their orientation is.

    Args:
        scene: the built scene (its start shape and grasp give the initial robot positions).

    Attributes:
        dt: the physics step, s. model, data: the plain MjModel / MjData. scene: the scene.
        k: steps taken since the start (or the restored snapshot's count).
        N: the number of grippers. mocap: whether they are mocap bodies.
    """

    #: Numbers of a held command per gripper, of a gripper's exact orientation state (subclasses).
    COMMAND: int
    POSE: int
    #: Keys of :meth:`raw` that only feed :meth:`readouts` (not recorded).
    RAW_ONLY: tuple[str, ...]

    def __init__(self, scene: Scene):
        self.scene = scene
        spec = scene.spec
        log.install()  # in case a later import (dm_control) replaced the warning route
        self.model = m = scene.compile()
        self.data = d = mujoco.MjData(m)
        log.track(d)  # its warning counters count in the open tallies (a run's, a check's)
        self.dt = float(m.opt.timestep)
        self._render_size = mujoco.mj_stateSize(m, RENDER_STATE)  # S of render_state()
        self.N = N = scene.N
        self.mocap = spec.grippers.actuation == "mocap"
        self.k = 0

        self._lookup_vertices()
        self._lookup_grippers()
        self._clamped = scene.clamped  # (N, K) vertices per gripper, the held one first
        K = self._clamped.shape[1]
        self._conn_eq = np.array([m.equality(names.grasp(i, k)).id for i in range(N) for k in range(K)])
        self._grip_body = np.array([m.body(names.gripper(i)).id for i in range(N)])
        held = np.array(scene.grasp)
        self._offset = scene.rest[self._clamped] - scene.rest[held][:, None, :]  # (N, K, 3)
        self._clamped_body = np.array([[m.body(names.vertex(v)).id for v in row] for row in self._clamped])
        self._arm_bodies = np.concatenate([self._clamped_body.ravel(), self._grip_body])  # (N K + N,) what _arm reads
        self._conn_slot = np.full(m.neq, -1)
        self._conn_slot[self._conn_eq] = np.arange(K * N)  # eq id -> K i + k
        self._conn_rows = None  # efc rows of the grasps, found at first use
        self._conn_ends = (0, 0, 0, 0)  # their first and last row and those rows' equality ids (ints)
        self._conn_rows_end = 0
        self._edge = m.flex_edge[m.flex_edgeadr[0]:m.flex_edgeadr[0] + m.flex_edgenum[0]].copy()
        self._edge_rest = m.flexedge_length0[m.flex_edgeadr[0]:m.flex_edgeadr[0] + m.flex_edgenum[0]].copy()
        self._floor = m.geom(names.FLOOR).id
        obstacles = spec.obstacles
        self._obstacles = _geom_mask(m, [names.obstacle(k) for k in range(len(obstacles))]) if obstacles else None
        self._bases = (_geom_mask(m, [names.base_body(i) for i in range(N)])
                       if spec.grippers.actuation in ("base", "unicycle") else None)
        adr = [m.sensor_adr[m.sensor(names.pad_sensor(i)).id] for i in range(N)]
        if not np.array_equal(np.diff(adr), np.full(N - 1, 10)):
            raise RuntimeError("the grippers' contact sensors must be consecutive, 10 numbers each")
        self._pads = d.sensordata[adr[0]:adr[0] + 10 * N].reshape(N, 10)  # a view
        self._kind = spec.object.kind
        self._ghost = (np.array([m.body_mocapid[m.body(names.ghost(i)).id] for i in range(N)])
                       if spec.ghosts else None)

        self._command = np.zeros((N, self.COMMAND))  # held velocities and turn rates
        self._pose = np.zeros((N, self.POSE))  # exact orientations of mocap grippers (or targets)
        self._turning = False
        self._buffers: dict[int, tuple] = {}  # n -> the arrays of schedule(n)
        self._warnings = d.warning.number  # a live view of this MjData's warning counters
        self._bad = list(_BAD)
        self._bad_total = 0
        self._lookup_state()
        self._place_start()
        self._initial = self.save()

    def _lookup_vertices(self) -> None:
        m, scene = self.model, self.scene
        V = len(scene.rest)
        bodies = np.array([m.body(names.vertex(v)).id for v in range(V)])
        adr = m.jnt_qposadr[m.body_jntadr[bodies]]
        k = 2 if self.scene.spec.planar else 3  # flexcomp dof "2d" or "full"
        if not (np.all(m.body_jntnum[bodies] == k) and np.all(m.body_parentid[bodies] == 0)):
            raise RuntimeError(f"unexpected flexcomp layout: vertex bodies should be world children "
                               f"with {k} slide joints (MuJoCo version change?)")
        axes = m.jnt_axis[m.body_jntadr[bodies][:, None] + np.arange(k)]
        if not np.allclose(axes, np.eye(3)[:k]):
            raise RuntimeError("unexpected flexcomp layout: vertex slides are not the world axes")
        self._vq = adr[:, None] + np.arange(k)  # (V, k) qpos indices of x, y (and z)
        self._vdim = k
        self._v0 = m.body_pos[bodies].copy()  # (V, 3) reference positions
        if not np.allclose(self._v0, scene.rest, atol=1e-9):
            raise RuntimeError("MuJoCo placed the flexcomp vertices differently from "
                               "deformbench.config.topology.rest_vertices (MuJoCo version change?)")

    def step(self) -> None:
        """Advance one physics step dt (:meth:`advance` of 1)."""
        self.advance(1)

    def advance(self, n: int) -> None:
        """Take n physics steps under the held commands (the inputs of :meth:`schedule`, one
        copy each per step); then raise Diverged if MuJoCo found the simulation unstable."""
        m, d, step = self.model, self.data, mujoco.mj_step
        writes = self.schedule(n)
        try:
            if not writes:
                step(m, d, n)
            elif len(writes) == 1:
                (target, values), = writes
                for j in range(n):
                    target[:] = values[j]
                    step(m, d)
            else:
                for j in range(n):
                    for target, values in writes:
                        target[:] = values[j]
                    step(m, d)
        except mujoco.FatalError as exc:  # e.g. its arena overflowed: the simulation cannot go on
            self.k += n
            raise Diverged(self.k, self.t, f"MuJoCo stopped: {str(exc).strip().splitlines()[0]}") from None
        self._advanced(n)
        self.k += n
        self._check_warnings(n)

    def _advanced(self, n: int) -> None:
        """Bring the exact mocap orientations up to date after n steps (subclasses)."""

    @property
    def t(self) -> float:
        """Simulated time k dt, s."""
        return self.k * self.dt

    def vertices(self) -> np.ndarray:
        """(V, 3) object vertex positions, m."""
        x = self._v0.copy()
        x[:, :self._vdim] += self.data.qpos[self._vq]
        return x

    def rest_vertices(self) -> np.ndarray:
        """(V, 3) the object's vertices at rest in its own rest shape (straight, circular or
        flat: :func:`deformbench.config.topology.rest_vertices`), not the start shape it may be
        bent into, m (a new array)."""
        return self.scene.rest.copy()

    def boundary(self) -> tuple[np.ndarray, bool]:
        """The object's boundary: (B,) vertex indices along it (a ring's loop, a rod's or
        cable's chain end to end, a sheet's or cloth's border counter-clockwise) and whether it
        is closed (:func:`deformbench.config.topology.boundary`)."""
        return topology.boundary(self.scene.spec.object)

    def strain(self) -> np.ndarray:
        """(E,) edge strain |x_a - x_b| / rest length - 1 of every flex edge (> 0: stretched)."""
        return readout.strain(self.vertices(), self._edge, self._edge_rest)

    def bending_energy(self) -> float:
        """Elastic bending energy of the rod or cable, J (straight rest shape: see
        :mod:`deformbench.physics.energy`)."""
        if self._kind not in BENDING:
            raise ValueError(f"bending_energy is defined for the rod and the cable, not for a {self._kind} (whose "
                             "rest shape is curved or whose elasticity is in-plane stretching)")
        obj = self.scene.spec.object
        return float(rod_bending_energy(self.vertices(), obj.young, obj.radius, self._edge_rest))

    def _connect_forces(self) -> np.ndarray:
        """(N, K, 3) world-frame force of each grasp connect on its vertex, from the gripper, N.

        MuJoCo puts the equality rows first in efc and keeps them while the equalities stay
        active, so the grasps' rows are searched once and then only checked.
        """
        d, rows = self.data, self._conn_rows
        if rows is None or self._conn_rows_end > d.nefc or not self._rows_still_grasps():
            rows = self._find_connect_rows()
        return d.efc_force[rows].reshape(self.N, *self._clamped.shape[1:], 3)

    def _rows_still_grasps(self) -> bool:
        """Whether the cached rows are still the grasps' (their equality ids and types, checked
        at the first and last row: rows enter and leave in blocks)."""
        first, last, id_first, id_last = self._conn_ends
        efc_id, efc_type = self.data.efc_id, self.data.efc_type
        return bool(efc_id[first] == id_first and efc_id[last] == id_last
                    and efc_type[first] == _EQUALITY and efc_type[last] == _EQUALITY)

    def _find_connect_rows(self) -> np.ndarray:
        d = self.data
        eq = np.flatnonzero(d.efc_type[:d.nefc] == _EQUALITY)
        slot = self._conn_slot[d.efc_id[eq]]
        sel, slot = eq[slot >= 0], slot[slot >= 0]
        if sel.size != 3 * self._clamped.size:
            raise RuntimeError(f"expected {3 * self._clamped.size} grasp constraint rows, found {sel.size}: "
                               "call step() (or mj_forward) first")
        self._conn_rows = rows = sel[np.argsort(slot, kind="stable")]
        ids = d.efc_id[rows]
        self._conn_ends = (int(rows[0]), int(rows[-1]), int(ids[0]), int(ids[-1]))
        self._conn_rows_end = int(rows.max()) + 1
        return rows

    def _arm(self) -> np.ndarray:
        """(N, K, 3) each clamped vertex minus its gripper origin, m, at the last step's
        configuration (that of ``efc_force``)."""
        return self._arm_and_origins()[0]

    def _arm_and_origins(self) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`_arm`, (N, 3) the gripper origins, m), from one gather of the bodies' positions."""
        x = self.data.xpos.take(self._arm_bodies, axis=0)  # (N K + N, 3): clamped vertices, then grippers
        held = self._clamped.size
        origin = x[held:]
        return x[:held].reshape(*self._clamped.shape, 3) - origin[:, None, :], origin

    def _contact_wrench(self) -> np.ndarray:
        """(N, 2, 3) force (N) and moment about the gripper origin (N m) of each gripper's
        jaw-pad contacts on the object, world frame, at the last step (zero without any)."""
        return readout.pad_wrench(self._pads, self.data.xpos[self._grip_body])

    def grasp_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """Force (N, 3), N, and moment (N, 3), N m, each gripper exerts ON the object.

        World frame; the moment is about the gripper origin. From the connect equality rows of
        the last step (``efc_force``) and the gripper's jaw-pad contacts with the object,
        evaluated at that step's configuration.
        """
        return readout.wrench(self._connect_forces(), self._arm(), self._contact_wrench())

    def floor_force(self) -> np.ndarray:
        """(3,) total contact force of the floor on the object (normal + friction), world, N."""
        m, d = self.model, self.data
        total = np.zeros(3)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if self._floor not in (c.geom[0], c.geom[1]):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            world = c.frame.reshape(3, 3).T @ f6[:3]  # force of geom[0] on geom[1]
            total += world if c.geom[0] == self._floor else -world
        return total

    def overstretched(self, strain: float | None = None, grasp_error: float = GRASP_ERROR_LIMIT) -> bool:
        """Whether the commands over-stretch the object now: max |edge strain| > ``strain``
        (default: STRAIN_LIMIT of the object's kind) or max grasp error > ``grasp_error`` (m)."""
        limit = STRAIN_LIMIT[self._kind] if strain is None else strain
        return bool(readout.overstretched(self.strain(), self.grasp_error(), limit, grasp_error))

    def sample(self) -> dict[str, np.ndarray]:
        """Everything a physics run records per sample, as new arrays keyed for timeseries.npz.

        render_state (S,) (what re-rendering needs); floor_force (3,) N (only with a floor);
        and the :meth:`readouts` of this state (theta, object, forces, strain, ...).
        """
        raw = self.raw()
        return {k: v for k, v in raw.items() if k not in self.RAW_ONLY} | self.readouts(raw)

    def raw(self) -> dict[str, np.ndarray]:
        """The state a run records per sample, as new arrays: gathers only (the derivations are
        :meth:`readouts`, for all samples at once). render_state (S,) (qpos and mocap poses:
        what a frame depends on, and where the vertices and grippers are), floor_force (3,) N
        with a floor, obstacle_contact () int8 among obstacles (:meth:`obstacle_contact`),
        base_contact and base_obstacle_contact () int8 on actuated bases (:meth:`base_contacts`),
        and the :attr:`RAW_ONLY` keys."""
        arm, origin = self._arm_and_origins()
        out = {
            "render_state": self.render_state(),
            "grasp_connect": self._connect_forces(),
            "grasp_arm": arm,
            "grasp_pads": self._pads.copy(),
            "gripper_xpos": origin,
            **self._raw_pose(),
        }
        if self.scene.spec.floor is not None:
            out["floor_force"] = self.floor_force()
        if self._obstacles is not None:
            out["obstacle_contact"] = self.obstacle_contact()
        if self._bases is not None:
            out["base_contact"], out["base_obstacle_contact"] = self.base_contacts()
        return out

    def obstacle_contact(self) -> np.int8:
        """1 if MuJoCo solved a contact of an obstacle with the object at the last step, else 0."""
        c = self.data.contact
        touching = self._obstacles[c.geom].any(axis=1) & (c.flex >= 0).any(axis=1) & (c.efc_address >= 0)
        return np.int8(touching.any())

    def base_contacts(self) -> tuple[np.int8, np.int8]:
        """(1 if MuJoCo solved a contact of two bases' body discs at the last step, else 0; 1 if
        of a disc with an obstacle, else 0)."""
        c = self.data.contact
        disc = self._bases[c.geom] & (c.efc_address >= 0)[:, None]
        obstacle = self._obstacles[c.geom].any(axis=1) if self._obstacles is not None else False
        return np.int8(disc.all(axis=1).any()), np.int8((disc.any(axis=1) & obstacle).any())

    def _raw_pose(self) -> dict[str, np.ndarray]:
        """The gripper orientation state :meth:`raw` gathers beyond the render state (subclasses)."""
        return {}

    def _lookup_state(self) -> None:
        """Where the vertices, gripper origins (:meth:`_lookup_origins`, subclasses) and ghosts
        (``ghost_columns``, (N, POSITION): (N, 2) in the plane, (N, 3) in 3D) sit in :meth:`render_state` rows."""
        self._vq_flat = self._vq.reshape(-1)
        self._lookup_origins()
        self.ghost_columns = None if self._ghost is None else self._mocap_columns(self._ghost, self.POSITION)

    def _mocap_columns(self, bodies: np.ndarray, width: int) -> np.ndarray:
        """(n, width) where the first ``width`` coordinates of the positions of the mocap bodies
        ``bodies`` (n,) sit in a render-state row: mjSTATE_QPOS, then mjSTATE_MOCAP_POS (3 per
        mocap body), then the mocap quaternions."""
        return self.model.nq + 3 * bodies[:, None] + np.arange(width)

    def _object_readouts(self, raw: dict[str, np.ndarray], error: np.ndarray) -> dict[str, np.ndarray]:
        """The readouts every plant derives alike from :meth:`raw` records (any leading sample
        axes) and the grasp error (..., N): object (..., V, 3) m, force and moment (..., N, 3)
        on the object from each gripper (world frame, about the gripper origin), grasp_error,
        strain (..., E), overstretched (...) int8 and, for a rod or cable, bending_energy J."""
        x = self._vertices_of(raw["render_state"])
        pads = readout.pad_wrench(raw["grasp_pads"], raw["gripper_xpos"])
        force, moment = readout.wrench(raw["grasp_connect"], raw["grasp_arm"], pads)
        strain = readout.strain(x, self._edge, self._edge_rest)
        over = readout.overstretched(strain, error, STRAIN_LIMIT[self._kind], GRASP_ERROR_LIMIT)
        out = {"object": x, "grasp_force": force, "grasp_moment": moment, "grasp_error": error,
               "strain": strain, "overstretched": over.astype(np.int8)}
        if self._kind in BENDING:
            obj = self.scene.spec.object
            out["bending_energy"] = rod_bending_energy(x, obj.young, obj.radius, self._edge_rest)
        return out

    def _vertices_of(self, state: np.ndarray) -> np.ndarray:
        """(..., V, 3) vertex positions, m, of render states (..., S)."""
        lead = state.shape[:-1]
        x = np.broadcast_to(self._v0, (*lead, *self._v0.shape)).copy()
        x[..., :self._vdim] += state[..., self._vq_flat].reshape(*lead, *self._vq.shape)
        return x

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters of this MjData that are non-zero, by warning name."""
        return log.counters(self.data)

    def _check_warnings(self, n: int) -> None:
        """Diverged if a bad-physics counter of this MjData rose during the last n steps."""
        count = self._warnings
        a, b, c = self._bad
        total = int(count[a] + count[b] + count[c])
        if total == self._bad_total:
            return
        self._bad_total = total
        names = [_BAD[w] for w in self._bad if count[w]]
        first = self.k - n + 1
        where = f"step {first}" if n == 1 else f"one of steps {first}..{self.k}"
        raise Diverged(self.k, self.t, f"MuJoCo found the simulation unstable (warning "
                                       f"{', '.join(names)} in {where})")

    def set_ghosts(self, points: np.ndarray) -> None:
        """Place the ghost markers at points, (N, d) m: the desired shape H c_io + q_o (Fig. 1)."""
        if self._ghost is None:
            raise ValueError("this scene has no ghosts: build it with SceneSpec(ghosts=True)")
        self.data.mocap_pos[self._ghost, :np.shape(points)[1]] = points

    def render_state(self) -> np.ndarray:
        """(S,) what a frame depends on (qpos, mocap poses): record it to re-render exactly."""
        out = np.empty(self._render_size)
        mujoco.mj_getState(self.model, self.data, out, RENDER_STATE)
        return out

    def save(self) -> PlantState:
        """Snapshot the whole plant (mjSTATE_INTEGRATION plus the held command)."""
        phys = np.empty(mujoco.mj_stateSize(self.model, _INTEGRATION))
        mujoco.mj_getState(self.model, self.data, phys, _INTEGRATION)
        return PlantState(physics=phys, command=self._command.copy(), pose=self._pose.copy(), k=self.k,
                          warnings=self._warnings.copy())

    def restore(self, state: PlantState) -> None:
        """Return to a snapshot taken by :meth:`save`; stepping then repeats bit for bit."""
        mujoco.mj_setState(self.model, self.data, state.physics, _INTEGRATION)
        self._resume(state)
        mujoco.mj_forward(self.model, self.data)

    def _resume(self, state: PlantState) -> None:
        """The plant's own part of a snapshot: held command, exact orientations, step count,
        warning counters."""
        self._pose[:] = state.pose
        self._command[:] = state.command
        self._hold()
        self.k = state.k
        self._warnings[:] = state.warnings
        self._bad_total = int(sum(self._warnings[w] for w in self._bad))

    def __getstate__(self) -> dict:
        """The scene, the whole MjData and the plant's own state. The plant holds views into
        its MjData, which a pickle would turn into copies, so ``__setstate__`` builds the plant
        anew from the scene (the model is compiled again: edits made to ``model`` after
        building are not kept) and copies the data into it: a copy steps on bit for bit."""
        return {"scene": self.scene, "data": self.data, "state": self.save()}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["scene"])
        self._resume(state["state"])
        mujoco.mj_copyData(self.data, self.model, state["data"])  # after _resume: its exact ctrl too

    def reset(self) -> None:
        """Back to the start shape at t = 0, with no command held."""
        self.restore(self._initial)


class MujocoPlant(FlexPlant):
    """A planar :class:`~deformbench.physics.scene.Scene` compiled and ready to step: grippers
    that move in the plane and turn about z.

    Args:
        scene: the built scene (its start shape and grasp give the initial robot positions).

    Attributes:
        dt: the physics step, s. model, data: the plain MjModel / MjData. scene: the scene.
        k: steps taken since the start (or the restored snapshot's count).
        base: whether the grippers are actuated bases (team.dynamics: double_integrator).
        input: what :meth:`apply` takes: "velocity", or "acceleration" (bases under a law that
            outputs accelerations). max_accel: the bases' acceleration limit per axis, m/s^2
            (None: none, or no bases).
    """

    COMMAND, POSE, POSITION = 3, 1, 2  # vx, vy, omega; the yaw theta - theta0; a robot's x, y
    RAW_ONLY = RAW_ONLY  # the module's (see its comment)

    def __init__(self, scene: Scene):
        g = scene.spec.grippers
        self.base = g.actuation == "base"
        self.input = "acceleration" if self.base and g.tracking_gain is None else "velocity"
        self.max_accel = g.max_accel if self.base else None
        self._step_pos = np.zeros((scene.N, 3))  # dt (u_x, u_y, 0): a mocap position's change per step
        self._half_step = np.zeros(scene.N)  # dt omega / 2: the change of half the yaw per step
        super().__init__(scene)
        self._lookup_obstacles()

    def _lookup_obstacles(self) -> None:
        """The moving obstacles (their motions) and their mocap positions (a view of the last
        mocap rows, scene.py's :func:`~deformbench.physics.scene._obstacles`)."""
        m = self.model
        moving = [(k, o) for k, o in enumerate(self.scene.spec.obstacles) if o.motion.moves]
        self._movers = tuple(o.motion for _, o in moving)
        self._obstacle_pos = self._obstacle_buffers = None
        if not moving:
            return
        ids = np.array([m.body_mocapid[m.body(names.obstacle(k)).id] for k, _ in moving])
        if not np.array_equal(ids, np.arange(m.nmocap - len(ids), m.nmocap)):
            raise RuntimeError("moving obstacles must be the last mocap bodies")
        self._obstacle_pos = self.data.mocap_pos[ids[0]:]
        self._obstacle_buffers = {}

    def _obstacles_in(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(the moving obstacles' mocap positions, (n, K, 3) where they are at the end of each of
        the next n steps): a :meth:`schedule` pair."""
        out = self._obstacle_buffers.get(n)
        if out is None:
            out = self._obstacle_buffers[n] = np.repeat(self._obstacle_pos[None], n, axis=0)
        times = (self.k + np.arange(1.0, n + 1.0)) * self.dt
        for j, motion in enumerate(self._movers):
            out[:, j, :2] = motion.at(times)
        return self._obstacle_pos, out

    @property
    def _yaw(self) -> np.ndarray:
        """(N,) yaws theta - theta0 of mocap grippers, rad (a view of the exact pose state)."""
        return self._pose[:, 0]

    def _advanced(self, n: int) -> None:
        if self.mocap and self._turning:
            self._yaw[:] += 2.0 * n * self._half_step

    def _lookup_grippers(self) -> None:
        m, d, N = self.model, self.data, self.N
        bodies = [m.body(names.gripper(i)).id for i in range(N)]
        self._g0 = m.body_pos[bodies].copy()  # (N, 3) reference positions
        if self.mocap:
            ids = m.body_mocapid[bodies]
            if not np.array_equal(ids, np.arange(N)):
                raise RuntimeError("gripper mocap bodies must be the first N mocap bodies")
            self._mpos = d.mocap_pos[:N]  # views into MjData
            self._mpos_xy = self._mpos[:, :2]
            self._mquat = d.mocap_quat[:N]
            return
        joints = [[m.joint(f"{names.gripper(i)}_{dof}") for dof in names.DOFS] for i in range(N)]
        self._gq = np.array([[j.qposadr[0] for j in row] for row in joints])  # (N, 3)
        self._joint_pos = _rows_of(d.qpos, self._gq, "qpos")  # (N, 3) a view: x, y, yaw of each gripper
        self._joint_vel = _rows_of(d.qvel, np.array([[j.dofadr[0] for j in row] for row in joints]), "qvel")
        self._g0_xy = self._g0[:, :2].copy()
        if self.base:
            self._lookup_bases()
            return
        act = np.array([[m.actuator(f"{names.gripper(i)}_{dof}_{kind}").id
                         for kind in ("pos", "vel") for dof in names.DOFS] for i in range(N)])
        if not np.array_equal(act.ravel(), np.arange(6 * N)):
            raise RuntimeError("gripper actuators must come first, six per gripper "
                               "(pos x y yaw, vel x y yaw)")
        self._ctrl = d.ctrl[:6 * N].reshape(N, 6)  # a view: setpoint rates | velocity feed-forward
        self._gact = m.actuator_actadr[act[:, :3]]  # (N, 3) the servos' setpoints in MjData.act
        if np.any(self._gact < 0):
            raise RuntimeError("the gripper servos must be integrator actuators (scene builder change?)")

    def _lookup_bases(self) -> None:
        """The motors of actuated bases: ctrl, their force limits and the slides' velocities."""
        m, d, N = self.model, self.data, self.N
        act = np.array([[m.actuator(f"{names.gripper(i)}_{dof}_motor").id for dof in names.DOFS] for i in range(N)])
        if not np.array_equal(act.ravel(), np.arange(3 * N)):
            raise RuntimeError("the bases' motors must come first, three per gripper (x y yaw)")
        self._ctrl = d.ctrl[:3 * N].reshape(N, 3)  # a view: commanded velocities (or accelerations), turn rate
        self._force = d.actuator_force[:3 * N]  # a view
        limited = m.actuator_forcelimited[:3 * N].astype(bool)
        self._force_limit = np.where(limited, m.actuator_forcerange[:3 * N, 1], np.inf)  # (3 N,) N or N m

    def velocities(self) -> np.ndarray:
        """(N, 2) the actuated bases' velocities, m/s (a new array)."""
        return self._joint_vel[:, :2].copy()

    def at_limit(self) -> bool:
        """Whether some base motor's force (or the hinge's torque) is at its limit in the last step."""
        return bool((np.abs(self._force) >= self._force_limit).any())

    def _lookup_origins(self) -> None:
        """Where the gripper origins sit in :meth:`render_state` rows, and what they add to."""
        if self.mocap:
            self._origin_base = np.zeros((self.N, 3))
            self._origin_col = self._mocap_columns(np.arange(self.N), 3)  # (N, 3)
        else:
            self._origin_base = self._g0.copy()
            self._origin_col = self._gq[:, :2]  # (N, 2) qpos of x, y

    def _place_start(self) -> None:
        m, d, scene = self.model, self.data, self.scene
        mujoco.mj_resetData(m, d)
        start = scene.start
        d.qpos[self._vq] = (start - self._v0)[:, :self._vdim]
        tangent = start[scene.edges[:, 1]] - start[scene.edges[:, 0]]
        yaw = wrap(np.arctan2(tangent[:, 1], tangent[:, 0]) - scene.theta0)
        p = start[list(scene.grasp)]
        self._place_grippers(p, yaw)
        if self._ghost is not None:
            d.mocap_pos[self._ghost, :2] = p[:, :2]
        mujoco.mj_forward(m, d)

    def _place_grippers(self, p: np.ndarray, yaw: np.ndarray) -> None:
        """Put the grippers at rest at ``p`` (N, 3), m, turned by ``yaw`` (N,) from their rest angles, rad."""
        d = self.data
        if self.mocap:
            self._mpos[:, :2] = p[:, :2]
            self._yaw[:] = yaw
            self._write_quat()
            return
        d.qpos[self._gq[:, 0]] = p[:, 0] - self._g0[:, 0]
        d.qpos[self._gq[:, 1]] = p[:, 1] - self._g0[:, 1]
        d.qpos[self._gq[:, 2]] = yaw
        if not self.base:
            d.act[self._gact] = d.qpos[self._gq]  # setpoints where the grippers are
        self._ctrl[:] = 0.0

    def _write_quat(self) -> None:
        self._mquat[:, 0] = np.cos(0.5 * self._yaw)
        self._mquat[:, 3] = np.sin(0.5 * self._yaw)

    def positions(self) -> np.ndarray:
        """(N, 2) gripper positions q_i in the world plane, m (a new array)."""
        if self.mocap:
            return self._mpos[:, :2].copy()
        return self._g0_xy + self._joint_pos[:, :2]

    def apply(self, v: np.ndarray, omega: np.ndarray | None = None) -> None:
        """Hold commands until the next call.

        Args:
            v: (N, 2) gripper velocities, m/s.
            omega: optional (N,) gripper turn rates, rad/s (a sequence or one number); None
                holds the angles.
        """
        v = np.asarray(v, dtype=float)
        if v.shape != (self.N, 2):
            raise ValueError(f"{self.input} commands must have shape ({self.N}, 2), got {v.shape}")
        self._command[:, :2] = v
        self._command[:, 2] = 0.0 if omega is None else omega
        self._hold()
        if self.base:
            self._ctrl[:] = self._command  # tracked (or, accelerations, applied) by the motors
        elif not self.mocap:
            self._ctrl[:, :3] = self._command  # integrated into the setpoints
            self._ctrl[:, 3:] = self._command  # and fed forward

    def _hold(self) -> None:
        """The per-step increments of the held command (what :meth:`schedule` reads for mocap
        grippers; servos and bases integrate their commands in MuJoCo: nothing to hold)."""
        if not self.mocap:
            return
        np.multiply(self._command[:, :2], self.dt, out=self._step_pos[:, :2])
        np.multiply(self._command[:, 2], 0.5 * self.dt, out=self._half_step)
        self._turning = bool(self._command[:, 2].any())

    def schedule(self, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """The inputs of the next n physics steps under the held commands: (target, values)
        pairs, ``target`` an MjData array (a view) and ``values`` (n, *target.shape) what it
        holds at each step (mocap positions, and quaternions while turning; nothing for servo
        grippers, whose inputs stay the same over the period; and the moving obstacles' mocap
        positions).
        ``values`` are buffers of the plant, overwritten by the next call."""
        buf = self._buffers.get(n)
        if buf is None:
            quat = np.zeros((n, self.N, 4))
            buf = self._buffers[n] = (np.arange(1.0, n + 1.0)[:, None, None], np.empty((n, self.N, 3)),
                                      np.empty((n, self.N)), quat, quat[:, :, 0], quat[:, :, 3])
        ramp, out, half, quat, qw, qz = buf
        moved = [self._obstacles_in(n)] if self._movers else []
        if not self.mocap:
            return moved  # the servos integrate their setpoints themselves
        np.multiply(ramp, self._step_pos, out=out)  # (n, N, 3): dt (u_x, u_y, 0) j
        out += self._mpos
        if not self._turning:
            return [(self._mpos, out), *moved]
        np.multiply(ramp[:, :, 0], self._half_step, out=half)
        half += 0.5 * self._yaw  # (n, N): half the gripper yaw at each step
        np.cos(half, out=qw)
        np.sin(half, out=qz)
        return [(self._mpos, out), (self._mquat, quat), *moved]

    def angles(self, wrapped: bool = True) -> np.ndarray:
        """(N,) gripper angles theta_i (the object's tangent angle at the grasp), rad: wrapped to
        (-pi, pi], or (not ``wrapped``) theta0 plus the turns since the start."""
        yaw = self._yaw if self.mocap else self._joint_pos[:, 2]
        return wrap(self.scene.theta0 + yaw) if wrapped else self.scene.theta0 + yaw

    def heading(self) -> np.ndarray:
        """What the orientation law turns: the (N,) gripper angles, unwrapped (theta0 plus the
        turns since the start), rad."""
        return self.angles(wrapped=False)

    @property
    def observables(self) -> dict:
        """Observation key -> the readout that computes it (a new array; :mod:`deformbench.env.task`)."""
        out = {"theta": self.angles, "object": self.vertices, "grasp_force": self.grasp_force,
               "grasp_moment": self.grasp_moment, "strain": self.strain}
        return out | {"velocity": self.velocities} if self.base else out

    def grasp_error(self) -> np.ndarray:
        """(N,) per gripper, the largest distance (m) between a clamped vertex and its grasp point.

        The grasp points are the gripper origin (held vertex) and the neighbour's point turned
        with the gripper, so slips in position and in tangent both show.
        """
        return readout.grasp_error(self._origin(), self._turned(), self.vertices(), self._clamped,
                                   self._offset)

    def _origin(self) -> np.ndarray:
        """(N, 3) gripper origins, m."""
        return np.column_stack([self.positions(), self._g0[:, 2]])

    def _turned(self) -> np.ndarray:
        """(N,) gripper turns since the start (theta - theta0 unwrapped), rad."""
        return (self._yaw if self.mocap else self._joint_pos[:, 2]).copy()

    def grasp_force(self) -> np.ndarray:
        """(N, 2) planar force each gripper exerts on the object, world frame, N."""
        return self.grasp_wrench()[0][:, :2]

    def grasp_moment(self) -> np.ndarray:
        """(N,) moment about z each gripper exerts on the object (about its origin), N m."""
        return self.grasp_wrench()[1][:, 2]

    def _raw_pose(self) -> dict[str, np.ndarray]:
        """The gripper yaws and, for actuated bases, their velocities (N, 2) and the motors' at_limit flag."""
        pose = {"gripper_yaw": self._turned()}
        if self.base:
            pose |= {"velocity": self.velocities(), "at_limit": np.int8(self.at_limit())}
        return pose

    def _origins_of(self, state: np.ndarray) -> np.ndarray:
        """(..., N, 3) the gripper origins, m, of render states (..., S)."""
        origin = np.broadcast_to(self._origin_base, (*state.shape[:-1], self.N, 3)).copy()
        origin[..., :self._origin_col.shape[1]] += state[..., self._origin_col]
        return origin

    def readouts(self, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """What :meth:`sample` derives, from :meth:`raw` records with any leading sample axes.

        theta (..., N) rad; object (..., V, 3) m; grasp_force (..., N, 2) N and grasp_moment
        (..., N) N m, on the object from each gripper; grasp_error (..., N) m; strain
        (..., E); overstretched (...) int8 (see :meth:`overstretched`); bending_energy (...) J
        (rods only).
        """
        state = raw["render_state"]
        error = readout.grasp_error(self._origins_of(state), raw["gripper_yaw"], self._vertices_of(state),
                                    self._clamped, self._offset)
        out = self._object_readouts(raw, error)
        out["grasp_force"], out["grasp_moment"] = out["grasp_force"][..., :2], out["grasp_moment"][..., 2]
        return {"theta": wrap(self.scene.theta0 + raw["gripper_yaw"]), **out}
