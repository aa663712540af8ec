"""A safety filter for any team law: the smallest change of a command that keeps the team safe.

For measured positions q, (N, d), and a command u_nom, (N, d), held for one control period T,
the filter returns the u closest to u_nom (least squares) under

- **minimum distance** d_min between every pair (collision avoidance), a control-barrier
  constraint on h_ij = |q_ij|^2 - d_min^2 (Ames et al., IEEE TAC 2017; for deformation-based
  control, Herguedas et al., ICRA 2022):  2 q_ij . (u_i - u_j) >= -(rate / T) h_ij;
- **maximum distance** D_ij per pair (so the object is never asked to stretch), exactly at the
  end of the period:  |q_ij + T (u_i - u_j)| <= D_ij;
- **speed**  |u_i| <= v_max,i (one limit for every robot, or one per robot).

Why these keep the bounds for the whole period, not only at its ends (robots move in straight
lines under a held command): along q_ij + tau u_ij, h_ij = |q_ij|^2 - d_min^2 gains
2 tau q_ij . u_ij + tau^2 |u_ij|^2 >= -tau (rate / T) h_ij, so h_ij(tau) >= (1 - rate tau / T)
h_ij >= 0 for rate <= 1; and |q_ij + tau u_ij| is convex in tau, so it stays below D_ij inside
the period when it does at both ends.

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

__all__ = ["COINCIDENT", "STATUS_CODES", "Intervention", "SafetyFilter", "SafetyStatus"]

#: Weight of the L1 slack of the relaxed program, relative to the cost's scale: larger than any
#: constraint multiplier the filter meets, so a feasible program keeps zero slack.
_PENALTY = 1e6
#: A pair closer than this share of d_min counts as coincident: its barrier gradient is taken
#: along the pair's fixed direction (the module's docstring).
COINCIDENT = 1e-6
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

    Call ``u = filter(q, u_nom)`` with (N, d) arrays; :attr:`last` is the
    :class:`Intervention` of that call.
    """

    #: What the filter filters: velocity commands (:class:`~deformbench.control.barrier.BarrierFilter`
    #: filters accelerations).
    input = "velocity"

    def __init__(self, n: int, dim: int, *, period: float, min_distance: float | None = None,
                 max_distance=None, max_speed: float | np.ndarray | None = None, rate: float = 0.5):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        if not (0.0 < rate <= 1.0):
            raise ValueError(f"rate must be in (0, 1], got {rate!r}")
        if min_distance is not None and not (math.isfinite(min_distance) and min_distance > 0):
            raise ValueError(f"min_distance must be a positive number or None, got {min_distance!r}")
        self.n, self.dim, self.period, self.rate = n, dim, float(period), float(rate)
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
        self._settings = _solver_settings()
        self.last = Intervention(0.0, 0.0)

    def __getstate__(self) -> dict:
        """Everything but the solver's settings (a clarabel object that does not pickle: rebuilt
        by ``__setstate__``), so a filter pickles and deep-copies with its environment."""
        state = self.__dict__.copy()
        del state["_settings"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._settings = _solver_settings()

    # ----------------------------------------------------------------- constraints
    def _gradient_pairs(self, qij: np.ndarray) -> np.ndarray:
        """q_ij, (P, d), with each coincident pair's (|q_ij| < COINCIDENT d_min) replaced by
        d_min e_ij: the direction the barrier pushes that pair apart along."""
        close = np.einsum("pk,pk->p", qij, qij) < (COINCIDENT * self.min_distance) ** 2
        return np.where(close[:, None], self.min_distance * self._apart, qij)

    def _program(self, q: np.ndarray):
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
    def __call__(self, q: np.ndarray, u_nom: np.ndarray) -> np.ndarray:
        """The safe command, (N, d), closest to u_nom, (N, d), for measured positions q, (N, d);
        :attr:`last` says how (its status: the module's docstring)."""
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(u_nom))):
            return self._stop(q, u_nom)
        inside = self._within_bounds(q)
        if self._inside(q, u_nom) >= 1.0:  # every constraint holds already: unchanged
            self.last = Intervention(0.0, 0.0, SafetyStatus.OK if inside else SafetyStatus.RELAXED)
            return u_nom
        A, b, cones, soft = self._program(q)
        x0 = u_nom.reshape(-1)
        if inside:  # u = 0 is feasible: the solver's answer, scaled inside exactly
            x = _solve(sparse.identity(x0.size, format="csc"), -x0, A, b, cones, self._settings)
            if x is None:
                return self._stop(q, u_nom)
            u = x.reshape(q.shape)
            u, slack, status = self._inside(q, u) * u, 0.0, SafetyStatus.ACTIVE
        else:  # no command may meet every bound: the least violation
            relaxed = relax(x0, A, b, cones, soft, self._settings)
            if relaxed is None:
                return self._stop(q, u_nom)
            x, slack = relaxed
            u, status = x.reshape(q.shape), SafetyStatus.RELAXED
            if self._speed is not None:  # each robot's speed limit exactly, whatever the tolerance
                speed = np.linalg.norm(u, axis=1)
                u = u * np.minimum(1.0, self._speed / np.maximum(speed, 1e-300))[:, None]
        self.last = Intervention(float(np.max(np.linalg.norm(u - u_nom, axis=1))), slack, status)
        return u

    def _stop(self, q: np.ndarray, u_nom: np.ndarray) -> np.ndarray:
        """The fallback: u = 0, (N, d). Its slack is 0 when the stop keeps every bound (finite q
        within them), inf otherwise; its change max_i |u_nom,i| (inf for a non-finite u_nom)."""
        kept = bool(np.all(np.isfinite(q))) and self._within_bounds(q)
        change = float(np.max(np.linalg.norm(u_nom, axis=1))) if np.all(np.isfinite(u_nom)) else math.inf
        self.last = Intervention(change, 0.0 if kept else math.inf, SafetyStatus.FALLBACK)
        return np.zeros(q.shape)

    def _within_bounds(self, q: np.ndarray) -> bool:
        """Whether the positions q meet the distance bounds (so u = 0 is a safe command)."""
        if self.min_distance is not None:
            i, j = self._pairs
            if np.any(np.einsum("pk,pk->p", q[i] - q[j], q[i] - q[j]) < self.min_distance**2):
                return False
        i, j, D = self._far
        return not len(i) or bool(np.all(np.einsum("pk,pk->p", q[i] - q[j], q[i] - q[j]) <= D * D))

    def _inside(self, q: np.ndarray, u: np.ndarray) -> float:
        """The largest lambda in [0, 1] for which lambda u meets every constraint exactly (0 when
        the measured state itself is outside a bound)."""
        T, best = self.period, 1.0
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
    x = _solve(P, np.concatenate([-x0, np.full(k, weight)]), A, np.concatenate([b, np.zeros(k)]),
               [*cones, clarabel.NonnegativeConeT(k)], settings)
    if x is None:
        return None
    return x[:m], float(np.sum(np.maximum(x[m:], 0.0)))


def _solve(P, c, A: np.ndarray, b: np.ndarray, cones, settings) -> np.ndarray | None:
    """Clarabel's x minimising x P x / 2 + c x under A x + s = b, s in the cones; None unless it
    solved the program (:data:`_SOLVED`) with a finite x."""
    result = clarabel.DefaultSolver(P, c, sparse.csc_matrix(A), b, cones, settings).solve()
    x = np.array(result.x)
    return x if result.status in _SOLVED and x.size == c.size and np.all(np.isfinite(x)) else None


def _solver_settings() -> clarabel.DefaultSettings:
    """Clarabel's settings for the filter's programs: silent, gap and feasibility to 1e-10."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = 1e-10
    settings.tol_feas = 1e-10
    return settings


def _pair_rows(n: int, d: int, i: np.ndarray, j: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """(len(i), n d) rows: row r holds coef[r] (d,) at robot i[r]'s block and -coef[r] at j[r]'s."""
    rows = np.zeros((len(i), n, d))
    r = np.arange(len(i))
    rows[r, i] = coef
    rows[r, j] = -coef
    return rows.reshape(len(i), n * d)
