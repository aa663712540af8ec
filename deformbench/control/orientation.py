"""Gripper orientation law (eq. 31): each gripper turns toward the local chain direction.

d(theta_i)/dt = k_a (theta_i^d - theta_i), with the angle error wrapped to (-pi, pi] and
theta_i^d the direction of q_{i,i-1}/|q_{i,i-1}| + q_{i+1,i}/|q_{i+1,i}| inside the chain,
of q_{10} for the first robot and of q_{N-1,N-2} for the last (q_ij = q_i - q_j).
"""

from __future__ import annotations

import numpy as np

__all__ = ["chain_angles", "desired_orientations", "orientation_rates", "wrap"]


def desired_orientations(q: np.ndarray) -> np.ndarray:
    """(N,) desired gripper angles theta_i^d in (-pi, pi] for chain positions q, (N, 2).

    The direction of the sum of two unit vectors is the mean of their angles, so inside the
    chain theta_i^d = a_{i-1} + wrap(a_i - a_{i-1}) / 2 with a_i the angle of q_{i+1,i}.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2 or q.shape[0] < 2:
        raise ValueError(f"positions q must be an (N, 2) array with N >= 2, got shape {q.shape}")
    return chain_angles(q)


def chain_angles(q: np.ndarray) -> np.ndarray:
    """:func:`desired_orientations` without input checks, for a simulation's inner loop."""
    seg = q[1:] - q[:-1]  # (N-1, 2): q_{i+1,i}
    a = np.arctan2(seg[:, 1], seg[:, 0])
    out = np.empty(len(q))
    out[0], out[-1] = a[0], a[-1]
    out[1:-1] = a[:-1] + 0.5 * wrap(a[1:] - a[:-1])
    return wrap(out)


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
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
    return k * wrap(desired_orientations(q) - theta)
