"""Gripper orientation laws: eq. 31 in the plane (:class:`OrientationLaw`: each gripper turns
toward the local chain direction) and its 3D counterpart (:class:`FrameLaw`: each gripper
keeps its start orientation relative to the team's fitted rotation).

d(theta_i)/dt = k_a (theta_i^d - theta_i), with the angle error wrapped to (-pi, pi] and
theta_i^d the direction of q_{i,i-1}/|q_{i,i-1}| + q_{i+1,i}/|q_{i+1,i}| inside the chain,
of q_{10} for the first robot and of q_{N-1,N-2} for the last (q_ij = q_i - q_j).

The law runs at every physics step of a gripper team, so its kernels (:func:`chain_directions`,
:func:`turn_rates`) work on Python floats: a team that carries grippers has a few to a few
dozen robots, where a dozen NumPy calls on arrays that small cost about 4x more than the
arithmetic itself. :func:`desired_orientations` and :func:`orientation_rates` are the checked
array forms of the same kernels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from deformbench import quaternion
from deformbench.shape import rotation_vector

__all__ = ["FrameLaw", "OrientationLaw", "chain_directions", "desired_orientations", "loop_directions",
           "orientation_rates", "turn_rates", "wrap"]


def chain_directions(points: Sequence[Sequence[float]]) -> list[float]:
    """theta_i^d of eq. 31, rad, for a chain of (x, y) points (N >= 2), not wrapped.

    The direction of the sum of two unit vectors is the mean of their angles, so inside the
    chain theta_i^d = a_{i-1} + wrap(a_i - a_{i-1}) / 2 with a_i the angle of q_{i+1,i}.
    """
    a = [math.atan2(y1 - y0, x1 - x0) for (x0, y0), (x1, y1) in zip(points, points[1:])]
    inner = [p + 0.5 * wrap(n - p) for p, n in zip(a, a[1:])]
    return [a[0], *inner, a[-1]]


def loop_directions(points: Sequence[Sequence[float]]) -> list[float]:
    """theta_i^d of eq. 31, rad, for a closed chain of (x, y) points (N >= 2; point N-1
    neighbours point 0), not wrapped: :func:`chain_directions` of the chain with each end's
    neighbour added around it, at those N points (a_i here is the angle of q_{i,i-1})."""
    a = [math.atan2(y1 - y0, x1 - x0) for (x0, y0), (x1, y1) in zip([points[-1], *points[:-1]], points)]
    return [p + 0.5 * wrap(n - p) for p, n in zip(a, [*a[1:], a[0]])]


def turn_rates(directions: Sequence[float], theta: Sequence[float], gain: float) -> list[float]:
    """Angular rates k_a wrap(theta^d_i - theta_i) of eq. 31, rad/s, for one gain k_a."""
    return [gain * wrap(d - t) for d, t in zip(directions, theta)]


def desired_orientations(q: np.ndarray) -> np.ndarray:
    """(N,) desired gripper angles theta_i^d in (-pi, pi] for chain positions q, (N, 2)."""
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2 or q.shape[0] < 2:
        raise ValueError(f"positions q must be an (N, 2) array with N >= 2, got shape {q.shape}")
    return wrap(np.array(chain_directions(q.tolist())))


def wrap(a):
    """Angles, rad, wrapped to (-pi, pi]: a float for a float, an array for an array (any shape).

    A float is wrapped exactly (the IEEE remainder by 2 pi); an array as pi - mod(pi - a, 2 pi),
    which rounds pi - a first (an error up to an ulp of pi, 4e-16 rad), in one vectorised pass.
    """
    if isinstance(a, float):
        w = math.remainder(a, math.tau)
        return math.pi if w == -math.pi else w
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def orientation_rates(q: np.ndarray, theta: np.ndarray, gain) -> np.ndarray:
    """(N,) angular velocities k_a wrap(theta^d - theta) of eq. 31.

    Args:
        q: (N, 2) gripper positions, in chain order.
        theta: (N,) current gripper angles, radians.
        gain: k_a > 0, one number or N of them.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (len(q),):
        raise ValueError(f"theta must have shape ({len(q)},), got {theta.shape}")
    k = np.asarray(gain, dtype=float)
    if not np.all(np.isfinite(k) & (k > 0)) or k.ndim > 1 or (k.ndim == 1 and k.shape != theta.shape):
        raise ValueError(f"orientation gain k_a must be one or N positive numbers, got {gain!r}")
    return k * np.array(turn_rates(desired_orientations(q), theta, 1.0))


class OrientationLaw:
    """Eq. 31 for a team of grippers: ``omega = law(q, theta)``, (N,) rad/s.

    On an open chain (a rod) the targets are the chain directions of the paper. On a closed
    chain (a ring or sheet held around its boundary) robot N-1 neighbours robot 0, and each
    gripper aims at the chain direction plus the angle it had to it at :meth:`reset` (a corner
    grasp keeps its 45 degrees).

    Args:
        gain: k_a > 0, 1/s.
        closed: whether the chain is closed.

    The environment's task owns one (``env.task.orientation``); replace it with any callable
    (q (N, 2), theta (N,)) -> (N,) to turn the grippers differently.
    """

    #: The observation key of what it turns (deformbench.env.policy.ControllerPolicy).
    observes = "theta"

    def __init__(self, gain: float, *, closed: bool = False):
        if not (math.isfinite(gain) and gain > 0):
            raise ValueError(f"orientation gain k_a must be a positive number, got {gain!r}")
        self.gain, self.closed = float(gain), closed
        self._offset: list[float] | None = None

    def _targets(self, xy: list[list[float]]) -> list[float]:
        return loop_directions(xy) if self.closed else chain_directions(xy)

    def reset(self, q: np.ndarray, theta: np.ndarray) -> None:
        """Remember each gripper's angle to its chain direction at the start (closed chains)."""
        if self.closed:
            targets = self._targets(np.asarray(q, dtype=float).tolist())
            self._offset = [wrap(t - d) for t, d in zip(np.asarray(theta).tolist(), targets)]

    def __call__(self, q: np.ndarray, theta: np.ndarray) -> list[float]:
        """(N,) rates k_a wrap(theta^d - theta), rad/s, for positions q (N, 2) and angles theta (N,)."""
        targets = self._targets(q.tolist())
        if not self.closed:
            return turn_rates(targets, theta.tolist(), self.gain)
        if self._offset is None:
            raise RuntimeError("call reset(q, theta) at the start of the episode first")
        return [self.gain * wrap(d + o - t) for d, o, t in zip(targets, self._offset, theta.tolist())]


class FrameLaw:
    """The 3D gripper orientation law: each gripper keeps its start orientation relative to
    the team's fitted rotation R_h, so the grippers turn with the shape.

    With R_i the rotation of gripper i (its quaternion, :meth:`SpatialPlant.heading
    <deformbench.physics.plant3d.SpatialPlant.heading>`) and R_h the rotation of the optimal
    similarity H = s_h R_h of the desired shape onto the positions (Umeyama), :meth:`reset`
    stores each gripper's orientation in the team's frame, B_i = R_h(0)^T R_i(0), and the law
    turns gripper i toward R_i^d = R_h B_i at the world-frame angular velocity

        omega_i = k_a log(R_i^d R_i^T)   (rad/s; log: the rotation vector, angle in [0, pi]),

    which turns R_i about a fixed axis toward R_i^d, the angle error decaying as exp(-k_a t)
    while R_h holds still. In the plane (axis z) this is eq. 31's first-order law with the
    chain direction replaced by the team's fitted angle.

    Args:
        gain: k_a > 0, 1/s.
        shape: the desired geometry c (a 3D :class:`~deformbench.shape.Shape`).
    """

    #: The observation key of what it turns (deformbench.env.policy.ControllerPolicy).
    observes = "orientation"

    def __init__(self, gain: float, shape):
        if not (math.isfinite(gain) and gain > 0):
            raise ValueError(f"orientation gain k_a must be a positive number, got {gain!r}")
        if shape.dim != 3:
            raise ValueError(f"FrameLaw is the 3D orientation law: the shape has d = {shape.dim}; "
                             "use OrientationLaw in the plane")
        self.gain, self.shape = float(gain), shape
        self._body: np.ndarray | None = None

    def _team(self, q: np.ndarray) -> np.ndarray:
        """(3, 3) R_h of positions q (N, 3) (the identity when the fit has no scale)."""
        fit = self.shape.fit(q)
        return fit.H / fit.s_h if fit.s_h > 0.0 else np.eye(3)

    def reset(self, q: np.ndarray, quats: np.ndarray) -> None:
        """Remember each gripper's orientation in the team's frame, B_i = R_h^T R_i."""
        self._body = np.einsum("ji,njk->nik", self._team(q), quaternion.to_matrix(quats))

    def __call__(self, q: np.ndarray, quats: np.ndarray) -> np.ndarray:
        """(N, 3) world-frame angular velocities k_a log(R_h B_i R_i^T), rad/s, for positions
        q (N, 3) and gripper orientations ``quats`` (N, 4), unit quaternions (w, x, y, z)."""
        if self._body is None:
            raise RuntimeError("call reset(q, quats) at the start of the episode first")
        desired = self._team(q) @ self._body  # (N, 3, 3)
        error = desired @ np.swapaxes(quaternion.to_matrix(quats), -1, -2)
        return self.gain * np.array([rotation_vector(e) for e in error])
