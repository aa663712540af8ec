"""Object and team measures of a recorded run: gamma_obj and self-intersections.

Both are computed after the loop from recorded arrays, every sample at once (in blocks of rows
whose temporaries stay small), never in the control loop.

gamma_obj (Aranda et al., IEEE Systems Journal 2022, Sec. VI-B) is the project's deformation
gamma (eq. 4 of the seed paper: 1/2 sum_v |x_vo - H r_vo|^2, no division by the number of
points) computed on an object's own nodes instead of the robots:

- the nodes x_v are all V vertices of the object, in their order;
- the reference r_v is the object's rest shape: its vertices at rest in their own, undeformed
  configuration (a rod's straight line, a ring's circle, a sheet's flat square grid), not the
  deformed shape it may start in;
- ``gamma_obj`` fits r onto x with the optimal similarity (scale, rotation, translation:
  :meth:`deformbench.shape.Shape.fit_rows`, eq. 3 in the plane, Umeyama's in 3D), as gamma of
  the team does;
- ``gamma_obj_rigid`` fits a rotation and translation only (the scale fixed at 1, which the
  journal also tried). The optimal rotation of the two fits is the same (the SVD of the
  cross-covariance does not depend on the scale), so with s_h the similarity's scale and
  c_s = sum_v |r_vo|^2 the residual is exactly
  ``gamma_obj_rigid = gamma_obj + c_s (s_h - 1)^2 / 2`` (the cross term vanishes at the
  optimum: trace(R^T sum_v x_vo r_vo^T) = s_h c_s).

A planar object (all its vertices at one height) is fitted in the plane, on x and y: a 3D fit
would admit the half turn about an in-plane axis, a mirror image in the plane. A 3D object is
fitted in 3D.

Self-intersection (:func:`self_intersecting`): a polyline self-intersects when two of its
edges that share no vertex have a point in common. Segments are closed: a vertex lying on a
non-adjacent edge, or two non-adjacent edges overlapping along one line, count (the polygon is
then not simple), as a proper crossing does. Edges that share a vertex (consecutive edges, and
the last and first of a closed loop) are never tested, so a polyline folding back along its own
edge is not counted. The test reads the signs of the float64 orientation determinants
(b - a) x (c - a), a determinant within 1e-10 of |b - a| |c - a| counting as 0 (:data:`COLLINEAR`):
exactly right whenever rounding does not move a sign across that band (always for points on a
grid of binary fractions, such as small integers), and points on one line (a straight row of
particles) are collinear, not decided by rounding. Which polylines are tested:

- the team: the robots in their order, closed (:func:`team_rows`);
- the object's boundary (:class:`ObjectMeasure`): a ring's closed vertex loop, a rod's or
  cable's open polyline end to end, a sheet's or cloth's closed loop of boundary grid vertices;
- a 3D point set (a 3D team, a cable, a cloth) is projected onto its own best-fit plane, the
  least-squares plane through its points (spanned by its two principal axes) at each sample.
  Its own plane, not the team's, so that the object's test needs no team and is defined for a
  team without a plane (two grippers); a set on a line has a projection on a line whatever
  plane holds it, so the choice among those planes does not change the answer.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from deformbench.shape import Shape

__all__ = ["CELLS", "ObjectMeasure", "edge_pairs", "gamma_rows", "planar", "self_intersecting", "team_rows"]

#: Samples x edges^2 pruned at once (:func:`_candidates`): the block's temporaries are a few dozen
#: times this many bytes.
CELLS = 1 << 16


def gamma_rows(shape: Shape, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(gamma (T,), gamma_rigid (T,)), m^2, of T point sets ``points`` (T, V, d) against the
    reference ``shape`` (V points in d dimensions): the residual of the optimal similarity
    (eq. 4) and of the optimal rotation and translation (module docstring)."""
    f = shape.fit_rows(points)
    return f.gamma, f.gamma + 0.5 * shape.c_s * (f.s_h - 1.0) ** 2


def edge_pairs(m: int, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of edges of a polyline of ``m`` vertices that share no vertex, (i (P,), j (P,))
    with i < j; edge k runs from vertex k to k + 1 (the last of a closed loop, m - 1 to 0)."""
    edges = m if closed and m > 2 else max(m - 1, 0)
    i, j = np.triu_indices(edges, 2)
    keep = ~(closed & (i == 0) & (j == edges - 1))
    return i[keep], j[keep]


def planar(points: np.ndarray) -> np.ndarray:
    """(T, M, 2) the coordinates of (T, M, 3) point sets in each one's best-fit plane (the
    leading two principal axes of its centred points); (T, M, 2) sets are returned as they are."""
    if points.shape[-1] == 2:
        return points
    centred = points - points.mean(axis=1, keepdims=True)
    axes = np.linalg.svd(centred, full_matrices=False)[2][:, :2]  # (T, 2, 3)
    return np.einsum("tmk,tak->tma", centred, axes)


#: Orientations within this fraction of |b - a| |c - a| count as 0 (c on line ab): rounding
#: then cannot decide for points that lie on one line (a straight row of particles).
COLLINEAR = 1e-10


def _orientation(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The sign (-1, 0, 1) of (b - a) x (c - a) over (..., 2) points: which side of line ab c is;
    0 within :data:`COLLINEAR` of the largest the cross product can be for those lengths."""
    ab, ac = b - a, c - a
    cross = ab[..., 0] * ac[..., 1] - ab[..., 1] * ac[..., 0]
    scale = np.hypot(ab[..., 0], ab[..., 1]) * np.hypot(ac[..., 0], ac[..., 1])
    return np.where(np.abs(cross) <= COLLINEAR * scale, 0.0, np.sign(cross))


def _overlap(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether the bounding boxes of segments ab and cd (..., 2) meet (for collinear segments:
    whether they share a point)."""
    low = np.maximum(np.minimum(a, b), np.minimum(c, d))
    high = np.minimum(np.maximum(a, b), np.maximum(c, d))
    return np.all(low <= high, axis=-1)


def _meet(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether the closed segments ab and cd, (..., 2) each, share a point."""
    o1, o2 = _orientation(a, b, c), _orientation(a, b, d)
    o3, o4 = _orientation(c, d, a), _orientation(c, d, b)
    collinear = (o1 == 0) & (o2 == 0) & (o3 == 0) & (o4 == 0)  # (a point segment on the other's line too)
    return np.where(collinear, _overlap(a, b, c, d), (o1 * o2 <= 0) & (o3 * o4 <= 0))


#: Edge pairs whose directions make an angle with a sine above this are pruned by their boxes
#: (:func:`_candidates`); nearer to parallel, they are always tested.
PARALLEL = 1e-3


def _row_blocks(rows: int, cells: int) -> Iterator[slice]:
    """Slices of the ``rows`` samples, as many at once as keep (rows, ``cells``) temporaries
    within :data:`CELLS`."""
    step = max(1, CELLS // max(cells, 1))
    return (slice(k, min(k + step, rows)) for k in range(0, rows, step))


def _candidates(p: np.ndarray, nxt: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sample (C,), edge i (C,), edge j (C,)) of the edge pairs of polylines ``p`` (T, M, 2)
    that :func:`_meet` may find meeting, among ``pairs`` (E, E) bool (True at (i, j), i < j:
    the pairs to test; edge k runs from vertex k to ``nxt[k]``): all but those whose bounding
    boxes are more than 2 w = 4 COLLINEAR D / PARALLEL apart along x or y (D the diagonal of
    the sample's bounding box: no two of its points are farther apart) while their directions
    make an angle of sine above PARALLEL.

    None that :func:`_meet` finds meeting is left out. Rounding moves a cross product by a few
    1e-16 of |b - a| |c - a|, far below COLLINEAR's band, so a nonzero orientation has the
    true sign and a zero one puts its point within (1 + 1e-5) COLLINEAR D of the other edge's
    line. A pair _meet accepts is collinear (all four orientations 0: decided on the exact
    boxes), or each edge's ends straddle the other's line (the edges cross: the boxes meet),
    or one edge has an end that near the other's line, where that other edge crosses it or
    itself has an end that near the first's line: with the lines at an angle of sine
    s > PARALLEL, those ends are within (1 + 1e-5) COLLINEAR D / s of the lines' crossing, so
    the edges come within 2.00002 COLLINEAR D / PARALLEL < 2 w of each other (the gap between
    two boxes is a difference of their coordinates, rounded by a fraction of itself, wherever
    the polyline lies). Nearly parallel edges can be accepted that way with a gap of a fraction
    of D (the band decides for nearly collinear edges): they are never pruned."""
    edges = len(pairs)
    a, b = p[:, :edges], p[:, nxt[:edges]]
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]  # (T, E) each
    extent = p.max(axis=1) - p.min(axis=1)  # (T, 2)
    gap = (4 * COLLINEAR / PARALLEL * np.hypot(extent[:, 0], extent[:, 1]))[:, None, None]  # (T, 1, 1): 2 w
    apart = np.zeros((len(p), edges, edges), dtype=bool)
    for low, high in ((np.minimum(ax, bx), np.maximum(ax, bx)), (np.minimum(ay, by), np.maximum(ay, by))):
        beyond = low[:, :, None] - high[:, None, :] > gap  # edge i's box starts past edge j's end
        apart |= beyond | beyond.transpose(0, 2, 1)  # (the rounding of a difference is a fraction of it)
    ex, ey = bx - ax, by - ay
    cross = np.abs(ex[:, :, None] * ey[:, None, :] - ey[:, :, None] * ex[:, None, :])
    length = np.hypot(ex, ey)
    turned = cross > (PARALLEL * length)[:, :, None] * length[:, None, :]  # (T, E, E)
    return np.nonzero(pairs & ~(apart & turned))


def self_intersecting(points: np.ndarray, closed: bool) -> np.ndarray:
    """(T,) bool: whether each of T polylines ``points`` (T, M, 2) or (T, M, 3) (3D sets
    projected by :func:`planar`) self-intersects, closed (vertex M - 1 back to 0) or open; the
    rule is the module docstring's. Each block of samples tests at once the pairs of
    non-adjacent edges that may meet (:func:`_candidates`: the pairs whose boxes are not apart,
    and the nearly parallel ones); the others cannot."""
    points = np.asarray(points, dtype=float)
    rows, m = points.shape[:2]
    i, j = edge_pairs(m, closed)
    out = np.zeros(rows, dtype=bool)
    if not len(i):
        return out
    edges = int(j.max()) + 1  # (the last edge is in a pair whenever any pair is)
    pairs = np.zeros((edges, edges), dtype=bool)
    pairs[i, j] = True
    nxt = (np.arange(m) + 1) % m
    for block in _row_blocks(rows, edges * edges):
        p = planar(points[block])
        t, e, f = _candidates(p, nxt, pairs)
        meet = _meet(p[t, e], p[t, nxt[e]], p[t, f], p[t, nxt[f]])
        out[block.start + t[meet]] = True
    return out


def team_rows(q: np.ndarray) -> np.ndarray:
    """(T,) int8: 1 where the team polygon, the robots in their order and closed, of
    positions q (T, N, d) self-intersects (:func:`self_intersecting`), else 0."""
    return self_intersecting(q, closed=True).astype(np.int8)


class ObjectMeasure:
    """The measures of an object's recorded nodes, for any plant that offers its rest shape
    and boundary.

    Args:
        rest: (V, 3) the object's vertices at rest in its own rest shape, m.
        boundary: (B,) vertex indices of its boundary, in order along it.
        closed: whether the boundary is a loop (ring, sheet, cloth) or open (rod, cable).
        planar: whether the object lies in a plane of constant height (fitted and tested on x, y).
    """

    #: The timeseries keys :meth:`__call__` returns (declared in :mod:`deformbench.timeseries`).
    KEYS = ("gamma_obj", "gamma_obj_rigid", "object_self_intersects")

    def __init__(self, rest: np.ndarray, boundary: np.ndarray, closed: bool, planar: bool):
        self.columns = slice(0, 2) if planar else slice(0, 3)
        self.shape = Shape(np.asarray(rest, dtype=float)[:, self.columns])
        self.boundary = np.asarray(boundary, dtype=np.intp)
        self.closed = bool(closed)

    def __call__(self, nodes: np.ndarray) -> dict[str, np.ndarray]:
        """{key: (T,) values} of :data:`KEYS` for T recorded node sets ``nodes`` (T, V, 3)."""
        x = np.asarray(nodes, dtype=float)[..., self.columns]
        if x.shape[1:] != self.shape.c.shape:
            raise ValueError(f"object nodes of shape {x.shape[1:]} for a rest shape of {self.shape.c.shape}")
        gamma, rigid = gamma_rows(self.shape, x)
        crossed = self_intersecting(x[:, self.boundary], self.closed).astype(np.int8)
        return {"gamma_obj": gamma, "gamma_obj_rigid": rigid, "object_self_intersects": crossed}
