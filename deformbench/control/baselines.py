"""Formation-control baselines that the deformation-based law is compared against (2D and 3D).

All use the same desired geometry {c_i}, (N, d) with d = 2 or 3, and a sensing graph given as
``edges`` (pairs (i, j), undirected, unit weights; the complete graph by default). The laws that
fix the scale use ``scale`` s (in the units of s_h, eq. 5); with ``scale=None`` they take the s_h
of the first configuration they see (eq. 3 in 2D, Umeyama's fit in 3D), so every law aims at the
same size. That first-seen state is forgotten by :meth:`~deformbench.control.Controller.reset`.
One code path serves both dimensions: only the optimal similarity (:meth:`Shape.H_of
<deformbench.shape.Shape.H_of>`) differs.

==================  =====================================================================
name                law (L the graph Laplacian, q_ij = q_i - q_j)
==================  =====================================================================
displacement        u_i = k sum_j a_ij [(q_j - q_i) - s (c_j - c_i)]
                    (Oh, Park, Ahn, Automatica 2015): orientation and size fixed in the world
distance            u_i = -k sum_j a_ij (|q_ij|^2 - s^2 |c_ij|^2) q_ij
                    (Krick, Broucke, Francis, IJC 2009): rotation free, only locally stable
coordinate_free     u_i = k sum_j a_ij (q_ji - s R c_ji), R the proper rotation maximising
                    sum over edges of q_ji . R c_ji (Aranda, Lopez-Nicolas, Sagues, Zavlanos,
                    Automatica 2015)
affine              u_i = -k sum_j w_ij (q_i - q_j), Omega = [w_ij] PSD with kernel
                    span{c_io columns, 1} (Zhao, IEEE TAC 2018): converges to an affine
                    image of c
anchored            u_i = k (p_i - q_i), p_i = s R_0 c_io + q_o(0) fixed at the first call
==================  =====================================================================
"""

from __future__ import annotations

import math

import numpy as np

from deformbench.control.base import Controller, register
from deformbench.shape import Shape

__all__ = ["Affine", "Anchored", "CoordinateFree", "Displacement", "Distance", "adjacency", "best_similarity"]


def adjacency(n: int, edges=None) -> np.ndarray:
    """(n, n) symmetric 0/1 adjacency of an undirected sensing graph; complete if edges is None.

    Raises ValueError for indices out of range, self-loops, or a disconnected graph (a team
    split in parts cannot agree on one shape).
    """
    if edges is None:
        return np.ones((n, n)) - np.eye(n)
    A = np.zeros((n, n))
    for edge in edges:
        if len(edge) != 2:
            raise ValueError(f"an edge is a pair of robot indices [i, j], got {edge!r}")
        i, j = (int(e) for e in edge)
        if not (0 <= i < n and 0 <= j < n):
            raise ValueError(f"edge {list(edge)} names a robot outside 0..{n - 1}")
        if i == j:
            raise ValueError(f"edge {list(edge)} joins a robot to itself")
        A[i, j] = A[j, i] = 1.0
    reached, frontier = {0}, [0]
    while frontier:
        i = frontier.pop()
        for j in np.flatnonzero(A[i]):
            if j not in reached:
                reached.add(int(j))
                frontier.append(int(j))
    if len(reached) < n:
        missing = sorted(set(range(n)) - reached)
        raise ValueError(f"the sensing graph is disconnected: robots {missing} are not linked to robot 0")
    return A


def best_similarity(shape: Shape, p: np.ndarray) -> tuple[float, np.ndarray]:
    """(s, R): the similarity s R, R a proper rotation, that best maps c_io onto the rows of p, (N, d).

    R maximises sum_i p_i . R c_io and s = that maximum / c_s: for positions p = q this is the
    fit H = s_h R_h (eq. 3 in 2D, Umeyama in 3D). As sum_i c_io = 0, p need not be centred.
    R = I when s = 0.
    """
    H = shape.H_of(p)
    s = math.hypot(*H[:, 0])
    return s, (H / s if s > 0.0 else np.eye(shape.dim))


class _Baseline(Controller):
    """A baseline on a sensing graph with a fixed scale s (first-seen s_h by default)."""

    def __init__(self, shape, *, edges=None, scale: float | None = None, **kwargs):
        super().__init__(shape, **kwargs)
        self.A = adjacency(self.shape.N, edges)
        self.L = np.diag(self.A.sum(axis=1)) - self.A  # graph Laplacian, (N, N)
        if scale is not None and not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a positive number (the s_h to hold) or None, got {scale!r}")
        self.scale = None if scale is None else float(scale)
        self._s = self.scale

    def reset(self) -> None:
        self._s = self.scale

    def _scale(self, q: np.ndarray) -> float:
        """The scale s: the configured one, else the s_h of the first positions seen."""
        if self._s is None:
            self._s = best_similarity(self.shape, q)[0]
        return self._s


@register("displacement")
class Displacement(_Baseline):
    """Displacement-based consensus: u = -k L (q - s c); only translation is left free."""

    def velocity(self, q, t):
        return self.k * (self.L @ (self._scale(q) * self.shape.c - q))


@register("distance")
class Distance(_Baseline):
    """Distance-based gradient: u_i = -k sum_j a_ij (|q_ij|^2 - s^2 |c_ij|^2) q_ij.

    This is u = -k grad V of V = 1/4 sum over edges of (|q_ij|^2 - s^2 |c_ij|^2)^2.
    """

    def __init__(self, shape, **kwargs):
        super().__init__(shape, **kwargs)
        cij = self.shape.c[:, None, :] - self.shape.c[None, :, :]
        self._c2 = np.sum(cij * cij, axis=-1)  # |c_ij|^2, (N, N)

    def velocity(self, q, t):
        qij = q[:, None, :] - q[None, :, :]
        err = self.A * (np.sum(qij * qij, axis=-1) - self._scale(q) ** 2 * self._c2)
        return -self.k * np.einsum("ij,ijk->ik", err, qij)


@register("coordinate_free")
class CoordinateFree(_Baseline):
    """Rotation-only Procrustes: u_i = k sum_j a_ij (q_ji - s R c_ji), R the best edge rotation.

    On the complete graph this is N k (s R_h c_io - q_io): the paper's law with the scale frozen.
    """

    def __init__(self, shape, **kwargs):
        super().__init__(shape, **kwargs)
        self._Lc = self.L @ self.shape.c  # sum_j a_ij c_ij, (N, d)

    def rotation(self, q: np.ndarray) -> np.ndarray:
        """(d, d) the proper rotation R maximising sum over edges of q_ji . R c_ji for q, (N, d).

        That sum is 1/2 sum_i (L q)_i . R c_io, so R is the rotation of the best similarity of
        c_io onto L q (the closed form of eq. 3 in 2D, Kabsch/Umeyama in 3D).
        """
        return best_similarity(self.shape, self.L @ q)[1]

    def velocity(self, q, t):
        s = self._scale(q)
        return self.k * (s * self._Lc @ self.rotation(q).T - self.L @ q)


@register("affine")
class Affine(_Baseline):
    """Stress-matrix (affine) formation: u = -k Omega q, Omega PSD with kernel span{c_io columns, 1}.

    Omega = Q Q^T with Q an orthonormal basis of the complement of span{c_io columns, 1}: positive
    semidefinite, rank N - r - 1 with r the rank of c_io, and sum_j w_ij (c_i - c_j) = 0 for
    every i. For a 2D shape r = 2 (N >= 4); for a 3D shape r = 3 (N >= 5), or r = 2 when the
    desired shape is planar (a cloth square: N >= 4), whose affine images are then the 3D
    affine maps of that plane (planar, possibly tilted or sheared). Collinear shapes (r = 1) are
    refused. Needs the complete graph (stresses on a sparse graph would need a semidefinite
    program). It keeps the centroid; shape converges only to an affine image of c.
    """

    def __init__(self, shape, *, edges=None, **kwargs):
        super().__init__(shape, edges=None, **kwargs)
        n, c_io = self.shape.N, self.shape.c_io
        if edges is not None and not np.array_equal(adjacency(n, edges), self.A):
            raise ValueError("the affine law supports only the complete sensing graph: remove controller.edges")
        r = int(np.sum(np.linalg.svd(c_io, compute_uv=False) > 1e-9 * math.sqrt(self.shape.c_s)))
        if r < 2:
            raise ValueError("the affine law needs a desired shape that is not collinear")
        if n < r + 2:
            planar = " on a non-coplanar 3D shape (N >= 4 on a planar one)" if r == 3 else ""
            raise ValueError(f"the affine law needs N >= {r + 2} robots for a non-trivial stress{planar}, "
                             f"got N = {n}: add robots or use another law")
        U, _, _ = np.linalg.svd(np.column_stack([c_io, np.ones(n)]), full_matrices=True)
        Q = U[:, r + 1:]
        self.omega = Q @ Q.T  # (N, N) stress matrix

    def velocity(self, q, t):
        return -self.k * (self.omega @ q)


@register("anchored")
class Anchored(_Baseline):
    """Anchored targets: p_i = s R_0 c_io + q_o(0), the optimal similarity at the first call."""

    def __init__(self, shape, **kwargs):
        super().__init__(shape, **kwargs)
        self.targets = None

    def reset(self) -> None:
        super().reset()
        self.targets = None

    def velocity(self, q, t):
        if self.targets is None:
            R0 = best_similarity(self.shape, q)[1]
            self.targets = self._scale(q) * self.shape.c_io @ R0.T + q.mean(axis=0)  # (N, d), fixed
        return self.k * (self.targets - q)
