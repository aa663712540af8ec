"""The step-cost model: the estimated wall time of one step, for the run budget (``budget_hours``).

A physics step's cost grows with the object's vertices V (V = side**2 for sheet and cloth) and
with its contacts (a floor under the object), and differs by kind: for each row (kind, floor)
it is fitted as

    us per step = a + b * V ** p

through the CPU time per step measured at a few sizes (:data:`MEASURED`, fit :data:`FIT`:
least squares in the relative error, each size weighted by V / max V). The table and how it
was measured are in docs/physics.md, "The cost model".
Point robots cost :data:`KINEMATIC_STEP` a step (the fastest team, N = 4; docs/performance.md).
The 3D objects (cloth, cable) were measured with their floor; without one they cost less, so
the estimate errs long. Pure Python: config validation imports no MuJoCo.

Measured with ``python -m deformbench.bench.cost`` (:mod:`deformbench.bench.cost`: the shipped
experiment of each kind at V vertices, the environment stepped by its own policy, CPU time of
the process, best of two) on :data:`MACHINE`; rerun it there to regenerate both tables.
"""

from __future__ import annotations

import math

__all__ = ["FIT", "KINEMATIC_STEP", "MACHINE", "MEASURED", "MSM_PARTICLE", "MSM_STEP", "describe", "duration",
           "round_up", "step_seconds"]

#: Where :data:`MEASURED` was taken.
MACHINE = ("a virtual x86_64 machine with 2 cores shared with four other jobs (load 3 to 5), no GPU, "
           "Python 3.11, mujoco 4.0.1, 2026-12-20; the 61 x 61 grids in a second invocation")
#: (kind, floor) -> ((V, us per step), ...), measured.
MEASURED: dict[tuple[str, bool], tuple[tuple[int, float], ...]] = {
    ('rod', False): ((10, 132.8), (40, 304.6), (100, 598.0), (200, 1008.6), (400, 1787.5)),
    ('rod', True): ((10, 178.7), (40, 583.3), (100, 1306.3), (200, 3121.2), (400, 6861.5)),
    ('ring', False): ((10, 132.4), (40, 277.8), (100, 765.8), (200, 1576.6), (400, 3335.4)),
    ('ring', True): ((10, 211.3), (40, 656.9), (100, 1561.2), (200, 2766.5), (400, 5361.4)),
    ('sheet', False): (
        (25, 187.1), (121, 1309.1), (441, 5388.5),
        (961, 11147.7), (1681, 26657.3), (3721, 64966.0)),
    ('sheet', True): (
        (25, 275.2), (121, 1614.5), (441, 9061.5),
        (961, 27324.5), (1681, 44648.1), (3721, 153273.7)),
    ('cloth', True): (
        (25, 357.3), (121, 2525.4), (441, 23449.5),
        (961, 106401.8), (1681, 457116.2), (3721, 1753301.3)),
    ('cable', True): ((10, 348.9), (40, 591.0), (100, 1097.0), (200, 1765.8), (400, 2927.0)),
}
#: (kind, floor) -> (a, b, p) of us per step = a + b V^p, fitted to :data:`MEASURED`.
FIT: dict[tuple[str, bool], tuple[float, float, float]] = {
    ('rod', False): (59.7, 10.6, 0.85),
    ('rod', True): (106.0, 5.102, 1.2),
    ('ring', False): (71.0, 3.348, 1.15),
    ('ring', True): (32.0, 21.39, 0.92),
    ('sheet', False): (55.1, 3.104, 1.21),
    ('sheet', True): (119.7, 2.236, 1.35),
    ('cloth', True): (306.7, 0.1202, 2.01),
    ('cable', True): (191.8, 21.4, 0.81),
}
#: Seconds per step of a point-robot run (N = 4, the standard law; docs/performance.md).
KINEMATIC_STEP = 7.4e-6
#: Seconds per step an MSM object adds to a point-robot run: MSM_STEP, plus MSM_PARTICLE a
#: particle (docs/msm.md, "Speed").
MSM_STEP, MSM_PARTICLE = 5.0e-5, 1.0e-7


def step_seconds(kind: str, vertices: int, floor: bool) -> float:
    """Estimated wall seconds of one physics step of a ``kind`` object with ``vertices``
    vertices in all (V), on a floor or not (a kind measured only on a floor, the cloth and the
    cable, is costed as on one: an upper estimate)."""
    a, b, p = FIT.get((kind, floor)) or FIT[(kind, True)]
    return (a + b * vertices**p) * 1e-6


def duration(seconds: float) -> str:
    """A time for messages: '12 us', '3.4 ms', '1.2 s', '5.6 hours'."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s" if seconds < 3600 else f"{seconds / 3600:.3g} hours"


def describe(kind: str, vertices: int, floor: bool) -> str:
    """What an estimate is of, for messages: 'a 6400-vertex cloth on a floor', 'a 41-vertex
    cable, costed as on a floor' (:func:`step_seconds`)."""
    where = " on a floor" if floor else ", costed as on a floor" if (kind, floor) not in FIT else ""
    return f"a {vertices}-vertex {kind}{where}"


def round_up(hours: float) -> str:
    """``hours`` (> 0) rounded up to two significant digits, as a YAML number: 27 for 26.7,
    0.13 for 0.121 (a budget that admits it)."""
    step = 10.0 ** (math.floor(math.log10(hours)) - 1)
    return f"{float(f'{math.ceil(hours / step - 1e-9) * step:.2g}'):.12g}"
