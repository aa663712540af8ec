"""A safety filter for double integrators: the smallest change of an acceleration command that
keeps the team's braking-distance barriers (Herguedas, Aranda, Lopez-Nicolas, Sagues, Mezouar,
ICRA 2022, Sec. IV; "eq." below is that paper's) non-negative.

The robots are double integrators, dP/dt = V, dV/dt = U (eq. 1). For positions P, velocities
V, (N, 2), and a nominal command U_nom, (N, 2), the filter solves (eq. 35)

    min_U sum_i |U_i - U_nom,i|^2  s.t.  |U_i| <= alpha_i  and, for every barrier h_k,
                                         dh_k/dt + gamma_k h_k >= 0  (eq. 28, eps(h) = gamma h).

The acceleration bound is the Euclidean norm |U_i|_2 (a second-order cone), not the paper's
|U_i|_inf: the plant clips each robot's acceleration to that norm (team.dynamics.max_accel,
direction kept), so a command within an inf-norm box could still be clipped and leave the
barrier's guarantee. Braking at alpha_i along any direction is within either bound.

**The barriers.** Each is a distance d between robot i and something j (another robot, an
obstacle's surface, a side of the bounds), with n = grad_p d the unit direction of growing
distance, w the relative velocity of i with respect to j and rho = n . w the rate of d (the
normal component of the relative velocity, eq. 25):

- minimum distance (eq. 27):  h = 2 a (d - D) - rho_c^2,  a = alpha_i + alpha_j (alpha_j = 0
  for an obstacle or a side), D the least distance, rho_c = min(rho - T a, 0);
- maximum distance (eq. 33):  h = 2 a (D - d) - rho_c^2, rho_c = max(rho + T a, 0), for pairs of
  robots, D their largest distance.

rho_c is the closing speed the pair may reach within one control period T of full acceleration
(rho +- T a), where eq. 27 squares rho itself. Two reasons, both measured:

- eq. 27's derivation (eqs. 24-26: the distance covered while braking at a until rho = 0) holds
  for a closing pair; with rho squared, a robot leaving an obstacle fast along a tangent counts
  as unsafe (its rho grows by kappa |w_t|^2, below, which can pass alpha_i, and no bounded
  acceleration keeps h from falling: the program was infeasible with every h >= 2);
- the condition below holds at the start of each period, for a command held over it. With
  rho_c = min(rho, 0), a pair at rest at the bound has no row at all (rho_c = 0), one period of
  the law's full closing acceleration takes it past the bound, and the pair chatters in (h fell
  to -0.6 for two robots meeting head on at dt = 0.01 s). One period ahead, such a pair's row
  already bounds its closing acceleration. The cost is a margin of at most T^2 a / 2 (0.5 mm at
  T = 0.01 s, a = 10 m/s^2) at rest; h >= 0 still means d >= D (eq. 27's safe set or smaller).

rho_c is a C^1 function of the state (its square is), and full braking (n . U_ij = a) keeps a
closing pair's h growing: dh/dt = 2 a (rho - rho_c) = 2 T a^2 > 0.

- robot-robot: d = |P_ij|, P_ij = P_i - P_j, n = P_ij / |P_ij|, w = V_i - V_j; D = D_min
  (``min_distance``) or D_max,ij (``max_distance``);
- robot-obstacle: d the signed distance of P_i from the obstacle's surface
  (:meth:`deformbench.world.Obstacle.normal`), w = V_i - (the obstacle's velocity), D the
  clearance (``clearance``);
- robot-side: each side of the bounds a wall, d the distance of P_i inside it (n the inward
  normal), w = V_i, D the clearance.
- virtual agent-obstacle (Sec. IV-A, eq. 30; ``virtual_agents`` K per edge): the team polygon's
  edges join robots i and j = i + 1 (mod N, closed); K virtual agents sit on each, at
  nu = k / (K + 1), k = 1..K, of the way from P_i to P_j: P_v = (1 - nu) P_i + nu P_j, so
  V_v = (1 - nu) V_i + nu V_j and U_v = (1 - nu) U_i + nu U_j (eq. 30; nu fixed, as
  |P_v - P_i| / |P_j - P_i| is). A virtual agent is a double integrator braking at
  alpha_v = (1 - nu) alpha_i + nu alpha_j (eq. 38; |U_v| <= alpha_v whenever |U_i| <= alpha_i and
  |U_j| <= alpha_j, and U_i = alpha_i e, U_j = alpha_j e give U_v = alpha_v e), kept off every
  obstacle as a robot is: d the signed distance of P_v, w = V_v - (the obstacle's velocity),
  a = alpha_v, D the clearance. Its row is a robot's with U_v for U_i,
  2 rho_c n . ((1 - nu) U_i + nu U_j) <= b: linear in the two robots' accelerations, no new
  variable. (The bounds are convex: the edges stay inside them when the robots do.)

**dh/dt, exactly.** The signed distance's Hessian is kappa (I - n n^T) (kappa = 1 / |P_ij| for a
pair of robots, 1 / |P_i - c| for a circle of centre c, 1 / |P_i - corner| in a box's corner
region, 0 beside a box's side and for a wall), and obstacles translate at piecewise-constant
velocities (their acceleration 0, as W_j = 0 in eq. 23), so with U_ij = U_i - U_j (U_i alone
for an obstacle or a side) and w_t the tangential part of w:

    dd/dt = rho,
    drho/dt = (dn/dt) . w + n . dw/dt = kappa (|w|^2 - rho^2) + n . U_ij = kappa |w_t|^2 + n . U_ij,
    dh/dt = 2 s a rho - 2 rho_c drho/dt,     s = +1 (minimum), -1 (maximum)

(d(rho_c^2)/dt = 2 rho_c drho/dt, rho_c being rho -+ T a or 0). The condition dh/dt + gamma h >= 0 is
then one linear row in U (eqs. 29, 34, 36-39, here with the tangential term that eq. 29 leaves
out):

    2 rho_c n . U_ij <= 2 s a rho - 2 rho_c kappa |w_t|^2 + gamma h.

A pair that cannot close within a period has rho_c = 0: its row bounds nothing while h >= 0.
gamma is ``gain`` for the minimum-distance barriers (the paper: eps = 3 h) and ``stretch_gain``
for the maximum ones (eps' = h'). Coincident robots (|P_ij| below
:data:`~deformbench.control.safety.COINCIDENT` D) take the fixed direction of the velocity
filter's coincident pairs (:class:`~deformbench.control.safety.SafetyFilter`) with kappa = 0.

**What is reported** (:class:`~deformbench.control.safety.Intervention`, as the velocity
filter does; ``change`` and the slack in m/s^2 and barrier units):

- ``ok``: U_nom meets every row and bound already and passes unchanged, bit for bit;
- ``active``: the program's solution, every barrier row and bound met (to 1e-10);
- ``relaxed``: some h < 0 at the measured state, or the program infeasible (the acceleration
  bounds cannot meet every row at once): the least-violation program (an L1 slack on every
  barrier row, the bounds kept, :func:`~deformbench.control.safety.relax`), its total slack > 0
  (U_nom itself, slack 0, when it already meets every row);
- ``fallback``: P, V or U_nom not finite, or the solver failed: every robot brakes, U_i =
  -V_i / max(T, |V_i| / alpha_i) (full braking, or the stop within the period T), slack inf (not
  known to keep every barrier); zeros when V is not finite.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
from scipy import sparse

from deformbench.control.base import per_robot
from deformbench.control.safety import (
    COINCIDENT,
    Intervention,
    SafetyStatus,
    check_virtual_agents,
    relax,
    solve,
    solver_settings,
    virtual_agents_on_edges,
)
from deformbench.world import World

__all__ = ["Barriers", "BarrierFilter"]


class Barriers:
    """The braking-distance barriers of one state: row k is 2 rho_c,k n_k . (w_i,k U_i + w_j,k U_j)
    <= b_k (U_ij = U_i - U_j of a pair: w = (1, -1); U_i of an obstacle or a side: (1, 0); a
    virtual agent's U_v = (1 - nu) U_i + nu U_j, eq. 30: (1 - nu, nu)).

    Attributes:
        h: (K,) the barriers' values at the state.
        i, j: (K,) robot i of each barrier, and robot j (-1: an obstacle or a side).
        coef: (K, 2) 2 rho_c n, the coefficient of the row's acceleration.
        b: (K,) the right-hand side 2 s a rho - 2 rho_c kappa |w_t|^2 + gamma h.
        wi, wj: (K,) the weights of U_i and U_j in the row's acceleration.
    """

    def __init__(self, h, i, j, coef, b, wi, wj):
        self.h, self.i, self.j, self.coef, self.b, self.wi, self.wj = h, i, j, coef, b, wi, wj

    def lhs(self, U: np.ndarray) -> np.ndarray:
        """(K,) 2 rho_c n . (w_i U_i + w_j U_j) for accelerations U, (N, 2)."""
        Uij = U[self.i] * self.wi[:, None] + np.where(self.j[:, None] >= 0, U[self.j] * self.wj[:, None], 0.0)
        return np.einsum("kc,kc->k", self.coef, Uij)


def _barrier(d, n, kappa, w, D, gain, sign, reach, scale, drift):
    """(h, coef, b) of K barriers at distances d (K,), directions n (K, 2), curvatures kappa (K,)
    and relative velocities w (K, 2), with bounds D (K,), gains gamma (K,), each a minimum (sign
    +1: h = 2 a (d - D) - rho_c^2) or a maximum (sign -1: h = 2 a (D - d) - rho_c^2), rho_c the
    closing speed one control period T ahead (the module's docstring), and the rows' constants of
    their braking a (K,): reach = s T a, scale = 2 a s, drift = s a."""
    rho = np.einsum("kc,kc->k", n, w)
    ahead = rho - reach
    closing = np.where(sign * ahead < 0.0, ahead, 0.0)
    h = scale * (d - D) - closing * closing
    tangential = kappa * (np.einsum("kc,kc->k", w, w) - rho * rho)
    return h, 2.0 * closing[:, None] * n, 2.0 * (drift * rho - closing * tangential) + gain * h


def _cones(rows: int, n: int) -> list:
    """The program's cones: ``rows`` barrier rows (non-negative), then (alpha_i, U_i) per robot."""
    return [clarabel.NonnegativeConeT(rows), *(clarabel.SecondOrderConeT(3) for _ in range(n))]


class BarrierFilter:
    """Braking-distance barriers (the module's docstring) on the accelerations of N planar double
    integrators.

    Args:
        n: number of robots N.
        period: the control period T the command is held for, s (the fallback's stop).
        max_accel: alpha_i, m/s^2: one for every robot, or N.
        min_distance: D_min between every pair of robots, m (None: no robot-robot barrier).
        max_distance: D_max,ij, m: a number for every pair, or an (N, N) symmetric array (inf: no
            bound on that pair); None: none.
        world: the obstacles and bounds (None: none).
        clearance: D of the robot-obstacle and robot-side barriers, m (>= 0, given with a world).
        gain: gamma of the minimum-distance barriers, 1/s (> 0).
        stretch_gain: gamma of the maximum-distance barriers, 1/s (> 0).
        virtual_agents: K, the virtual agents on each edge of the team polygon (robots i, i + 1,
            closed), kept ``clearance`` off every obstacle (the module's docstring; 0: none).

    Call ``U = filter(P, U_nom, velocity=V, t=t)`` with (N, 2) arrays and the time t, s (moving
    obstacles); :attr:`last` is the :class:`~deformbench.control.safety.Intervention` of that
    call, :attr:`barriers` its :class:`Barriers` and :meth:`program` its program, as Clarabel
    takes it.
    """

    #: What the filter filters: accelerations (the environment passes it the velocities).
    input = "acceleration"

    def __init__(self, n: int, *, period: float, max_accel, min_distance: float | None = None, max_distance=None,
                 world: World | None = None, clearance: float | None = None, gain: float = 3.0,
                 stretch_gain: float = 1.0, virtual_agents: int = 0):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        for name, value in (("gain", gain), ("stretch_gain", stretch_gain)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number (1/s), got {value!r}")
        if min_distance is not None and not (math.isfinite(min_distance) and min_distance > 0):
            raise ValueError(f"min_distance must be a positive number or None, got {min_distance!r}")
        check_virtual_agents(virtual_agents)
        has_world = world is not None and (world.obstacles or world.bounds is not None)
        if has_world and not (clearance is not None and math.isfinite(clearance) and clearance >= 0):
            raise ValueError(f"a world's barriers need a clearance >= 0, m, got {clearance!r}")
        self.n, self.period, self.dim = n, float(period), 2
        self.alpha = np.broadcast_to(per_robot(max_accel, n, "max_accel"), (n, 1)).reshape(n).astype(float)
        self.min_distance, self.world, self.clearance = min_distance, world if has_world else None, clearance
        self.gain, self.stretch_gain = float(gain), float(stretch_gain)
        i, j = np.triu_indices(n, 1)
        self._pairs = (i, j)
        vertex = 2.0 * np.pi * np.arange(n) / n
        p = np.column_stack([np.cos(vertex), np.sin(vertex)])
        apart = p[i] - p[j]
        self._apart = apart / np.linalg.norm(apart, axis=1, keepdims=True)  # (P, 2) e_ij
        D = None if max_distance is None else np.broadcast_to(np.asarray(max_distance, dtype=float), (n, n))
        if D is not None and (np.any(D[i, j] <= 0) or np.any(np.isnan(D))):
            raise ValueError("max_distance must be positive (inf: no bound on a pair)")
        bounded = np.zeros(len(i), bool) if D is None else np.isfinite(D[i, j])
        self._far = (np.flatnonzero(bounded), None if D is None else D[i, j][bounded])
        among = self.world is not None and self.world.obstacles  # agents only have obstacles to keep off
        self._virtual = virtual_agents_on_edges(n, virtual_agents if among else 0)
        self._settings = solver_settings()
        self._alpha2 = self.alpha**2
        self.last = Intervention(0.0, 0.0)
        self.barriers: Barriers | None = None
        self._structure()

    def _structure(self) -> None:
        """The program's fixed parts, built once: its rows' sparsity (every barrier's robots are
        fixed; only the coefficients change) in one CSC matrix whose numbers each call replaces,
        the cost's identity and the cones."""
        n = self.n
        self._layout()
        i, j = self._rows[:2]
        K, pair = len(i), j >= 0
        rows = np.concatenate([np.repeat(np.arange(K), 2), np.repeat(np.flatnonzero(pair), 2),
                               K + np.arange(3 * n).reshape(n, 3)[:, 1:].reshape(-1)])
        cols = np.concatenate([(2 * i[:, None] + np.arange(2)).reshape(-1),
                               (2 * j[pair][:, None] + np.arange(2)).reshape(-1), np.arange(2 * n)])
        order = sparse.csc_matrix((np.arange(1.0, len(rows) + 1.0), (rows, cols)), shape=(K + 3 * n, 2 * n))
        order.sort_indices()
        self._order, self._pair = order.data.astype(np.intp) - 1, pair
        self._A = sparse.csc_matrix((np.zeros(order.nnz), order.indices, order.indptr), shape=order.shape)
        self._cost = sparse.identity(2 * n, format="csc")
        self._cones = _cones(K, n)
        self._bound_b = np.column_stack([self.alpha, np.zeros((n, 2))]).reshape(-1)
        self._bound_a = np.full(2 * n, -1.0)

    def __getstate__(self) -> dict:
        """Everything but the solver's settings and cones (clarabel objects that do not pickle:
        rebuilt by ``__setstate__``)."""
        state = self.__dict__.copy()
        del state["_settings"], state["_cones"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._settings = solver_settings()
        self._cones = _cones(len(self._pair), self.n)

    # ----------------------------------------------------------------- barriers
    def _layout(self) -> None:
        """Each row's fixed parts, in the order of :meth:`evaluate`: (i, j (-1: an obstacle or a
        side), a, D, gamma, s, w_i, w_j) over the minimum-distance pairs, the maximum-distance
        pairs, each obstacle's robots, each side's robots (the lower x, y sides, then the upper),
        then each obstacle's virtual agents. a = |w_i| alpha_i + |w_j| alpha_j: alpha_i + alpha_j
        for a pair, alpha_i for an obstacle or a side, (1 - nu) alpha_i + nu alpha_j for a virtual
        agent (eq. 38). Also where each group's rows are (:attr:`_places`) and the rows that are
        the same at every state (:attr:`_fixed`: the sides' normals, every kappa 0)."""
        n, (i, j), (far, D_max), (vi, vj, nu) = self.n, self._pairs, self._far, self._virtual
        robots = np.arange(n)
        obstacles = 0 if self.world is None else len(self.world.obstacles)
        sides = 0 if self.world is None or self.world.bounds is None else 4
        groups = []  # (i, j, D, gamma, s, w_i, w_j)
        if self.min_distance is not None:
            groups.append((i, j, np.full(len(i), self.min_distance), self.gain, 1.0, 1.0, -1.0))
        if len(far):
            groups.append((i[far], j[far], D_max, self.stretch_gain, -1.0, 1.0, -1.0))
        for _ in range(obstacles + sides):
            groups.append((robots, np.full(n, -1), np.full(n, self.clearance), self.gain, 1.0, 1.0, 0.0))
        for _ in range(obstacles if len(nu) else 0):
            groups.append((vi, vj, np.full(len(nu), self.clearance), self.gain, 1.0, 1.0 - nu, nu))
        rows = [np.concatenate([np.broadcast_to(np.asarray(g[k], dtype=float if k > 1 else int), (len(g[0]),))
                                for g in groups]) if groups else np.zeros(0, dtype=float if k > 1 else int)
                for k in range(7)]
        i_all, j_all, wi, wj = rows[0], rows[1], rows[5], rows[6]
        a = np.abs(wi) * self.alpha[i_all] + np.where(j_all >= 0, np.abs(wj) * self.alpha[np.maximum(j_all, 0)], 0.0)
        self._rows = (i_all, j_all, a, rows[2], rows[3], rows[4], wi, wj)
        sign = rows[4]
        self._terms = (sign * self.period * a, 2.0 * a * sign, sign * a)  # _barrier's reach, scale, drift
        self._places = self._groups(obstacles, sides)
        normal = np.zeros((len(i_all), 2))
        if sides:
            eye = np.eye(2)
            normal[self._places[3]] = np.repeat(np.concatenate([eye, -eye]), n, axis=0)  # inward, side by side
        self._fixed = (normal, np.zeros(len(i_all)))

    def _groups(self, obstacles: int, sides: int) -> tuple:
        """(near, far, at, sides): the rows of the minimum-distance pairs and of the maximum ones
        (slices, None: none), each obstacle's rows ((N + V,) indices: its robots', then its V
        virtual agents'; a slice without agents), and the sides' rows (a slice of 4 N, None: no
        bounds)."""
        n, pairs, far, agents = self.n, len(self._pairs[0]), len(self._far[0]), len(self._virtual[2])
        start = pairs if self.min_distance is not None else 0
        near = slice(0, start) if self.min_distance is not None else None
        far_rows = slice(start, start + far) if far else None
        robots = start + far  # the first obstacle's first robot row
        virtual = robots + (obstacles + sides) * n
        at = [np.concatenate([robots + k * n + np.arange(n), virtual + k * agents + np.arange(agents)]) if agents
              else slice(robots + k * n, robots + (k + 1) * n) for k in range(obstacles)]
        side_rows = slice(robots + obstacles * n, virtual) if sides else None
        return near, far_rows, at, side_rows

    def virtual_positions(self, q: np.ndarray) -> np.ndarray:
        """The virtual agents' positions (1 - nu) q_i + nu q_j, (V, 2), of positions q, (N, 2)
        (or their velocities, of velocities), edge by edge."""
        vi, vj, nu = self._virtual
        return q[vi] * (1.0 - nu)[:, None] + q[vj] * nu[:, None]

    def evaluate(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> Barriers:
        """Every barrier at positions q and velocities v, (N, 2), at the time t, s."""
        i, j, _, D, gain, sign, wi, wj = self._rows
        if not len(i):
            return Barriers(np.zeros(0), i, j, np.zeros((0, 2)), np.zeros(0), wi, wj)
        near, far, at, sides = self._places
        d, w, (n, kappa) = np.empty(len(i)), np.empty((len(i), 2)), (x.copy() for x in self._fixed)
        if near is not None or far is not None:
            pi, pj = self._pairs
            qij, wij = q[pi] - q[pj], v[pi] - v[pj]
            dij = np.sqrt(np.einsum("pc,pc->p", qij, qij))
            close = dij < COINCIDENT * (self.min_distance or 1.0)
            nij = np.where(close[:, None], self._apart, qij / np.where(close, 1.0, dij)[:, None])
            kij = np.where(close, 0.0, 1.0 / np.where(close, 1.0, dij))
            if near is not None:
                d[near], n[near], kappa[near], w[near] = dij, nij, kij, wij
            if far is not None:
                k = self._far[0]
                d[far], n[far], kappa[far], w[far] = dij[k], nij[k], kij[k], wij[k]
        if at:  # each obstacle's robots and virtual agents at once
            points, velocities = q, v
            if len(self._virtual[2]):
                points = np.concatenate([q, self.virtual_positions(q)])
                velocities = np.concatenate([v, self.virtual_positions(v)])
            for o, rows in zip(self.world.obstacles, at):
                d[rows], n[rows], kappa[rows] = o.normal(points, t)
                w[rows] = velocities - o.motion.velocity_at(t)
        if sides is not None:  # side by side: d of the lower x, y sides, then of the upper
            bounds, walls = self.world.bounds, d[sides].reshape(4, self.n)
            walls[:2], walls[2:] = (q - bounds.lo).T, (bounds.hi - q).T
            w[sides].reshape(4, self.n, 2)[:] = v
        h, coef, b = _barrier(d, n, kappa, w, D, gain, sign, *self._terms)
        return Barriers(h, i, j, coef, b, wi, wj)

    # ----------------------------------------------------------------- filter
    def __call__(self, q: np.ndarray, u_nom: np.ndarray, *, velocity: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The safe accelerations, (N, 2), closest to u_nom, (N, 2), for measured positions q and
        velocities ``velocity``, (N, 2), at the time t, s; :attr:`last` says how."""
        if not (np.isfinite(q).all() and np.isfinite(velocity).all() and np.isfinite(u_nom).all()):
            return self._brake(velocity, u_nom)
        bars = self.barriers = self.evaluate(q, velocity, t)
        x0 = self._nominal = u_nom.reshape(-1).copy()
        inside = bool((bars.h >= 0.0).all())
        if (bars.lhs(u_nom) <= bars.b).all() and (np.einsum("ic,ic->i", u_nom, u_nom) <= self._alpha2).all():
            self.last = Intervention(0.0, 0.0, SafetyStatus.OK if inside else SafetyStatus.RELAXED)
            return u_nom
        A, b, cones = self._program(bars)
        x = solve(self._cost, -x0, A, b, cones, self._settings) if inside else None
        slack, status = 0.0, SafetyStatus.ACTIVE
        if x is None:
            relaxed = relax(x0, A, b, cones, np.arange(len(bars.h)), self._settings)
            if relaxed is None:
                return self._brake(velocity, u_nom)
            (x, slack), status = relaxed, SafetyStatus.RELAXED
        u = x.reshape(q.shape)  # each robot's bound exactly, whatever the tolerance (the plant clips above it)
        norm = np.sqrt(np.einsum("ic,ic->i", u, u))
        over = norm > self.alpha
        if over.any():
            u = u * np.where(over, np.nextafter(self.alpha / np.maximum(norm, 1e-300), 0.0), 1.0)[:, None]
        step = u - u_nom  # max_i |U_i - U_nom,i|, as np.linalg.norm sums it
        self.last = Intervention(float(np.max(np.sqrt(np.add.reduce(step * step, axis=1)))), slack, status)
        return u

    def program(self) -> tuple:
        """The program of the last call that measured the barriers (every call with finite
        inputs), as Clarabel takes it: ``(P, q, A, b, cones, settings)``, min x P x / 2 + q x
        under A x + s = b, s in the cones, x = U flattened (2 N,). P the identity, q = -U_nom,
        A (K + 3 N, 2 N) and b (K + 3 N,) the K barrier rows (non-negative cone), then (alpha_i,
        U_i) in a second-order cone per robot; settings the filter's (gap and feasibility to
        1e-10). Its own copies: the filter's next call changes none of them. A ``relaxed`` call
        solved this program with a slack on every barrier row (module docstring). ValueError
        before the first such call."""
        if self.barriers is None:
            raise ValueError("the filter has no program yet: call it with finite positions, velocities and command")
        A, b, cones = self._program(self.barriers)
        return self._cost.copy(), -self._nominal, A.copy(), b, list(cones), solver_settings()

    def _program(self, bars: Barriers):
        """A (sparse), b and the cones of A U + s = b: the barrier rows (non-negative cone), then
        (alpha_i, U_i) in a second-order cone per robot. A is the filter's one matrix, its numbers
        replaced (the solver copies them; :meth:`program` hands out a copy)."""
        pair = self._pair
        values = np.concatenate([(bars.coef * bars.wi[:, None]).reshape(-1),
                                 (bars.coef[pair] * bars.wj[pair, None]).reshape(-1), self._bound_a])
        self._A.data = values[self._order]
        return self._A, np.concatenate([bars.b, self._bound_b]), self._cones

    def _brake(self, v: np.ndarray, u_nom: np.ndarray) -> np.ndarray:
        """The fallback, (N, 2): every robot brakes, -v_i / max(T, |v_i| / alpha_i) (zeros for a
        non-finite v); slack inf, change max_i |U_i - U_nom,i| (inf for a non-finite U_nom)."""
        if np.all(np.isfinite(v)):
            speed = np.sqrt(np.einsum("ic,ic->i", v, v))
            u = -v / np.maximum(self.period, speed / self.alpha)[:, None]
        else:
            u = np.zeros(v.shape)
        change = float(np.max(np.linalg.norm(u - u_nom, axis=1))) if np.all(np.isfinite(u_nom)) else math.inf
        self.last = Intervention(change, math.inf, SafetyStatus.FALLBACK)
        return u
