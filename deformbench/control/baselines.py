"""Formation-control baselines that the deformation-based law is compared against (2D).

All use the same desired geometry {c_i} and a sensing graph given as ``edges`` (pairs (i, j),
undirected, unit weights; the complete graph by default). The laws that fix the scale use
``scale`` s (in the units of s_h, eq. 5); with ``scale=None`` they take the s_h of the first
configuration they see, so every law aims at the same size. That first-seen state is forgotten by
:meth:`~deformbench.control.Controller.reset`.

==================  =====================================================================
name                law (S = quarter turn, L the graph Laplacian)
==================  =====================================================================
displacement        u_i = k sum_j a_ij [(q_j - q_i) - s (c_j - c_i)]
                    (Oh, Park, Ahn, Automatica 2015): orientation and size fixed in the world
distance            u_i = -k sum_j a_ij (|q_ij|^2 - s^2 |c_ij|^2) q_ij
                    (Krick, Broucke, Francis, IJC 2009): rotation free, only locally stable
coordinate_free     u_i = k sum_j a_ij (q_ji - s R c_ji), R = R(alpha) the best rotation of the
                    edges (Aranda, Lopez-Nicolas, Sagues, Zavlanos, Automatica 2015)
affine              u_i = -k sum_j w_ij (q_i - q_j), Omega = [w_ij] PSD of rank N - 3 with
                    Omega [c, 1] = 0 (Zhao, IEEE TAC 2018): converges to an affine image of c
anchored            u_i = k (p_i - q_i), p_i = s R_0 c_io + q_o(0) fixed at the first call
==================  =====================================================================
"""

from __future__ import annotations

import math

import numpy as np

from deformbench.control.base import Controller, register
from deformbench.shape import perp, similarity

__all__ = ["Affine", "Anchored", "CoordinateFree", "Displacement", "Distance", "adjacency"]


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


class _Baseline(Controller):
    """A 2D baseline on a sensing graph with a fixed scale s (first-seen s_h by default)."""

    dims = (2,)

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
            self._s = math.hypot(*self.shape.h(q))
        return self._s


@register("displacement")
class Displacement(_Baseline):
    """Displacement-based consensus: u = -k L (q - s c); only translation is left free."""

    def velocity(self, q, t):
        return self.k * (self.L @ (self._scale(q) * self.shape.c - q))


@register("distance")
class Distance(_Baseline):
    """Distance-based gradient: u_i = -k sum_j a_ij (|q_ij|^2 - s^2 |c_ij|^2) q_ij."""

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

    def velocity(self, q, t):
        s = self._scale(q)
        Lq = self.L @ q  # sum_j a_ij q_ij
        Lc = self.L @ self.shape.c
        # alpha maximises sum over edges of q_jk . R c_jk = 1/2 sum_i (L q)_i . R c_i
        num = float(np.sum(Lq * perp(self.shape.c)))
        den = float(np.sum(Lq * self.shape.c))
        R = similarity(1.0, math.atan2(num, den) if (num or den) else 0.0)
        return self.k * (s * Lc @ R.T - Lq)


@register("affine")
class Affine(_Baseline):
    """Stress-matrix (affine) formation: u = -k Omega q, Omega PSD with kernel span{c_x, c_y, 1}.

    Omega = Q Q^T with Q an orthonormal basis of the complement of span{c_x, c_y, 1}: positive
    semidefinite, rank N - 3, and sum_j w_ij (c_i - c_j) = 0 for every i. Needs N >= 4, a desired
    shape that is not collinear, and the complete graph (stresses on a sparse graph would need a
    semidefinite program). It keeps the centroid; shape converges only to an affine image of c.
    """

    def __init__(self, shape, *, edges=None, **kwargs):
        super().__init__(shape, edges=None, **kwargs)
        n = self.shape.N
        if n < 4:
            raise ValueError(f"the affine law needs N >= 4 robots for a non-trivial stress in 2D, got N = {n}")
        if edges is not None and not np.array_equal(adjacency(n, edges), self.A):
            raise ValueError("the affine law supports only the complete sensing graph: remove controller.edges")
        basis = np.column_stack([self.shape.c_io, np.ones(n)])
        if np.linalg.matrix_rank(basis, tol=1e-9 * math.sqrt(self.shape.c_s)) < 3:
            raise ValueError("the affine law needs a desired shape that is not collinear")
        U, _, _ = np.linalg.svd(basis, full_matrices=True)
        Q = U[:, 3:]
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
            h1, h2 = self.shape.h(q)
            H0 = similarity(self._scale(q), math.atan2(h2, h1) if (h1 or h2) else 0.0)
            self.targets = self.shape.c_io @ H0.T + q.mean(axis=0)  # (N, 2), fixed
        return self.k * (self.targets - q)
