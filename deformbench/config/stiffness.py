"""Constraint parameters that make MuJoCo's soft equality rows springs of a chosen stiffness.

A rod's or ring's edge is held at its rest length by one equality row, and a grasp by connect
rows; MuJoCo makes every such row soft (modeling.rst, "Solver parameters"). With the direct
solref form (-s, -b) and a constant impedance d (solimp d0 = d_width = d), the dynamics of one
row in constraint space are (modeling.rst, eq. "constraint")

    a = -s r - b v + (1 - d) a0,

r the violation, v its rate, a0 the acceleration without the constraint. At rest (a = v = 0)
the row's force is f = a0 / A with A the row's inverse inertia, which MuJoCo approximates by
the bodies' inverse weights at qpos0 (``diagApprox``: ``flexedge_invweight0`` for an edge,
``body_invweight0`` for a connect). So the row is a static spring of stiffness

    K = s / ((1 - d) A)   [N/m],

and its own oscillation has omega^2 = s. The discrete integrator steps it explicitly, so
omega dt must stay small: MuJoCo's ``refsafe`` rule (timeconst >= 2 dt at critical damping)
means omega dt <= 1/2, the bound used here. For a requested K this fixes s = (1 / (2 dt))^2 at
most and 1 - d = s / (K A); d is kept in [D_MIN, D_MAX] (MuJoCo clamps it to 0.9999). When
even d = D_MAX cannot reach K, K is clamped to the stiffest the step allows,
s / ((1 - D_MAX) A). Pure functions: no MuJoCo import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = ["D_MAX", "D_MIN", "OMEGA_DT", "Spring", "largest_step", "spring", "stiffest"]

#: Largest omega dt of a constraint row's own oscillation (MuJoCo's refsafe bound).
OMEGA_DT = 0.5
#: Impedance range: MuJoCo's mjMAXIMP, and a floor below which a row would be weak.
D_MAX = 0.9999
D_MIN = 0.5
#: Damping ratio of every row (critical).
ZETA = 1.0


@dataclass(frozen=True)
class Spring:
    """A constraint row's parameters and the static stiffness they realise.

    Attributes:
        solref: (-s, -b), MuJoCo's direct form: s in 1/s^2, b in 1/s.
        solimp: a constant impedance (d, d, width, midpoint, power).
        stiffness: the static stiffness K the row realises, N/m.
        requested: the stiffness asked for, N/m (``stiffness < requested`` when clamped).
    """

    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    stiffness: float
    requested: float

    @property
    def clamped(self) -> bool:
        """Whether the time step could not hold the requested stiffness."""
        return self.stiffness < self.requested * (1.0 - 1e-12)


def spring(stiffness: float, inv_weight: float, dt: float) -> Spring:
    """The solref/solimp that make one row a static spring of ``stiffness`` N/m (or the
    stiffest the step ``dt`` allows).

    Args:
        stiffness: requested static stiffness K, N/m (> 0; ``math.inf`` asks for the stiffest).
        inv_weight: the row's inverse weight A at qpos0, 1/kg (MuJoCo's diagApprox).
        dt: the physics step, s.
    """
    if not stiffness > 0 or not inv_weight > 0 or not dt > 0:
        raise ValueError(f"spring needs positive stiffness, inverse weight and step, got "
                         f"{stiffness!r}, {inv_weight!r}, {dt!r}")
    s_max = (OMEGA_DT / dt) ** 2
    slack = s_max / (stiffness * inv_weight)  # 1 - d that reaches K with s = s_max
    one_minus_d = min(max(slack, 1.0 - D_MAX), 1.0 - D_MIN)
    s = min(s_max, stiffness * one_minus_d * inv_weight)
    d = 1.0 - one_minus_d
    b = 2.0 * ZETA * math.sqrt(s)
    realised = s / (one_minus_d * inv_weight)
    return Spring(solref=(-s, -b), solimp=(d, d, 0.001, 0.5, 2.0), stiffness=realised,
                  requested=stiffness)


def stiffest(inv_weight: float, dt: float) -> Spring:
    """The stiffest spring the step allows for a row of inverse weight ``inv_weight`` 1/kg
    (what was asked for, so never ``clamped``)."""
    out = spring(math.inf, inv_weight, dt)
    return replace(out, requested=out.stiffness)


def largest_step(stiffness: float, inv_weight: float) -> float:
    """The largest dt, s, at which a row of inverse weight ``inv_weight`` 1/kg can hold a
    static ``stiffness`` N/m unclamped: s = K (1 - D_MAX) A must not exceed (OMEGA_DT / dt)^2."""
    return OMEGA_DT / math.sqrt(stiffness * (1.0 - D_MAX) * inv_weight)
