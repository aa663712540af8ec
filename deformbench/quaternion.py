"""Unit quaternions q = (w, x, y, z) (MuJoCo's order) for 3D gripper orientations, batched.

Every function takes arrays with any leading axes ``...``. A quaternion q stands for the
rotation R(q) that turns body-frame vectors into world-frame ones; ``multiply(a, b)`` is the
rotation b followed by a, so a gripper turning at a world-frame angular velocity omega for a
time t goes from q to ``multiply(from_rotation_vector(omega * t), q)`` (exact for constant
omega).
"""

from __future__ import annotations

import numpy as np

__all__ = ["IDENTITY", "conjugate", "from_matrix", "from_rotation_vector", "multiply", "to_matrix",
           "to_rotation_vector"]

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) the Hamilton product a b of quaternions (..., 4) (broadcast)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def from_rotation_vector(r: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions of rotation vectors r (..., 3) (axis times angle, rad)."""
    r = np.asarray(r, dtype=float)
    angle = np.sqrt(np.einsum("...i,...i->...", r, r))
    half = 0.5 * angle
    # sin(angle / 2) / angle, with its limit 1/2 (and the next term) at small angles
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(angle > 1e-8, np.sin(half) / np.where(angle > 1e-8, angle, 1.0),
                         0.5 - angle**2 / 48.0)
    return np.concatenate([np.cos(half)[..., None], scale[..., None] * r], axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    """(..., 4) the conjugates (w, -x, -y, -z) of quaternions (..., 4): of a unit one, its inverse."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def to_rotation_vector(q: np.ndarray) -> np.ndarray:
    """(..., 3) the rotation vectors (axis times angle, the angle in [0, pi]) of quaternions
    (..., 4) (normalised first; q and -q are one rotation): the inverse of
    :func:`from_rotation_vector`."""
    q = np.asarray(q, dtype=float)
    q = q * np.where(q[..., :1] < 0.0, -1.0, 1.0) / np.sqrt(np.einsum("...i,...i->...", q, q))[..., None]
    v = q[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    angle = 2.0 * np.arctan2(s, q[..., 0])
    # angle / |v| = angle / sin(angle / 2), with its limit 2 / w at small angles (|v| <= 1e-8:
    # the next term, of order |v|^2, is below the rounding)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-8, angle / np.where(s > 1e-8, s, 1.0), 2.0 / q[..., 0])
    return scale[..., None] * v


def to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of quaternions (..., 4) (normalised first)."""
    q = np.asarray(q, dtype=float)
    q = q / np.sqrt(np.einsum("...i,...i->...", q, q))[..., None]
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def from_matrix(R: np.ndarray) -> np.ndarray:
    """(4,) the unit quaternion (w >= 0) of one rotation matrix R (3, 3) (Shepperd's method:
    from the largest of w, x, y, z, so it is accurate at every angle)."""
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    diag = np.array([t, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(diag))
    big = 0.5 * np.sqrt(1.0 + 2.0 * diag[k] - t)  # the largest component, |q_k|
    f = 0.25 / big
    w = [big, (R[2, 1] - R[1, 2]) * f, (R[0, 2] - R[2, 0]) * f, (R[1, 0] - R[0, 1]) * f]
    x = [(R[2, 1] - R[1, 2]) * f, big, (R[0, 1] + R[1, 0]) * f, (R[0, 2] + R[2, 0]) * f]
    y = [(R[0, 2] - R[2, 0]) * f, (R[0, 1] + R[1, 0]) * f, big, (R[1, 2] + R[2, 1]) * f]
    z = [(R[1, 0] - R[0, 1]) * f, (R[0, 2] + R[2, 0]) * f, (R[1, 2] + R[2, 1]) * f, big]
    q = np.array([w, x, y, z][k])
    return q if q[0] >= 0 else -q
