"""What a recording's markers say about the object: its length, where each marker sits along it,
the poses of its held ends and the markers' velocities. Every function works on all frames at
once and takes plain arrays, so it applies to simulated markers as well as recorded ones.

The curve through the markers is a chord-length cubic Hermite spline (a Catmull-Rom spline in
the chord-length parametrisation, with Bessel tangents): between consecutive markers P_i and
P_i+1, h_i = |P_i+1 - P_i| apart, it is the cubic that passes through both with the tangents
m_i, m_i+1, where m_i is the derivative, at P_i, of the parabola through P_i-1, P_i, P_i+1 (at
the first and last marker, of the parabola through the first or last three). It is C1, passes
through every marker and reproduces straight lines exactly. Its tangents are second-order
accurate, so its points are within O(h^3) of a smooth curve through the markers; its length
error falls faster, as h^4, on a circle arc and a helix (16x smaller when the markers are twice
as dense: 2.5e-5 of the length for 13 markers on a 143 degree arc;
tests/recordings/test_geometry.py measures both). Each piece's length is integrated
by :data:`NODES`-point Gauss-Legendre quadrature of the speed, far below the spline's own error.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NODES", "PARALLEL", "arc_lengths", "curve", "end_poses", "lengths", "normalised", "tangent_frames",
           "velocities"]

#: Gauss-Legendre nodes per piece of the spline.
NODES = 8
#: A tangent whose component across world z is shorter than this (sin of its angle to z) is
#: taken as parallel to z: its frame is completed with world x instead of z (see tangent_frames).
PARALLEL = 1e-6

_X, _W = np.polynomial.legendre.leggauss(NODES)
_S, _WEIGHTS = (_X + 1) / 2, _W / 2  # nodes and weights on [0, 1]


def _tangents(markers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The chords h (T, M-1) and the spline's unit-speed tangents m (T, M, 3) at the markers."""
    chords = np.diff(markers, axis=1)
    h = np.linalg.norm(chords, axis=2)
    d = chords / h[..., None]  # unit chord directions (T, M-1, 3)
    h0, h1, d0, d1 = h[:, :-1, None], h[:, 1:, None], d[:, :-1], d[:, 1:]
    inner = (h1 * d0 + h0 * d1) / (h0 + h1)
    first = ((2 * h0[:, :1] + h1[:, :1]) * d0[:, :1] - h0[:, :1] * d1[:, :1]) / (h0[:, :1] + h1[:, :1])
    last = ((2 * h1[:, -1:] + h0[:, -1:]) * d1[:, -1:] - h1[:, -1:] * d0[:, -1:]) / (h0[:, -1:] + h1[:, -1:])
    return h, np.concatenate([first, inner, last], axis=1)


def _piece_lengths(markers: np.ndarray) -> np.ndarray:
    """(T, M-1) the arc length of the spline between consecutive markers of ``markers`` (T, M, 3)."""
    h, m = _tangents(markers)
    s = _S[:, None, None, None]  # (NODES, 1, 1, 1) against (T, M-1, 3)
    chord = markers[:, 1:] - markers[:, :-1]
    # d/ds of the Hermite cubic on s in [0, 1]: the basis derivatives against P_i, P_i+1, h m_i, h m_i+1
    speed = (6 * s * (1 - s) * chord + h[..., None] * ((3 * s**2 - 4 * s + 1) * m[:, :-1]
                                                        + (3 * s**2 - 2 * s) * m[:, 1:]))
    return np.tensordot(_WEIGHTS, np.linalg.norm(speed, axis=-1), axes=1)


def arc_lengths(markers: np.ndarray) -> np.ndarray:
    """(T, M) each marker's arc length from marker 0 along the spline of its frame (0 for marker 0).

    Args:
        markers: (T, M, 3) positions, M >= 3, consecutive markers apart.
    """
    pieces = _piece_lengths(np.asarray(markers, dtype=float))
    return np.concatenate([np.zeros((len(pieces), 1)), np.cumsum(pieces, axis=1)], axis=1)


def curve(markers: np.ndarray, per: int) -> np.ndarray:
    """(T, (M-1) per + 1, 3) points of the spline through ``markers`` (T, M, 3): ``per`` points
    a piece at equal steps of its parameter, from each marker on, and the last marker (a
    polyline whose length approaches the spline's as per^-2)."""
    markers = np.asarray(markers, dtype=float)
    h, m = _tangents(markers)
    s = (np.arange(per) / per)[None, None, :, None]  # (1, 1, per, 1) against (T, M-1, per, 3)
    a, b = markers[:, :-1, None], markers[:, 1:, None]
    ma, mb, hh = m[:, :-1, None], m[:, 1:, None], h[:, :, None, None]
    points = ((2 * s**3 - 3 * s**2 + 1) * a + (-2 * s**3 + 3 * s**2) * b
              + hh * ((s**3 - 2 * s**2 + s) * ma + (s**3 - s**2) * mb))
    return np.concatenate([points.reshape(len(markers), -1, 3), markers[:, -1:]], axis=1)


def lengths(markers: np.ndarray) -> np.ndarray:
    """(T,) the object's length in each frame: the spline's arc length from the first marker to
    the last, of ``markers`` (T, M, 3)."""
    return arc_lengths(markers)[:, -1]


def normalised(s: np.ndarray) -> np.ndarray:
    """(T, M) arc lengths ``s`` (T, M) divided by their frame's length: 0 at the first marker,
    1 at the last."""
    return s / s[:, -1:]


def tangent_frames(tangents: np.ndarray) -> np.ndarray:
    """(..., 3, 3) right-handed rotations whose first column is the unit ``tangents`` (..., 3).

    The third column is world z made orthogonal to the tangent (the frame's "up" as close to the
    world's as it can be) and the second is third x first. A tangent within :data:`PARALLEL` of
    +-z has no such z: world x takes its place.
    """
    e1 = tangents / np.linalg.norm(tangents, axis=-1, keepdims=True)
    z = np.broadcast_to([0.0, 0.0, 1.0], e1.shape)
    up = z - e1[..., 2:] * e1
    vertical = np.linalg.norm(up, axis=-1, keepdims=True) < PARALLEL
    up = np.where(vertical, np.broadcast_to([1.0, 0.0, 0.0], e1.shape) - e1[..., :1] * e1, up)
    e3 = up / np.linalg.norm(up, axis=-1, keepdims=True)
    return np.stack([e1, np.cross(e3, e1), e3], axis=-1)


def end_poses(markers: np.ndarray, held) -> tuple[np.ndarray, np.ndarray]:
    """The pose of each held end in every frame.

    Args:
        markers: (T, M, 3) positions.
        held: K (outer, inner) pairs of marker indices (:attr:`Recording.held`).

    Returns:
        positions (K, T, 3): the midpoint of each held pair (the centre of the held section,
        which averages the two markers' noise); rotations (K, T, 3, 3): :func:`tangent_frames` of
        the tangent outer -> inner, which points into the object.
    """
    outer, inner = (np.asarray([pair[i] for pair in held], dtype=int) for i in (0, 1))
    a, b = markers[:, outer].swapaxes(0, 1), markers[:, inner].swapaxes(0, 1)
    return (a + b) / 2, tangent_frames(b - a)


def velocities(t: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """(T, M, 3) marker velocities by finite differences of ``markers`` (T, M, 3) over ``t`` (T,):
    second-order central differences inside (exact for motion quadratic in time, even with uneven
    steps), one-sided first-order ones at the first and last frame."""
    return np.gradient(markers, t, axis=0)


#: A step between frames is a jump when every marker moves at least this many times as far as
#: it does, on average, in the steps before and after: a frame the recorder dropped, the times
#: left even, doubles every marker's step (ratio about 2); motion alone changes the markers'
#: steps unevenly, and doubling all of them at once takes accelerations no held rope has.
JUMP = 1.8


def jumps(markers: np.ndarray, factor: float = JUMP) -> list[tuple[int, float]]:
    """The steps k -> k + 1 of ``markers`` (T, M, 3) where every marker moved at least ``factor``
    times its mean step of k - 1 -> k and k + 1 -> k + 2: (k, the smallest such ratio over the
    markers), in frame order (likely dropped frames; none for T < 4 or a still object)."""
    step = np.linalg.norm(np.diff(markers, axis=0), axis=-1)  # (T - 1, M)
    if len(step) < 3:
        return []
    around = (step[:-2] + step[2:]) / 2  # (T - 3, M) the neighbouring steps of steps 1 .. T - 3
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.min(np.where(around > 0, step[1:-1] / around, 0.0), axis=1)  # (T - 3,)
    return [(int(k) + 1, float(ratio[k])) for k in np.flatnonzero(ratio >= factor)]
