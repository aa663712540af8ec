"""What a physics run measures, from the raw state it records: batched over samples.

Each function takes arrays with any leading sample axes ``...`` (one sample, or T of them) and
the scene's constants, so the plant's live readouts and a run's records after the loop use the
same formulas; a run stores only the raw state per sample (vertices, angles, the grasp
constraints' forces and lever arms) and derives the rest in one vectorised pass at its end.
"""

from __future__ import annotations

import numpy as np

__all__ = ["frame_error", "grasp_error", "overstretched", "pad_wrench", "sag", "strain", "wrench"]


def strain(x: np.ndarray, edges: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(..., E) edge strain |x_a - x_b| / rest - 1 (> 0: stretched).

    Args:
        x: (..., V, 3) vertex positions, m. edges: (E, 2) vertex pairs. rest: (E,) rest lengths, m.
    """
    e = x[..., edges[:, 0], :] - x[..., edges[:, 1], :]
    return np.sqrt(np.einsum("...i,...i->...", e, e)) / rest - 1.0


def grasp_error(origin: np.ndarray, yaw: np.ndarray, x: np.ndarray, clamped: np.ndarray,
                offset: np.ndarray) -> np.ndarray:
    """(..., N) per planar gripper, the largest distance (m) from a clamped vertex to its grasp
    point: :func:`frame_error` with the gripper turned by its yaw about z.

    Args:
        origin: (..., N, 3) gripper origins, m. yaw: (..., N) gripper turns since the start, rad.
        x: (..., V, 3) vertex positions, m. clamped: (N, K) vertices each gripper holds.
        offset: (N, K, 3) those vertices' start offsets from the gripper origin, m.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    zero, one = np.zeros_like(c), np.ones_like(c)
    turn = np.stack([np.stack([c, -s, zero], axis=-1), np.stack([s, c, zero], axis=-1),
                     np.stack([zero, zero, one], axis=-1)], axis=-2)
    return frame_error(origin, turn, x, clamped, offset)


def frame_error(origin: np.ndarray, rotation: np.ndarray, x: np.ndarray, clamped: np.ndarray,
                offset: np.ndarray) -> np.ndarray:
    """(..., N) per gripper, the largest distance (m) from a clamped vertex to its grasp point.

    The grasp points of gripper i are its origin plus its rest offsets ``offset[i]`` turned by
    its rotation since the rest configuration, so slips in position and in the held frame
    (tangent, or the cloth's whole local frame) all show.

    Args:
        origin: (..., N, 3) gripper origins, m. rotation: (..., N, 3, 3) gripper rotations.
        x: (..., V, 3) vertex positions, m. clamped: (N, K) vertices each gripper holds.
        offset: (N, K, 3) those vertices' rest offsets from the gripper origin, m.
    """
    turned = np.einsum("...ij,...kj->...ki", rotation, offset)  # (..., N, K, 3)
    e = x[..., clamped, :] - origin[..., None, :] - turned
    return np.sqrt(np.einsum("...i,...i->...", e, e)).max(axis=-1)


def sag(x: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(...,) how far the object's lowest vertex hangs below the lowest gripper origin, m
    (negative when the whole object is above every gripper).

    Args:
        x: (..., V, 3) vertex positions, m. origin: (..., N, 3) gripper origins, m.
    """
    return origin[..., 2].min(axis=-1) - x[..., 2].min(axis=-1)


def wrench(force: np.ndarray, arm: np.ndarray, contact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force (..., N, 3), N, and moment (..., N, 3), N m, of each gripper on the object.

    Args:
        force: (..., N, K, 3) force of each grasp constraint on its vertex, N.
        arm: (..., N, K, 3) each such vertex minus its gripper's origin, m (moments about it).
        contact: (..., N, 2, 3) force (N) and moment about the gripper's origin (N m) of each
            gripper's contacts with the object (its jaw pads), already summed.
    """
    return (force.sum(axis=-2) + contact[..., 0, :],
            np.cross(arm, force).sum(axis=-2) + contact[..., 1, :])


def pad_wrench(sensor: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(..., N, 2, 3) force (N) and moment about the gripper's origin (N m) of each gripper's
    contacts on the object, from its MuJoCo contact sensor (reduce="netforce").

    Args:
        sensor: (..., N, 10) the sensor's (found, force (3), torque (3), position (3)) rows:
            the net wrench of the gripper's contacts, world frame, at the position.
        origin: (..., N, 3) the gripper origins, m.
    """
    force, torque, at = sensor[..., 1:4], sensor[..., 4:7], sensor[..., 7:10]
    arm = np.where(sensor[..., :1] > 0, at - origin, 0.0)  # a slot without contacts is all zero
    return np.stack([force, torque + np.cross(arm, force)], axis=-2)


def overstretched(strain: np.ndarray, error: np.ndarray, limit: float, error_limit: float) -> np.ndarray:
    """(...,) whether max |edge strain| > ``limit`` or max grasp error > ``error_limit`` (m).

    Args:
        strain: (..., E) edge strains. error: (..., N) grasp errors, m.
    """
    return (np.abs(strain).max(axis=-1) > limit) | (error.max(axis=-1) > error_limit)
