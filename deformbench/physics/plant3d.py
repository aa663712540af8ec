"""The 3D MuJoCo plant: grippers that move and turn in space, holding a cloth or a cable.

Commands are held until the next :meth:`SpatialPlant.apply`: velocities v_i, (N, 3) m/s, and
world-frame angular velocities omega_i, (N, 3) rad/s (zero when not given).

- ``mocap`` grippers follow them exactly: each step adds dt v_i to the mocap position and turns
  the mocap quaternion by exp(dt omega_i) (in the world frame; the poses of all n steps of a
  period are computed at once, exactly for constant omega).
- ``position`` grippers are free bodies (gravity compensated) pulled toward a mocap target
  pose that moves as a mocap gripper would, by six Cartesian servos each
  (:func:`deformbench.physics.scene._spatial_gripper`): force kv (v_cmd - v) - kp offset along
  the target's axes, within the force and torque limits, so the object can push back. The
  commanded velocity is fed forward in the target's frame, so steady motion has no lag.

With a pose trajectory (``team.trajectory``, :attr:`SceneSpec.trajectory
<deformbench.config.scene.SceneSpec.trajectory>`, mocap grippers only) the poses come from it
instead: at every physics step the mocap pose is the trajectory's at the step's end time (and at
t = 0 its first pose), and the held commands move nothing (:meth:`SpatialPlant.schedule`).

The gripper's orientation is its rotation since the rest configuration (where every gripper
is world-aligned): :meth:`SpatialPlant.heading` gives it as (N, 4) unit quaternions (w, x, y,
z), what the 3D orientation law (:class:`deformbench.control.orientation.FrameLaw`) turns.
Everything else (stepping, the grasp wrench from the connect rows and the pads' contact
sensors, warnings, snapshots) is :class:`~deformbench.physics.plant.FlexPlant`'s.
"""

from __future__ import annotations

import mujoco
import numpy as np

from deformbench import quaternion, timeseries
from deformbench.physics import readout
from deformbench.physics import scene as names
from deformbench.physics.plant import FlexPlant
from deformbench.physics.scene import AXES, Scene
from deformbench.shape import proper_rotation, rotation

__all__ = ["SpatialPlant", "align"]


def align(rest: np.ndarray, now: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation that turns the offsets ``rest`` (K, 3) into ``now`` (K, 3) best.

    One offset (a cable's tangent): the smallest such rotation (no twist about it). Two or
    more (a cloth's frame): the least-squares rotation (Kabsch, det +1).
    """
    if len(rest) == 1:
        a, b = rest[0] / np.linalg.norm(rest[0]), now[0] / np.linalg.norm(now[0])
        axis = np.cross(a, b)
        sin, cos = np.linalg.norm(axis), float(a @ b)
        if sin < 1e-12:
            if cos > 0:
                return np.eye(3)
            # a half turn about any axis normal to a
            axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
            sin = np.linalg.norm(axis)
        return rotation(axis, float(np.arctan2(sin, cos)))
    return proper_rotation(now.T @ rest)[0]


class SpatialPlant(FlexPlant):
    """A 3D :class:`~deformbench.physics.scene.Scene` (cloth or cable) compiled and ready to step.

    Args:
        scene: the built scene (its start shape and grasp give the initial gripper poses).

    Attributes:
        dt: the physics step, s. model, data: the plain MjModel / MjData. scene: the scene.
        k: steps taken since the start (or the restored snapshot's count).
        ghost_columns: (N, 3) where the ghost markers' positions sit in a render state.
    """

    COMMAND, POSE, POSITION = 6, 4, 3  # v (3), omega (3); the unit quaternion of a mocap gripper or target; x, y, z
    #: Keys of :meth:`raw` that only feed :meth:`readouts`: the 3D raw buffers declared in
    #: :data:`deformbench.timeseries.RAW`.
    RAW_ONLY = timeseries.raw_keys(3)

    def __init__(self, scene: Scene):
        self._step_pos = np.zeros((scene.N, 3))  # dt v: a mocap position's change per step
        self._next_pose = np.zeros((scene.N, 4))  # the orientations after the scheduled steps
        self._track = scene.spec.trajectory  # a PoseTrajectory driving the grippers, or None
        super().__init__(scene)

    # ----------------------------------------------------------------- lookups (once)
    def _lookup_grippers(self) -> None:
        m, d, N = self.model, self.data, self.N
        driven = [names.gripper(i) if self.mocap else names.target_body(i) for i in range(N)]
        if not np.array_equal(m.body_mocapid[[m.body(b).id for b in driven]], np.arange(N)):
            raise RuntimeError("gripper (or target) mocap bodies must be the first N mocap bodies")
        self._mpos = d.mocap_pos[:N]  # views into MjData: the grippers, or the servos' targets
        self._mquat = d.mocap_quat[:N]
        if self.mocap:
            return
        free = np.array([m.joint(names.gripper(i)).id for i in range(N)])
        self._gq = m.jnt_qposadr[free][:, None] + np.arange(7)  # (N, 7) position, quaternion
        act = np.array([[m.actuator(f"{names.gripper(i)}_{a}").id for a in AXES] for i in range(N)])
        if not np.array_equal(act.ravel(), np.arange(6 * N)):
            raise RuntimeError("gripper servos must come first, six per gripper (x y z rx ry rz)")
        self._ctrl = d.ctrl[:6 * N].reshape(N, 6)  # a view: the velocity fed forward

    def _lookup_vertices(self) -> None:
        super()._lookup_vertices()
        m = self.model
        bodies = [m.body(names.vertex(v)).id for v in range(len(self.scene.rest))]
        self._vdof = m.jnt_dofadr[m.body_jntadr[bodies]][:, None] + np.arange(3)  # (V, 3) qvel of x, y, z

    def _lookup_origins(self) -> None:
        """Where the gripper origins and orientations sit in :meth:`render_state` rows."""
        if self.mocap:
            grippers = np.arange(self.N)
            self._origin_col = self._mocap_columns(grippers, 3)  # (N, 3)
            mocap_quat = self.model.nq + 3 * self.model.nmocap  # after every mocap position
            self._quat_col = mocap_quat + 4 * grippers[:, None] + np.arange(4)  # (N, 4)
        else:
            self._origin_col, self._quat_col = self._gq[:, :3], self._gq[:, 3:]

    # ----------------------------------------------------------------- start
    def _place_start(self) -> None:
        m, d, scene = self.model, self.data, self.scene
        mujoco.mj_resetData(m, d)
        start = scene.start
        d.qpos[self._vq] = (start - self._v0)[:, :self._vdim]
        velocity = scene.spec.object.start_velocities()
        if velocity is not None:  # (V, 3) the cable's start velocities, on its vertex slides
            d.qvel[self._vdof] = velocity
        p = start[list(scene.grasp)]
        for i, row in enumerate(self._clamped):
            self._pose[i] = quaternion.from_matrix(align(self._offset[i, 1:], start[row[1:]] - p[i]))
        if self._track is not None:  # the trajectory's first pose
            position, quats = self._track.at(np.zeros(1))
            p = position[0]
            if quats is not None:
                self._pose[:] = quats[0]
        self._mpos[:] = p
        self._mquat[:] = self._pose
        if not self.mocap:
            d.qpos[self._gq[:, :3]] = p
            d.qpos[self._gq[:, 3:]] = self._pose
            self._ctrl[:] = 0.0
        if self._ghost is not None:
            d.mocap_pos[self._ghost] = p
        mujoco.mj_forward(m, d)

    # ----------------------------------------------------------------- Plant protocol
    def positions(self) -> np.ndarray:
        """(N, 3) gripper positions q_i, m (a new array)."""
        if self.mocap:
            return self._mpos.copy()
        return self.data.qpos[self._gq[:, :3]]

    def apply(self, v: np.ndarray, omega: np.ndarray | None = None) -> None:
        """Hold commands until the next call.

        Args:
            v: (N, 3) gripper velocities, m/s.
            omega: optional (N, 3) world-frame angular velocities of the grippers, rad/s; None
                holds their orientations.
        """
        v = np.asarray(v, dtype=float)
        if v.shape != (self.N, 3):
            raise ValueError(f"velocity commands must have shape ({self.N}, 3), got {v.shape}")
        w = np.zeros((self.N, 3)) if omega is None else np.asarray(omega, dtype=float)
        if w.shape != (self.N, 3):
            raise ValueError(f"angular velocities must have shape ({self.N}, 3) (world frame, rad/s), "
                             f"got {w.shape}")
        self._command[:, :3] = v
        self._command[:, 3:] = w
        self._hold()

    def _hold(self) -> None:
        """The per-step increments of the held command (what :meth:`schedule` reads), and the
        servos' feed-forward in their targets' frames."""
        np.multiply(self._command[:, :3], self.dt, out=self._step_pos)
        self._turning = bool(self._command[:, 3:].any())
        if not self.mocap:
            self._ctrl[:] = self._in_target_frame(self._pose[None])[0]

    def _in_target_frame(self, quats: np.ndarray) -> np.ndarray:
        """(n, N, 6) the held (v, omega) in the frames of target orientations ``quats`` (n, N, 4)."""
        R = quaternion.to_matrix(quats)  # (n, N, 3, 3); R^T turns world into target axes
        cmd = self._command.reshape(self.N, 2, 3)
        return np.einsum("...ji,...kj->...ki", R, cmd).reshape(*quats.shape[:-1], 6)

    def schedule(self, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """The inputs of the next n physics steps under the held commands: (target, values)
        pairs, ``target`` an MjData array (a view) and ``values`` (n, *target.shape) what it
        holds at each step: the mocap positions (of the grippers, or the servos' targets), and
        while turning their quaternions (and the servos' feed-forward in the turning frames).
        ``values`` are buffers of the plant, overwritten by the next call. With a pose
        trajectory, the mocap poses at the steps' end times instead (:meth:`_track_poses`)."""
        if self._track is not None:
            position, quats = self._track_poses(self.dt * np.arange(self.k + 1.0, self.k + n + 1.0))
            return [(self._mpos, position)] if quats is None else [(self._mpos, position), (self._mquat, quats)]
        buf = self._buffers.get(n)
        if buf is None:
            buf = self._buffers[n] = (np.arange(1.0, n + 1.0)[:, None, None], np.empty((n, self.N, 3)))
        ramp, out = buf
        np.multiply(ramp, self._step_pos, out=out)  # (n, N, 3): dt v j
        out += self._mpos
        if not self._turning:
            return [(self._mpos, out)]
        turn = quaternion.from_rotation_vector(ramp * self.dt * self._command[:, 3:])  # (n, N, 4)
        quats = quaternion.multiply(turn, self._pose)
        self._next_pose = quats[-1]
        writes = [(self._mpos, out), (self._mquat, quats)]
        if not self.mocap:
            writes.append((self._ctrl, self._in_target_frame(quats)))
        return writes

    def _track_poses(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The trajectory's mocap positions (n, N, 3) and quaternions (n, N, 4) (None without
        rotations) at ``times`` (n,) s; the last quaternions become the exact orientations
        after the steps (what :meth:`_advanced` keeps)."""
        position, quats = self._track.at(times)
        if quats is not None:
            self._next_pose = quats[-1]
            self._turning = True
        return position, quats

    def _advanced(self, n: int) -> None:
        if self._turning:
            self._pose[:] = self._next_pose / np.linalg.norm(self._next_pose, axis=1, keepdims=True)

    # ----------------------------------------------------------------- readouts
    def heading(self) -> np.ndarray:
        """(N, 4) gripper orientations, unit quaternions (w, x, y, z): each gripper's rotation
        since the rest configuration (a new array)."""
        if self.mocap:
            return self._pose.copy()
        q = self.data.qpos[self._gq[:, 3:]]
        return q / np.linalg.norm(q, axis=1, keepdims=True)

    @property
    def observables(self) -> dict:
        """Observation key -> the readout that computes it (a new array; :mod:`deformbench.env.task`):
        orientation (N, 4), object (V, 3), grasp_force (N, 3), grasp_moment (N, 3), strain (E,)."""
        return {"orientation": self.heading, "object": self.vertices, "grasp_force": self.grasp_force,
                "grasp_moment": self.grasp_moment, "strain": self.strain}

    def vertex_velocities(self) -> np.ndarray:
        """(V, 3) the object's vertex velocities, m/s (a new array)."""
        return self.data.qvel[self._vdof]

    def grasp_force(self) -> np.ndarray:
        """(N, 3) force each gripper exerts on the object, world frame, N."""
        return self.grasp_wrench()[0]

    def grasp_moment(self) -> np.ndarray:
        """(N, 3) moment each gripper exerts on the object about its origin, world frame, N m."""
        return self.grasp_wrench()[1]

    def grasp_error(self) -> np.ndarray:
        """(N,) per gripper, the largest distance (m) between a clamped vertex and its grasp
        point (its rest offset turned with the gripper): slips in position and frame show."""
        return readout.frame_error(self.positions(), quaternion.to_matrix(self.heading()), self.vertices(),
                                   self._clamped, self._offset)

    def sag(self) -> float:
        """How far the lowest vertex hangs below the lowest gripper, m (:func:`readout.sag`)."""
        return float(readout.sag(self.vertices(), self.positions()))

    def readouts(self, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """What :meth:`sample` derives, from :meth:`raw` records with any leading sample axes.

        orientation (..., N, 4) unit quaternions; object (..., V, 3) m; grasp_force (..., N, 3)
        N and grasp_moment (..., N, 3) N m, on the object from each gripper (world frame,
        moments about the gripper origin); grasp_error (..., N) m; strain (..., E);
        overstretched (...) int8; sag (...) m; bending_energy (...) J (cable only).
        """
        state = raw["render_state"]
        origin = state[..., self._origin_col]
        quat = state[..., self._quat_col]
        quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
        error = readout.frame_error(origin, quaternion.to_matrix(quat), self._vertices_of(state), self._clamped,
                                    self._offset)
        out = self._object_readouts(raw, error)
        return {"orientation": quat, **out, "sag": readout.sag(out["object"], origin)}
