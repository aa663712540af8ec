"""MuJoCo's unicycle bases (team.dynamics: unicycle under simulator: mujoco, docs/dynamics.md).

Each gripper rides a base that rolls along its heading (:func:`deformbench.physics.scene._unicycle`):
an axle body on slides x, y and a heading hinge, whose lateral velocity a stiff damper holds at
zero (the nonholonomic constraint), and the gripper ``offset`` l ahead of the axle on a wrist
hinge. The gripper sits at the offset point p = x + l (cos th, sin th), so the robot position
q (what the law sees and what is recorded) is the gripper's, as in the kinematic unicycle.

A velocity command u of the offset point becomes the base's inputs through the Robotarium's
diffeomorphism and the limits of the kinematic unicycle (:func:`deformbench.dynamics.offset_command`,
:func:`deformbench.dynamics.limit_unicycle`), at the command's heading and held over the
controller period (MuJoCo steps the period in C); the wrist turns at omega - w, so the gripper
turns at the commanded omega.
"""

from __future__ import annotations

import numpy as np

from deformbench import dynamics
from deformbench.control.orientation import wrap
from deformbench.physics import scene as names
from deformbench.physics.plant import MujocoPlant
from deformbench.physics.scene import Scene

__all__ = ["UnicycleBasePlant"]

#: The joints of a unicycle base (x, y, heading) and its wrist, and its motors, in their order.
JOINTS = ("x", "y", "heading", "yaw")
MOTORS = ("forward", "lateral", "heading", "yaw")


class UnicycleBasePlant(MujocoPlant):
    """A planar scene whose grippers ride unicycle bases (module docstring).

    Attributes:
        offset: l, m. input: "velocity" (of the offset points).
    """

    def __init__(self, scene: Scene):
        g = scene.spec.grippers
        self.offset = g.offset
        self._limits = (g.max_turn_rate, g.max_wheel_speed, g.wheel_base)
        self._headings0 = np.array(g.heading0)
        self._clipped = False
        super().__init__(scene)

    def _lookup_grippers(self) -> None:
        m, d, N = self.model, self.data, self.N
        joints = [[m.joint(f"{names.gripper(i)}_{dof}") for dof in JOINTS] for i in range(N)]
        self._gq = np.array([[j.qposadr[0] for j in row] for row in joints])  # (N, 4) x, y, heading, wrist
        self._gv = np.array([[j.dofadr[0] for j in row] for row in joints])  # (N, 4)
        act = np.array([[m.actuator(f"{names.gripper(i)}_{dof}_motor").id for dof in MOTORS] for i in range(N)])
        if not np.array_equal(act.ravel(), np.arange(4 * N)):
            raise RuntimeError("the unicycle bases' motors must come first, four per gripper "
                               "(forward, lateral, heading, wrist)")
        self._ctrl = d.ctrl[:4 * N].reshape(N, 4)  # a view: v, 0, w, omega - w
        self._a0 = m.body_pos[[m.body(f"{names.gripper(i)}_axle").id for i in range(N)]].copy()  # (N, 3)
        self._g0 = self._a0 + np.array([self.offset, 0.0, 0.0])  # the grippers' rest positions

    def _lookup_origins(self) -> None:
        """Nothing to look up: :meth:`_origins_of` computes the offset points."""

    def _place_grippers(self, p: np.ndarray, yaw: np.ndarray) -> None:
        d, th = self.data, self._headings0
        axle = dynamics.offset_point(p[:, :2], th, -self.offset)
        d.qpos[self._gq[:, :2]] = axle - self._a0[:, :2]
        d.qpos[self._gq[:, 2]] = th
        d.qpos[self._gq[:, 3]] = yaw - th  # the gripper's own turn is heading + wrist
        self._ctrl[:] = 0.0
        self._clipped = False

    def base_headings(self) -> np.ndarray:
        """(N,) the bases' headings th, rad (unwrapped, a new array)."""
        return self.data.qpos[self._gq[:, 2]]

    def positions(self) -> np.ndarray:
        """(N, 2) the offset points, where the grippers are, m (a new array)."""
        q = self.data.qpos
        return dynamics.offset_point(self._a0[:, :2] + q[self._gq[:, :2]], q[self._gq[:, 2]], self.offset)

    def velocities(self) -> np.ndarray:
        """(N, 2) the offset points' velocities, m/s: the axle's plus l dth/dt (-sin th, cos th)."""
        q, v = self.data.qpos, self.data.qvel
        th, w = q[self._gq[:, 2]], v[self._gv[:, 2]]
        return v[self._gv[:, :2]] + self.offset * w[:, None] * np.column_stack([-np.sin(th), np.cos(th)])

    def lateral_velocities(self) -> np.ndarray:
        """(N,) each axle's velocity across its heading, m/s (what the nonholonomic constraint holds near 0)."""
        th, v = self.base_headings(), self.data.qvel[self._gv[:, :2]]
        return -np.sin(th) * v[:, 0] + np.cos(th) * v[:, 1]

    def apply(self, v: np.ndarray, omega: np.ndarray | None = None) -> None:
        """Hold the offset points' velocity commands v (N, 2), m/s, and the grippers' turn rates
        omega (N,), rad/s (None: 0), as the bases' forward speeds and turn rates (module docstring)."""
        u = np.asarray(v, dtype=float)
        if u.shape != (self.N, 2):
            raise ValueError(f"velocity commands must have shape ({self.N}, 2), got {u.shape}")
        speed, turn = dynamics.offset_command(u, self.base_headings(), self.offset)
        speed, turn, clipped = dynamics.limit_unicycle(speed, turn, *self._limits)
        self._clipped |= clipped
        self._command[:, :2] = u
        self._command[:, 2] = 0.0 if omega is None else omega
        self._hold()
        self._ctrl[:, 0], self._ctrl[:, 1], self._ctrl[:, 2] = speed, 0.0, turn
        self._ctrl[:, 3] = self._command[:, 2] - turn

    def take_at_limit(self) -> bool:
        """Whether a limit clipped some base's input since the last call (or the start); clears it."""
        clipped, self._clipped = self._clipped, False
        return clipped

    def _turned(self) -> np.ndarray:
        q = self.data.qpos
        return q[self._gq[:, 2]] + q[self._gq[:, 3]]

    def angles(self, wrapped: bool = True) -> np.ndarray:
        """(N,) gripper angles theta_i, rad: theta0 plus heading and wrist turns (wrapped, or not)."""
        theta = self.scene.theta0 + self._turned()
        return wrap(theta) if wrapped else theta

    @property
    def observables(self) -> dict:
        """The planar plant's, the offset points' ``velocity`` (N, 2) and the bases' ``heading`` (N,)."""
        return super().observables | {"velocity": self.velocities, "heading": self.base_headings}

    def _raw_pose(self) -> dict[str, np.ndarray]:
        """The gripper yaws, the bases' headings and whether a limit clipped an input since the last sample."""
        return {"gripper_yaw": self._turned(), "heading": self.base_headings(),
                "at_limit": np.int8(self.take_at_limit())}

    def _origins_of(self, state: np.ndarray) -> np.ndarray:
        axle = self._a0[:, :2] + state[..., self._gq[:, :2]]
        th = state[..., self._gq[:, 2]]
        origin = np.broadcast_to(self._g0, (*state.shape[:-1], self.N, 3)).copy()
        origin[..., 0] = axle[..., 0] + self.offset * np.cos(th)
        origin[..., 1] = axle[..., 1] + self.offset * np.sin(th)
        return origin
