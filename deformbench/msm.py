"""Meshless Shape Matching (Mueller, Heidelberger, Teschner, Gross, SIGGRAPH 2005): the particle
object the journal successor of the seed paper simulated its sheet and bar with.

A :class:`Body` is V particles with masses m_i and rest positions x0_i (d = 2 or 3). Each step
of h seconds matches the rest shape to the current positions x_i and pulls every particle toward
its goal position g_i (the paper's eqs. 1-3 and Secs. 4.1-4.3):

    q_i = x0_i - x0_cm,  p_i = x_i - x_cm            (cm: the mass-weighted centre)
    A_pq = sum_i m_i p_i q_i^T,  R = the rotation of A_pq's polar decomposition
    rigid:      g_i = R q_i + x_cm
    linear:     A = A_pq A_qq,  A_qq = (sum_i m_i q_i q_i^T)^-1,  A <- A / det(A)^(1/d)
                g_i = (beta A + (1 - beta) R) q_i + x_cm
    quadratic:  q~_i = [q, q^2, cross terms] (2D: [x, y, x^2, y^2, x y]; 3D: 9 terms)
                A~ = A~_pq A~_qq,  A~_pq = sum_i m_i p_i q~_i^T,  A~_qq = (sum_i m_i q~_i q~_i^T)^-1
                g_i = (beta A~ + (1 - beta) [R 0]) q~_i + x_cm
    v_i <- (1 - c h) v_i + alpha (g_i - x_i) / h,   x_i <- x_i + h v_i

with stiffness alpha in [0, 1], the blend beta in [0, 1] and no external force (the plane of
the experiments has no gravity). The damping c, 1/s, is this module's addition (0: the paper's
update exactly): it removes the fraction c h of each particle's carried velocity per step, not
of the shape-matching pull, so alpha = 1 still reaches the goals in one step from rest. The
volume normalisation divides A by |det A|^(1/d) (the paper's det(A) = 1 for the linear mode;
|.| keeps an inverted configuration finite); the quadratic mode is not normalised (the paper
normalises only the linear mode). The polar rotation is proper (det R = +1): in 2D the angle
atan2(a_10 - a_01, a_00 + a_11) of A_pq, in 3D from its SVD with the last axis flipped when
det < 0.

Held particles (:meth:`Body.step`'s ``held``) take given positions and velocities exactly (a
robot's grasp); they still count in the shape match, as every particle of the paper does.
Pure NumPy, vectorised over the particles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MODES", "Body", "bar", "grid_boundary", "polar_rotation", "quadratic_terms", "ring", "sheet"]

#: The deformation modes of the paper: rigid (Sec. 4.1), linear (4.2), quadratic (4.3).
MODES = ("rigid", "linear", "quadratic")


def quadratic_terms(q: np.ndarray) -> np.ndarray:
    """(V, k) the paper's q~ of (V, d) points: 2D [x, y, x^2, y^2, x y] (k = 5); 3D [x, y, z,
    x^2, y^2, z^2, x y, y z, z x] (k = 9)."""
    if q.shape[1] == 2:
        x, y = q.T
        return np.column_stack([x, y, x * x, y * y, x * y])
    x, y, z = q.T
    return np.column_stack([x, y, z, x * x, y * y, z * z, x * y, y * z, z * x])


def polar_rotation(A: np.ndarray) -> np.ndarray:
    """(d, d) the proper rotation R of the polar decomposition A = R S of a (d, d) matrix (the
    rotation nearest to A): 2D in closed form, 3D by SVD (det R = +1)."""
    if A.shape == (2, 2):
        (a, b), (c, e) = A.tolist()
        angle = math.atan2(c - b, a + e)
        cos, sin = math.cos(angle), math.sin(angle)
        return np.array([[cos, -sin], [sin, cos]])
    U, _, Vt = np.linalg.svd(A)
    if np.linalg.det(U @ Vt) < 0:
        U[:, -1] = -U[:, -1]
    return U @ Vt


class _StateRow:
    """One row of a :class:`Body`'s state block as an attribute: reading it gives the row (a
    view), assigning to it copies into the row."""

    def __init__(self, row: int, doc: str):
        self.row, self.__doc__ = row, doc

    def __get__(self, body, owner=None):
        return self if body is None else body._state[self.row]

    def __set__(self, body, value) -> None:
        body._state[self.row] = value


@dataclass(eq=False)
class Body:
    """A shape-matching particle object and its state.

    Args:
        rest: (V, d) rest positions x0, m.
        masses: (V,) particle masses m_i, kg (> 0).
        alpha: stiffness in [0, 1] (1: goals reached in one step).
        beta: blend in [0, 1] of the linear or quadratic fit with the rotation (ignored when rigid).
        mode: one of :data:`MODES`.
        damping: c, 1/s, with c h <= 1 (0: the paper's update).

    Attributes:
        x: (V, d) positions, m; v: (V, d) velocities, m/s (both start at rest in the rest shape).

    ValueError when the rest shape cannot be fitted in ``mode`` (A_qq singular: collinear
    particles for linear, too few or degenerate ones for quadratic).
    """

    rest: np.ndarray
    masses: np.ndarray
    alpha: float
    beta: float = 0.0
    mode: str = "linear"
    damping: float = 0.0

    def __post_init__(self):
        self.rest = np.array(self.rest, dtype=float)
        self.masses = np.array(self.masses, dtype=float)
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        m = self.masses
        self._total = float(m.sum())
        self._q = self.rest - m @ self.rest / self._total  # (V, d) q_i
        basis = self._q if self.mode != "quadratic" else quadratic_terms(self._q)  # (V, k)
        self._mq = m[:, None] * self._q  # (V, d) m_i q_i: A_pq = x^T m q (sum m q = 0)
        # (d + 1, V): its product with x holds A_pq^T and x_cm
        self._weights = np.ascontiguousarray(np.column_stack([self._mq, m / self._total]).T)
        self._mb = m[:, None] * basis  # (V, k) m_i q~_i
        self._basis = basis
        gram = basis.T @ self._mb  # (k, k) sum m q~ q~^T
        if self.mode != "rigid" and np.linalg.cond(gram) > 1e12:
            raise ValueError(f"the {len(m)} particles' rest shape cannot be fitted in {self.mode} mode "
                             "(sum m q q^T is singular: the particles are collinear, or too few)")
        self._aqq = np.linalg.inv(gram)  # (k, k) A_qq
        self._aqq_entries = tuple(self._aqq.ravel().tolist())  # the same, as floats (the planar fit)
        self._goal_basis = np.column_stack([basis, np.ones(len(m))])  # (V, k + 1) [q~_i, 1]: g = it @ M
        #: (3, V, d): the positions x, the velocities v and the step's goals g, one block for one product
        self._state = np.zeros((3, *self.rest.shape))
        self._mix: tuple[tuple, np.ndarray | None] = ((), None)  # ((h, alpha, damping), its (2, 3) update)
        # (held, the flat indices of its particles' x and of their v in the state)
        self._held: tuple[np.ndarray | None, tuple[np.ndarray, np.ndarray] | None] = (None, None)
        self.x = self.rest

    x = _StateRow(0, "(V, d) the particle positions, m (a view: assigning to it copies into the state)")
    v = _StateRow(1, "(V, d) the particle velocities, m/s (a view: assigning to it copies into the state)")

    def reset(self) -> None:
        """Back to the rest shape, at rest (in place: views of x and v stay valid)."""
        self.x[:] = self.rest
        self.v[:] = 0.0

    @property
    def centre(self) -> np.ndarray:
        """(d,) the mass-weighted centre x_cm of the positions, m."""
        return self.masses @ self.x / self._total

    def goals(self) -> np.ndarray:
        """(V, d) the goal positions g_i of the current positions (the module's formulas)."""
        return self._goal_basis @ self._map()

    def _map(self) -> np.ndarray:
        """(k + 1, d) M = [T^T; x_cm] with the goals g_i = T q_i + x_cm = [q_i, 1] M (T q~_i in
        quadratic mode): T (d, k) from the fit of the current positions."""
        d = self.x.shape[1]
        both = np.dot(self._weights, self.x)  # [A_pq^T; x_cm]: A_pq = sum m p q^T = x^T (m q), as sum m q = 0
        if d == 2 and self.mode != "quadratic":
            (a, c), (b, e), (x_cm, y_cm) = both.tolist()
            return self._planar(a, c, b, e, x_cm, y_cm)
        Apq, cm = both[:d].T, both[d]
        return np.concatenate([self._matrix(Apq, cm).T, cm[None]])

    def _matrix(self, Apq: np.ndarray, cm: np.ndarray) -> np.ndarray:
        """(d, k) T of :meth:`_map` from A_pq (d, d) and x_cm (d,), in 3D or quadratic mode."""
        d = self.x.shape[1]
        R = polar_rotation(Apq)
        if self.mode == "rigid":
            return R
        if self.mode == "linear":
            A = Apq @ self._aqq
            return self.beta * abs(np.linalg.det(A)) ** (-1.0 / d) * A + (1.0 - self.beta) * R
        T = self.beta * (((self.x - cm).T @ self._mb) @ self._aqq)  # beta A~_pq A~_qq
        T[:, :d] += (1.0 - self.beta) * R
        return T

    def _planar(self, a: float, c: float, b: float, e: float, x_cm: float, y_cm: float) -> np.ndarray:
        """(3, 2) :meth:`_map` of the rigid or linear mode in the plane from A_pq = [[a, b], [c, e]]
        and x_cm, in scalars (the same formulas; a 2 x 2 in NumPy costs more in calls than in
        arithmetic)."""
        angle = math.atan2(c - b, a + e)
        cos, sin = math.cos(angle), math.sin(angle)
        if self.mode == "rigid":
            return np.array([[cos, sin], [-sin, cos], [x_cm, y_cm]])
        f, g, k, n = self._aqq_entries
        A = (a * f + b * k, a * g + b * n, c * f + e * k, c * g + e * n)  # A_pq A_qq, row by row
        w = self.beta / math.sqrt(abs(A[0] * A[3] - A[1] * A[2]))
        r = 1.0 - self.beta
        return np.array([[w * A[0] + r * cos, w * A[2] + r * sin], [w * A[1] - r * sin, w * A[3] + r * cos],
                         [x_cm, y_cm]])

    def step(self, h: float, held: np.ndarray | None = None, positions: np.ndarray | None = None,
             velocities: np.ndarray | None = None) -> None:
        """One step of h seconds: every particle pulled toward its goal, then the ``held`` (H,)
        particles set to ``positions`` (H, d) with ``velocities`` (H, d) exactly.

        The update of the module docstring in one product: with r = 1 - c h,
        v <- -(alpha / h) x + r v + (alpha / h) g and x <- x + h v = (1 - alpha) x + h r v + alpha g.
        """
        state = self._state
        np.dot(self._goal_basis, self._map(), out=state[2])  # g
        flat = state.reshape(3, -1)
        np.dot(self._update(h), flat, out=flat[:2])  # [x; v] <- U [x; v; g] (np.dot buffers an out that overlaps)
        if held is not None:
            x_at, v_at = self._flat(held)
            state.put(x_at, positions)
            state.put(v_at, velocities)

    def _update(self, h: float) -> np.ndarray:
        """(2, 3) U of :meth:`step` for a step of h seconds (remembered for the last h)."""
        key = (h, self.alpha, self.damping)
        if self._mix[0] != key:
            r = 1.0 - self.damping * h
            self._mix = (key, np.array([[1.0 - self.alpha, h * r, self.alpha], [-self.alpha / h, r, self.alpha / h]]))
        return self._mix[1]

    def _flat(self, held: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The indices, (H d,) each, into the flattened (3 V d,) state of the (H,) ``held``
        particles' positions and of their velocities (remembered for the last ``held`` array given)."""
        if self._held[0] is not held:
            d = self.x.shape[1]
            at = (np.asarray(held)[:, None] * d + np.arange(d)).reshape(-1)
            self._held = (held, (at, at + self.rest.size))
        return self._held[1]


def sheet(side: float, count: int, polygon: np.ndarray | None = None) -> np.ndarray:
    """(V, 2) particles of a sheet: a square grid of ``count`` x ``count`` over ``side`` m,
    centred at 0, row by row (x fastest); with a ``polygon`` (P, 2), the grid of spacing
    side / (count - 1) over the polygon's bounding box, kept inside the polygon (even-odd rule,
    points on an edge kept)."""
    h = side / (count - 1)
    if polygon is None:
        axis = np.linspace(-side / 2, side / 2, count)
        xx, yy = np.meshgrid(axis, axis)
        return np.column_stack([xx.ravel(), yy.ravel()])
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    nx, ny = (np.floor((hi - lo) / h + 1e-9).astype(int) + 1)
    xx, yy = np.meshgrid(lo[0] + h * np.arange(nx), lo[1] + h * np.arange(ny))
    points = np.column_stack([xx.ravel(), yy.ravel()])
    return points[_inside(points, polygon)]


def _inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(V,) whether each of (V, 2) points lies in the (P, 2) polygon or on its boundary."""
    a, b = polygon, np.roll(polygon, -1, axis=0)  # edges a -> b, (P, 2)
    px, py = points[:, :1], points[:, 1:]  # (V, 1): broadcast against the P edges
    crosses = (a[:, 1] > py) != (b[:, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    inside = np.count_nonzero(crosses & (px < x_at), axis=1) % 2 == 1
    edge = b - a
    t = np.clip(((px - a[:, 0]) * edge[:, 0] + (py - a[:, 1]) * edge[:, 1]) / (edge ** 2).sum(axis=1), 0, 1)
    gap = np.hypot(a[:, 0] + t * edge[:, 0] - px, a[:, 1] + t * edge[:, 1] - py)
    return inside | (gap.min(axis=1) < 1e-9 * (1.0 + np.abs(polygon).max()))


def bar(length: float, width: float, count: int, rows: int) -> np.ndarray:
    """(V, 2) particles of a bar along x, centred at 0: ``rows`` rows across ``width`` m of
    ``count`` particles along ``length`` m, row by row."""
    xx, yy = np.meshgrid(np.linspace(-length / 2, length / 2, count),
                         np.linspace(-width / 2, width / 2, rows) if rows > 1 else np.zeros(1))
    return np.column_stack([xx.ravel(), yy.ravel()])


def ring(circumference: float, count: int, rows: int, width: float) -> np.ndarray:
    """(V, 2) particles of a ring centred at 0: ``count`` per row at equal angles from +x,
    counter-clockwise; the first row on the circle of that circumference, a second row (rows = 2)
    ``width`` m inside it, at the same angles."""
    angle = 2 * np.pi * np.arange(count) / count
    radii = circumference / (2 * np.pi) - width * np.arange(rows)
    return np.concatenate([np.column_stack([r * np.cos(angle), r * np.sin(angle)]) for r in radii])


#: The 8 neighbours of a grid cell, counter-clockwise from +x (Moore's neighbourhood).
_MOORE = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


def grid_boundary(points: np.ndarray, spacing) -> np.ndarray:
    """(B,) indices of the particles along the outer boundary of ``points`` (V, 2) that sit on
    a grid of ``spacing`` m, one number or (2,) per axis (a sheet, clipped or not, or a bar of 2
    or more rows), in order,
    counter-clockwise, each once: Moore-neighbour tracing from the lowest, then leftmost,
    particle, stopped when it is about to leave the start the way it first did (Jacob's
    criterion). A particle joined to the rest only at a corner is on the boundary as well.
    """
    cells = np.rint((points - points.min(axis=0)) / spacing).astype(np.int64)
    index = {(int(i), int(j)): k for k, (i, j) in enumerate(cells)}
    start = min(index, key=lambda c: (c[1], c[0]))
    loop, cell, back = [index[start]], start, 4  # came from -x: search from the backtrack onwards
    first_move = None
    while True:
        for turn in range(1, 9):
            d = (back + turn) % 8
            nxt = (cell[0] + _MOORE[d][0], cell[1] + _MOORE[d][1])
            if nxt in index:
                break
        else:
            return np.array(loop, dtype=np.intp)  # a lone particle
        if cell == start and first_move is not None and (d, nxt) == first_move:
            return np.array(loop[:-1], dtype=np.intp)
        if first_move is None:
            first_move = (d, nxt)
        loop.append(index[nxt])
        back, cell = (d + 4) % 8, nxt
