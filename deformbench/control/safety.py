"""A safety filter for any team law: the smallest change of a command that keeps the team safe.

For measured positions q, (N, d), and a command u_nom, (N, d), held for one control period T,
the filter returns the u closest to u_nom (least squares) under

- **minimum distance** d_min between every pair (collision avoidance), a control-barrier
  constraint on h_ij = |q_ij|^2 - d_min^2 (Ames et al., IEEE TAC 2017; for deformation-based
  control, Herguedas et al., ICRA 2022):  2 q_ij . (u_i - u_j) >= -(rate / T) h_ij;
- **maximum distance** D_ij per pair (so the object is never asked to stretch), exactly at the
  end of the period:  |q_ij + T (u_i - u_j)| <= D_ij;
- **speed**  |u_i| <= v_max,i (one limit for every robot, or one per robot);
- **obstacles and bounds** (a :class:`~deformbench.world.World`): the signed distance d_io of
  robot i from obstacle o's surface (:meth:`~deformbench.world.Obstacle.normal`: its gradient
  n_io), and the distance of robot i inside each side of the bounds (n the inward normal), kept
  at least the clearance D:  n_io . (u_i - v_o) >= -(rate / T) (d_io - D), v_o the obstacle's
  velocity (0 for a side);
- **virtual agents** (``virtual_agents`` K per edge of the team polygon, robots i and j = i + 1
  closed, at nu = k / (K + 1); Herguedas et al. 2022 eq. 30): the point p_v = (1 - nu) q_i +
  nu q_j moves at u_v = (1 - nu) u_i + nu u_j, and is kept off every obstacle by the obstacle
  constraint with p_v, u_v for q_i, u_i: a row linear in u_i and u_j.

Why these keep the bounds for the whole period, not only at its ends (robots move in straight
lines under a held command): along q_ij + tau u_ij, h_ij = |q_ij|^2 - d_min^2 gains
2 tau q_ij . u_ij + tau^2 |u_ij|^2 >= -tau (rate / T) h_ij, so h_ij(tau) >= (1 - rate tau / T)
h_ij >= 0 for rate <= 1; and |q_ij + tau u_ij| is convex in tau, so it stays below D_ij inside
the period when it does at both ends. The signed distance of a convex set (a circle, a box, a
half-plane) is convex, so along the relative straight line it stays above its tangent,
d_io + tau n_io . (u_i - v_o) >= (1 - rate tau / T) (d_io - D) + D >= D (a virtual agent moves
on a straight line too, p_v + tau u_v).

A moving obstacle may make the stop u = 0 unsafe (it approaches a robot at rest faster than the
barrier allows). The filter then solves the least-violation program below from the start; a
command that meets every bound is reported ``active`` (its slack 0), as the program's answer.

The program (a quadratic cost, linear and second-order-cone constraints) is solved by Clarabel
(Goulart and Chen, 2024), an interior-point conic solver. Its solution meets the constraints to
its tolerance; the filter then scales it by the largest lambda in [0, 1] that meets every
constraint exactly in floating point. Since u = 0 is feasible whenever the measured state is
inside its bounds, the command sent is then safe to rounding whatever the solver returned (at
worst, on a solver failure, it is u = 0).

When the measured state is already outside its bounds (noise, a start outside them, a physics
plant pushed by the object) no command may satisfy every constraint: the filter then solves the
program with a slack on each distance constraint (an exact L1 penalty: the least total
violation, the speed limit kept) and reports it (:attr:`Intervention.slack` > 0).

Every call ends in one :class:`SafetyStatus`, held in :attr:`Intervention.status`, with its
code in the run's ``safety_status`` record (:data:`STATUS_CODES`, in order of severity):

- ``ok`` (0): the command passed unchanged, bit for bit (every constraint held already);
- ``active`` (1): the command was changed, and every bound holds over the period;
- ``relaxed`` (2): the measured state was already outside a bound: the command is the
  least-violation program's (u_nom itself when it already meets every constraint, which then
  brings the state back at the barrier's rate);
- ``fallback`` (3): q or u_nom was not finite, or the solver failed: the command is the stop,
  u = 0 (these robots are single integrators), never NaN.

Coincident robots (|q_ij| below :data:`COINCIDENT` d_min) leave the barrier no gradient (2 q_ij
vanishes): the filter then writes the pair's constraint as if it were at the bound d_min along a
fixed direction e_ij = (p_i - p_j) / |p_i - p_j|, where p_k is robot k's vertex of a regular
N-gon in the first two coordinates (p_k = (cos 2 pi k / N, sin 2 pi k / N, 0)): deterministic,
different for different pairs, and consistent, so any number of coincident robots spread apart
(towards their N-gon vertices) instead of stalling.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

from deformbench.control.base import per_robot
from deformbench.world import World

__all__ = ["COINCIDENT", "STATUS_CODES", "Intervention", "SafetyFilter", "SafetyStatus", "check_virtual_agents",
           "relax", "solve", "solver_settings", "virtual_agents_on_edges"]

#: Weight of the L1 slack of the relaxed program, relative to the cost's scale: larger than any
#: constraint multiplier the filter meets, so a feasible program keeps zero slack.
_PENALTY = 1e6
#: A pair closer than this share of d_min counts as coincident: its barrier gradient is taken
#: along the pair's fixed direction (the module's docstring).
COINCIDENT = 1e-6
#: The least-violation program's total slack at or below which it met every bound (the solver's
#: tolerance): a command for a state inside its bounds is then ``active``, its slack 0.
_FEASIBLE = 1e-9
#: Clarabel's statuses whose solution the filter uses (any other is a solver failure).
_SOLVED = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)


class SafetyStatus(enum.StrEnum):
    """How one filter call ended (the module's docstring); a ``str``, written as its value."""

    OK = "ok"
    ACTIVE = "active"
    RELAXED = "relaxed"
    FALLBACK = "fallback"

    @property
    def code(self) -> int:
        """Its int8 code in the ``safety_status`` record (:data:`STATUS_CODES`)."""
        return STATUS_CODES[self]


#: Status -> code of the ``safety_status`` record, in order of severity (a sample keeps the most
#: severe status of the control periods since the previous sample).
STATUS_CODES = {status: code for code, status in enumerate(SafetyStatus)}


@dataclass(frozen=True)
class Intervention:
    """What the filter did to one command.

    Attributes:
        change: max_i |u_i - u_nom,i|, m/s (0: the command passed unchanged; inf for a
            non-finite u_nom).
        slack: the total violation the relaxed program had to allow (0: every bound holds; > 0:
            the measured state was outside its bounds and no command could keep all of them;
            inf: on a fallback whose stop is not known to keep every bound).
        status: the :class:`SafetyStatus` of the call.
    """

    change: float
    slack: float
    status: SafetyStatus = SafetyStatus.OK


class SafetyFilter:
    """Minimum and maximum inter-robot distances and a speed limit on the command of any law.

    Args:
        n: number of robots N. dim: space dimension d (2 or 3).
        period: the control period T the command is held for, s.
        min_distance: d_min, m, for every pair (None: no minimum).
        max_distance: D_ij, m: a number for every pair, or an (N, N) symmetric array (inf: no
            bound on that pair); None: no maximum.
        max_speed: speed limit v_max,i, m/s: one number for every robot, or N (one per robot);
            None: none.
        rate: the barrier's rate as a fraction of 1 / T, in (0, 1] (1: a pair may close all its
            remaining margin within one period).
        world: planar obstacles and bounds to keep every robot ``clearance`` m off (None: none).
        clearance: D, m, of the obstacle and side constraints (>= 0).
        virtual_agents: K, the virtual agents on each edge of the team polygon kept ``clearance``
            off every obstacle (the module's docstring; 0: none).

    Call ``u = filter(q, u_nom, t=t)`` with (N, d) arrays and the time t, s (moving obstacles);
    :attr:`last` is the :class:`Intervention` of that call.
    """

    #: What the filter filters: velocity commands (:class:`~deformbench.control.barrier.BarrierFilter`
    #: filters accelerations).
    input = "velocity"

    def __init__(self, n: int, dim: int, *, period: float, min_distance: float | None = None,
                 max_distance=None, max_speed: float | np.ndarray | None = None, rate: float = 0.5,
                 world: World | None = None, clearance: float = 0.0, virtual_agents: int = 0):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        if not (0.0 < rate <= 1.0):
            raise ValueError(f"rate must be in (0, 1], got {rate!r}")
        if min_distance is not None and not (math.isfinite(min_distance) and min_distance > 0):
            raise ValueError(f"min_distance must be a positive number or None, got {min_distance!r}")
        if world is not None and (dim != 2 or not (math.isfinite(clearance) and clearance >= 0)):
            raise ValueError(f"a world is planar and needs a clearance >= 0, m: got dim {dim}, clearance {clearance!r}")
        self.n, self.dim, self.period, self.rate = n, dim, float(period), float(rate)
        has_world = world is not None and (world.obstacles or world.bounds is not None)
        self.world, self.clearance = world if has_world else None, float(clearance)
        check_virtual_agents(virtual_agents)
        agents = virtual_agents_on_edges(n, virtual_agents if self.world is not None and self.world.obstacles else 0)
        #: (N + V, N) the robots' and the virtual agents' weights on the robots (None: no agent)
        self._mix = None if not len(agents[2]) else np.vstack([np.eye(n), _weights(n, *agents)])
        self.min_distance = min_distance
        self.max_speed = None if max_speed is None else per_robot(max_speed, n, "max_speed")
        #: (N,) v_max,i of every robot (None: no limit)
        self._speed = None if max_speed is None else np.broadcast_to(self.max_speed, (n, 1)).reshape(n)
        i, j = np.triu_indices(n, 1)
        self._pairs = (i, j)
        vertex = 2.0 * np.pi * np.arange(n) / n
        p = np.zeros((n, dim))
        p[:, 0], p[:, 1] = np.cos(vertex), np.sin(vertex)
        apart = p[i] - p[j]
        self._apart = apart / np.linalg.norm(apart, axis=1, keepdims=True)  # (P, d) e_ij
        D = None if max_distance is None else np.broadcast_to(np.asarray(max_distance, dtype=float), (n, n))
        if D is not None and (np.any(D[i, j] <= 0) or np.any(np.isnan(D))):
            raise ValueError("max_distance must be positive (inf: no bound on a pair)")
        bounded = np.zeros(len(i), bool) if D is None else np.isfinite(D[i, j])
        self._far = (i[bounded], j[bounded], None if D is None else D[i, j][bounded])
        self._settings = solver_settings()
        self.last = Intervention(0.0, 0.0)

    def __getstate__(self) -> dict:
        """Everything but the solver's settings (a clarabel object that does not pickle: rebuilt
        by ``__setstate__``), so a filter pickles and deep-copies with its environment."""
        state = self.__dict__.copy()
        del state["_settings"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._settings = solver_settings()

    # ----------------------------------------------------------------- constraints
    def _gradient_pairs(self, qij: np.ndarray) -> np.ndarray:
        """q_ij, (P, d), with each coincident pair's (|q_ij| < COINCIDENT d_min) replaced by
        d_min e_ij: the direction the barrier pushes that pair apart along."""
        close = np.einsum("pk,pk->p", qij, qij) < (COINCIDENT * self.min_distance) ** 2
        return np.where(close[:, None], self.min_distance * self._apart, qij)

    def _points(self, x: np.ndarray) -> np.ndarray:
        """The robots' rows of x, (N, d), then the virtual agents' (V, d) blends of them (x alone
        without virtual agents): positions of positions, velocities of velocities."""
        return x if self._mix is None else self._mix @ x

    def _world_rows(self, q: np.ndarray, t: float):
        """(point (R,), n (R, d), rhs (R,)) of the obstacle and side constraints n . u_point >=
        -rhs, rhs = (rate / T) (d - D) - n . v_o: each obstacle's (its robots, then its virtual
        agents: points N.., :meth:`_points`), then each side's robots (the lower x, y sides, then
        the upper)."""
        robots, normals, rhs = [], [], []
        k = self.rate / self.period
        points = self._points(q)
        for o in self.world.obstacles:
            d_io, n_io, _ = o.normal(points, t)
            robots.append(np.arange(len(points)))
            normals.append(n_io)
            rhs.append(k * (d_io - self.clearance) - n_io @ o.motion.velocity_at(t))
        bounds = self.world.bounds
        if bounds is not None:
            eye = np.eye(2)
            robots.append(np.tile(np.arange(self.n), 4))
            normals.append(np.repeat(np.concatenate([eye, -eye]), self.n, axis=0))
            rhs.append(k * (np.concatenate([q - bounds.lo, bounds.hi - q], axis=1).T.reshape(-1) - self.clearance))
        return np.concatenate(robots), np.concatenate(normals), np.concatenate(rhs)

    def _program(self, q: np.ndarray, t: float):
        """The constraints A u + s = b, s in the cones, for u flattened to (N d,): (A dense,
        b, cones, rows of the distance constraints that may take a slack)."""
        n, d, T = self.n, self.dim, self.period
        A, b, cones, soft = [], [], [], []
        if self.min_distance is not None:  # 2 q_ij . u_ij >= -(rate / T) h_ij, as A u <= b
            i, j = self._pairs
            qij = q[i] - q[j]
            A.append(_pair_rows(n, d, i, j, -2.0 * self._gradient_pairs(qij)))
            b.append((self.rate / T) * (np.einsum("pk,pk->p", qij, qij) - self.min_distance**2))
            cones.append(clarabel.NonnegativeConeT(len(i)))
            soft.extend(range(len(i)))
        if self.world is not None:  # -n_io . u_i <= (rate / T) (d_io - D) - n_io . v_o
            robot, n_io, rhs = self._world_rows(q, t)
            rows = _pair_rows(len(self._points(q)), d, robot, None, -n_io)
            A.append(rows if self._mix is None else rows @ np.kron(self._mix, np.eye(d)))
            b.append(rhs)
            cones.append(clarabel.NonnegativeConeT(len(robot)))
            soft.extend(sum(len(x) for x in b[:-1]) + np.arange(len(robot)))
        i, j, D = self._far
        if len(i):  # (D_ij, q_ij + T u_ij) in a second-order cone per pair
            rows = np.zeros((len(i), d + 1, n * d))
            rows[:, 1:] = _pair_rows(n, d, np.repeat(i, d), np.repeat(j, d),
                                     np.tile(-T * np.eye(d), (len(i), 1))).reshape(len(i), d, n * d)
            start = sum(len(x) for x in b)
            A.append(rows.reshape(-1, n * d))
            b.append(np.concatenate([D[:, None], q[i] - q[j]], axis=1).reshape(-1))
            cones.extend(clarabel.SecondOrderConeT(d + 1) for _ in range(len(i)))
            soft.extend(start + (d + 1) * np.arange(len(i)))  # the slack widens the cone: D + s
        if self._speed is not None:  # (v_max,i, u_i) in a second-order cone per robot
            rows = np.zeros((n, d + 1, n * d))
            rows[:, 1:] = -np.eye(n * d).reshape(n, d, n * d)
            A.append(rows.reshape(-1, n * d))
            b.append(np.concatenate([self._speed[:, None], np.zeros((n, d))], axis=1).reshape(-1))
            cones.extend(clarabel.SecondOrderConeT(d + 1) for _ in range(n))
        return np.concatenate(A), np.concatenate(b), cones, np.array(soft, dtype=int)

    # ----------------------------------------------------------------- filter
    def __call__(self, q: np.ndarray, u_nom: np.ndarray, *, t: float = 0.0) -> np.ndarray:
        """The safe command, (N, d), closest to u_nom, (N, d), for measured positions q, (N, d),
        at the time t, s (moving obstacles); :attr:`last` says how (its status: the module's
        docstring)."""
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(u_nom))):
            return self._stop(q, u_nom, t)
        inside = self._within_bounds(q, t)
        if self._inside(q, u_nom, t) >= 1.0:  # every constraint holds already: unchanged
            self.last = Intervention(0.0, 0.0, SafetyStatus.OK if inside else SafetyStatus.RELAXED)
            return u_nom
        A, b, cones, soft = self._program(q, t)
        x0 = u_nom.reshape(-1)
        if inside and self._stop_safe(q, t):  # u = 0 is feasible: the solver's answer, scaled inside exactly
            x = solve(sparse.identity(x0.size, format="csc"), -x0, A, b, cones, self._settings)
            if x is None:
                return self._stop(q, u_nom, t)
            u = x.reshape(q.shape)
            u, slack, status = self._inside(q, u, t) * u, 0.0, SafetyStatus.ACTIVE
        else:  # no command may meet every bound (or a moving obstacle makes the stop unsafe): the least violation
            relaxed = relax(x0, A, b, cones, soft, self._settings)
            if relaxed is None:
                return self._stop(q, u_nom, t)
            x, slack = relaxed
            u = x.reshape(q.shape)
            status = SafetyStatus.RELAXED
            if inside and slack <= _FEASIBLE:  # the stop was unsafe, not the state: every bound holds
                slack, status = 0.0, SafetyStatus.ACTIVE
            if self._speed is not None:  # each robot's speed limit exactly, whatever the tolerance
                speed = np.linalg.norm(u, axis=1)
                u = u * np.minimum(1.0, self._speed / np.maximum(speed, 1e-300))[:, None]
        self.last = Intervention(float(np.max(np.linalg.norm(u - u_nom, axis=1))), slack, status)
        return u

    def _stop(self, q: np.ndarray, u_nom: np.ndarray, t: float) -> np.ndarray:
        """The fallback: u = 0, (N, d). Its slack is 0 when the stop keeps every bound (finite q
        within them, no obstacle approaching too fast), inf otherwise; its change max_i |u_nom,i|
        (inf for a non-finite u_nom)."""
        kept = bool(np.all(np.isfinite(q))) and self._within_bounds(q, t) and self._stop_safe(q, t)
        change = float(np.max(np.linalg.norm(u_nom, axis=1))) if np.all(np.isfinite(u_nom)) else math.inf
        self.last = Intervention(change, 0.0 if kept else math.inf, SafetyStatus.FALLBACK)
        return np.zeros(q.shape)

    def _stop_safe(self, q: np.ndarray, t: float) -> bool:
        """Whether u = 0 meets the obstacle rows at the time t (a moving obstacle may approach a
        robot at rest faster than the barrier allows); True without a world."""
        return self.world is None or bool(np.all(self._world_rows(q, t)[2] >= 0.0))

    def _within_bounds(self, q: np.ndarray, t: float) -> bool:
        """Whether the positions q meet the distance bounds (the pairs', the obstacles' and the
        sides' at the time t)."""
        if self.world is not None:
            d = [o.signed_distance(self._points(q), t) for o in self.world.obstacles]
            if self.world.bounds is not None:
                d.append(np.concatenate([q - self.world.bounds.lo, self.world.bounds.hi - q]).reshape(-1))
            if np.any(np.concatenate(d) < self.clearance):
                return False
        if self.min_distance is not None:
            i, j = self._pairs
            if np.any(np.einsum("pk,pk->p", q[i] - q[j], q[i] - q[j]) < self.min_distance**2):
                return False
        i, j, D = self._far
        return not len(i) or bool(np.all(np.einsum("pk,pk->p", q[i] - q[j], q[i] - q[j]) <= D * D))

    def _inside(self, q: np.ndarray, u: np.ndarray, t: float) -> float:
        """The largest lambda in [0, 1] for which lambda u meets every constraint exactly (0 when
        the measured state itself is outside a bound, or the stop is not safe)."""
        T, best = self.period, 1.0
        if self.world is not None:  # lambda (-n . u_robot) <= rhs
            robot, n_io, rhs = self._world_rows(q, t)
            lhs = -np.einsum("rk,rk->r", n_io, self._points(u)[robot])
            over = lhs > rhs
            if np.any(over & (rhs < 0.0)):
                return 0.0
            if np.any(over):
                best = min(best, float(np.min(np.where(over, rhs / np.where(over, lhs, 1.0), 1.0))))
        if self.min_distance is not None:
            i, j = self._pairs
            qij, uij = q[i] - q[j], u[i] - u[j]
            lhs = -2.0 * np.einsum("pk,pk->p", qij, uij)  # lambda lhs <= rhs
            rhs = (self.rate / T) * (np.einsum("pk,pk->p", qij, qij) - self.min_distance**2)
            over = lhs > rhs
            if np.any(over & (rhs < 0.0)):  # closer than d_min and not parting fast enough
                return 0.0
            if np.any(over):
                best = min(best, float(np.min(np.where(over, np.maximum(rhs, 0.0) / np.where(over, lhs, 1.0), 1.0))))
        i, j, D = self._far
        if len(i):
            a, w = q[i] - q[j], T * (u[i] - u[j])  # |a + lambda w| <= D: lambda <= the positive root
            ww, aw, aa = (np.einsum("pk,pk->p", x, y) for x, y in ((w, w), (a, w), (a, a)))
            if np.any(aa > D * D):  # already outside: no scaling of u is safe
                return 0.0
            over = aa + 2 * aw + ww > D * D  # then ww > 0, and the roots bracket lambda = 0
            if np.any(over):
                disc = np.maximum(aw * aw - ww * (aa - D * D), 0.0)
                root = np.where(over, (-aw + np.sqrt(disc)) / np.where(over, ww, 1.0), 1.0)
                best = min(best, float(np.min(np.clip(root, 0.0, 1.0))))
        if self._speed is not None:  # (the same lambda as the fastest robot's for one limit)
            speed = np.linalg.norm(u, axis=1)
            over = speed > self._speed
            if np.any(over):
                best = min(best, float(np.min(self._speed[over] / speed[over])))
        return math.nextafter(best, 0.0) if best < 1.0 else best  # the root, rounded inwards


def check_virtual_agents(per_edge) -> None:
    """ValueError unless ``per_edge`` (the filters' ``virtual_agents``) is a whole number >= 0."""
    if isinstance(per_edge, bool) or not (isinstance(per_edge, int) and per_edge >= 0):
        raise ValueError(f"virtual_agents must be a whole number >= 0 (per edge), got {per_edge!r}")


def virtual_agents_on_edges(n: int, per_edge: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, nu), each (V,), of ``per_edge`` virtual agents evenly spaced on every edge of the
    team polygon: robots i and j = i + 1 (mod N; the one edge of two robots, none of one), at
    nu = k / (K + 1), k = 1..K, of the way from robot i to robot j."""
    i = np.arange(n if n > 2 else n - 1)
    nu = np.arange(1, per_edge + 1) / (per_edge + 1.0)
    return np.repeat(i, per_edge), np.repeat((i + 1) % n, per_edge), np.tile(nu, len(i))


def _weights(n: int, i: np.ndarray, j: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """(V, N) the weights (1 - nu) of robot i and nu of robot j of each virtual agent."""
    w = np.zeros((len(nu), n))
    w[np.arange(len(nu)), i] = 1.0 - nu
    w[np.arange(len(nu)), j] += nu
    return w


def relax(x0: np.ndarray, A, b: np.ndarray, cones, soft: np.ndarray, settings):
    """The program min |x - x0|^2 under A x + s = b, s in the cones, with an L1 slack on the rows
    ``soft`` (a linear row a x - s <= b; a cone's first row, its radius, widened to r + s; every
    other row kept): (x (m,), total slack), or None on a solver failure. A: (rows, m), dense or
    sparse."""
    m, k = x0.size, len(soft)
    S = sparse.csc_matrix((-np.ones(k), (soft, np.arange(k))), shape=(A.shape[0], k))
    A = sparse.bmat([[sparse.csc_matrix(A), S], [None, -sparse.identity(k)]], format="csc")  # and s >= 0
    P = sparse.block_diag([sparse.identity(m), sparse.csc_matrix((k, k))], format="csc")
    weight = _PENALTY * (1.0 + float(np.abs(x0).max(initial=0.0)) ** 2)
    x = solve(P, np.concatenate([-x0, np.full(k, weight)]), A, np.concatenate([b, np.zeros(k)]),
               [*cones, clarabel.NonnegativeConeT(k)], settings)
    if x is None:
        return None
    return x[:m], float(np.sum(np.maximum(x[m:], 0.0)))


def solve(P, c, A: np.ndarray, b: np.ndarray, cones, settings) -> np.ndarray | None:
    """Clarabel's x minimising x P x / 2 + c x under A x + s = b, s in the cones (A dense, or
    sparse in CSC); None unless it solved the program (:data:`_SOLVED`) with a finite x."""
    A = A if sparse.issparse(A) else sparse.csc_matrix(A)  # (a sparse A is the caller's CSC)
    result = clarabel.DefaultSolver(P, c, A, b, cones, settings).solve()
    x = np.array(result.x)
    return x if result.status in _SOLVED and x.size == c.size and np.all(np.isfinite(x)) else None


def solver_settings() -> clarabel.DefaultSettings:
    """Clarabel's settings for the filter's programs: silent, gap and feasibility to 1e-10."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = 1e-10
    settings.tol_feas = 1e-10
    return settings


def _pair_rows(n: int, d: int, i: np.ndarray, j: np.ndarray | None, coef: np.ndarray) -> np.ndarray:
    """(len(i), n d) rows: row r holds coef[r] (d,) at robot i[r]'s block and -coef[r] at j[r]'s
    (j None: robot i's alone)."""
    rows = np.zeros((len(i), n, d))
    r = np.arange(len(i))
    rows[r, i] = coef
    if j is not None:
        rows[r, j] = -coef
    return rows.reshape(len(i), n * d)
