"""Absolute poses as actions (issue 24, "drive by pose"): :class:`PoseActions` wraps an
:class:`~deformbench.env.Environment` so that an action says where each gripper is to be at the
end of the step (a robot log replayed, a planner's waypoints) instead of how fast it moves.

Each action becomes the environment's own velocity action that takes the grippers from their
true poses to the given ones over one controller period T = ``env.control_dt``:

- positions p (N, d): u = (p - q) / T;
- with the orientation handed to the policy (``grippers.orientation: policy``), the gripper
  angles theta (N,) in the plane, turned the short way: omega = wrap(theta - theta_now) / T;
  in 3D the unit quaternions (N, 4) (w, x, y, z) of the grippers' rotations since rest:
  omega = log(q q_now^-1) / T, world frame (:mod:`deformbench.quaternion`).

Point robots (single integrators) and mocap grippers reach the poses exactly (to rounding):
both integrate a held command linearly over the period, and a held turn rate turns a mocap
gripper by exp(T omega). Robots with dynamics track the command (docs/dynamics.md), the speed
limit slows a gripper asked to go farther than max_speed T, and the safety filter may change
the command: the pose is then where that command leads. The experiment file's
``team.trajectory`` (docs/recordings.md) drives grippers by pose from a file instead.
"""

from __future__ import annotations

import dm_env
import numpy as np
from dm_env import specs

from deformbench import quaternion
from deformbench.control.orientation import wrap
from deformbench.errors import ActionError

__all__ = ["PoseActions"]


class PoseActions(dm_env.Environment):
    """``env`` taking absolute poses as actions: (N, d) positions, or, when the experiment hands
    the gripper orientation to the policy, ``{"position": (N, d), "orientation": (N,) angles
    (rad) in the plane or (N, 4) unit quaternions in 3D}``. Observations, rewards and episode
    ends are ``env``'s."""

    def __init__(self, env):
        self.env = env
        self._turns = env.task.turn_by_policy
        self._orientation_shape = (env.N,) if env.dim == 2 else (env.N, 4)

    def reset(self) -> dm_env.TimeStep:
        return self.env.reset()

    def step(self, action) -> dm_env.TimeStep:
        """One controller period toward the poses of ``action`` (see :meth:`velocity`)."""
        return self.env.step(self.velocity(action))

    def velocity(self, action):
        """The environment's velocity action (an (N, d) array, or the dict with the turn rates)
        that brings the grippers from their true poses to those of ``action`` over one step.
        ActionError for an action that does not fit :meth:`action_spec`."""
        position, orientation = self._parts(action)
        plant, T = self.env.plant, self.env.control_dt
        u = (position - plant.positions()) / T
        if not self._turns:
            return u
        if orientation.ndim == 1:  # planar angles, the short way round
            omega = wrap(orientation - plant.heading()) / T
        else:
            omega = quaternion.to_rotation_vector(quaternion.multiply(orientation,
                                                                      quaternion.conjugate(plant.heading()))) / T
        return {"velocity": u, "turn_rate": omega}

    def _parts(self, action) -> tuple[np.ndarray, np.ndarray | None]:
        """(positions (N, d), orientations or None) of ``action``, checked."""
        N, d = self.env.N, self.env.dim
        if self._turns:
            if not isinstance(action, dict) or set(action) != {"position", "orientation"}:
                raise ActionError("this experiment hands the gripper orientation to the policy: a pose action "
                                  f'is {{"position": {(N, d)}, "orientation": {self._orientation_shape}}}; got '
                                  f"{sorted(action) if isinstance(action, dict) else type(action).__name__}")
            return (self._numbers(action["position"], "position", (N, d)),
                    self._numbers(action["orientation"], "orientation", self._orientation_shape))
        return self._numbers(action, "position", (N, d)), None

    @staticmethod
    def _numbers(value, name: str, shape: tuple[int, ...]) -> np.ndarray:
        """``value`` as finite float64 numbers of ``shape``; ActionError naming ``name`` otherwise."""
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ActionError(f"the pose action's {name} must be real numbers of shape {shape}; got "
                              f"{type(value).__name__}") from None
        if a.shape != shape or not np.isfinite(a).all():
            raise ActionError(f"the pose action's {name} must be finite numbers of shape {shape}; got "
                              f"{'shape ' + str(a.shape) if a.shape != shape else 'non-finite numbers'}")
        return a

    def action_spec(self):
        """(N, d) positions, m; with policy orientation a dict adding ``orientation``: (N,)
        angles (rad) in the plane, (N, 4) unit quaternions (w, x, y, z) in 3D."""
        position = specs.Array((self.env.N, self.env.dim), np.float64, name="position")
        if not self._turns:
            return position
        return {"position": position,
                "orientation": specs.Array(self._orientation_shape, np.float64, name="orientation")}

    def observation_spec(self):
        return self.env.observation_spec()

    def reward_spec(self):
        return self.env.reward_spec()

    def discount_spec(self):
        return self.env.discount_spec()

    def close(self) -> None:
        self.env.close()
