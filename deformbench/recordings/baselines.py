"""The baselines a rope simulator must beat on a recording, and the errors that score them.

A baseline predicts every marker in every frame from what a simulator is also given: frame 0's
markers and the held ends' motion. Issue 24 names two:

- :func:`straight`: each marker on the straight segment between the two held ends' outer
  markers, at its frame-0 normalised arc length (the rope pulled taut);
- :func:`rigid`: frame 0's markers carried rigidly by one held end, its position and tangent
  frame (:func:`deformbench.recordings.geometry.end_poses`) from frame 0 on;

and :func:`translated` is the second without the rotation (frame 0 moved with one end's outer
marker). The scores: :func:`free_error`, the free markers' mean Euclidean distance to the
prediction, and :func:`l1`, DEFORM's metric, the mean absolute per-coordinate error over all
markers and frames.
"""

from __future__ import annotations

import numpy as np

from deformbench.recordings.geometry import arc_lengths, end_poses, normalised

__all__ = ["free_error", "l1", "rigid", "straight", "translated"]


def straight(markers: np.ndarray, held) -> np.ndarray:
    """(T, M, 3) markers on the segment from the first held pair's outer marker to the last's,
    at their frame-0 normalised arc lengths; ``markers`` (T, M, 3), ``held`` (outer, inner) pairs."""
    a, b = markers[:, held[0][0]], markers[:, held[-1][0]]
    u = normalised(arc_lengths(markers[:1]))[0]
    return a[:, None] + u[None, :, None] * (b - a)[:, None]


def rigid(markers: np.ndarray, held, end: int = 0) -> np.ndarray:
    """(T, M, 3) frame 0's markers moved as the held end ``end`` (an index into ``held``) moves:
    x(t) = p(t) + R(t) R(0)^T (x(0) - p(0)) with p, R that end's pose (:func:`end_poses`)."""
    positions, rotations = end_poses(markers, held[end:end + 1])
    p, R = positions[0], rotations[0]
    body = (markers[0] - p[0]) @ R[0]  # frame 0 in the end's frame, (M, 3)
    return p[:, None] + np.einsum("tij,mj->tmi", R, body)


def translated(markers: np.ndarray, held, end: int = 0) -> np.ndarray:
    """(T, M, 3) frame 0's markers moved with the outer marker of held end ``end``, without turning."""
    outer = markers[:, held[end][0]]
    return markers[0][None] + (outer - outer[0])[:, None]


def free_error(predicted: np.ndarray, markers: np.ndarray, free) -> np.ndarray:
    """(T,) the mean Euclidean distance (m) of the ``free`` markers of ``predicted`` (T, M, 3)
    from the recorded ``markers`` (T, M, 3), per frame."""
    free = list(free)
    return np.linalg.norm(predicted[:, free] - markers[:, free], axis=2).mean(axis=1)


def l1(predicted: np.ndarray, markers: np.ndarray) -> float:
    """DEFORM's error (m): the mean absolute difference of every coordinate of every marker in every
    frame between ``predicted`` and ``markers`` (T, M, 3)."""
    return float(np.abs(predicted - markers).mean())
