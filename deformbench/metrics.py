"""Run metrics, defined once: summary.json, `deformbench compare` and sweeps all read them here.

Each metric is a function of a recorded timeseries (the keys of :mod:`deformbench.timeseries`,
which declares their shapes and units; ``Metric.needs`` names the keys it reads). A metric
whose inputs are missing, or that is undefined for the run (no time to 1 % when gamma never got
there), is None, which JSON and CSV writers show as null / empty.

``alpha_change`` is the turn of H over the run: in 2D |alpha_h(end) - alpha_h(0)| with alpha_h
unwrapped (two full turns count 4 pi); in 3D the angle of R_h(end) R_h(0)^T, the net rotation
between the first and the last sample, in [0, pi] (a full turn counts 0: there is no unwrapping
of a 3D rotation).

Integrals use the trapezoidal rule over the recorded samples and path lengths the straight
segments between them, so both depend on the recording period: compare runs at the same one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from deformbench.shape import rotation_of, rotation_vector

__all__ = ["COLUMNS", "METRICS", "VIOLATIONS", "Metric", "columns", "safety_summary", "summarize", "violations"]

Series = Mapping[str, np.ndarray]

#: Relative slack of the Prop. 3 bound check (rounding of the recorded distances).
BOUND_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Metric:
    """A named scalar of a run: ``better`` says which way is better ("lower", "higher" or None)."""

    name: str
    description: str
    needs: tuple[str | tuple[str, ...], ...]  #: timeseries keys read; a tuple: any one of its keys
    compute: Callable[[Series], float | None]
    better: str | None = "lower"

    def defined_for(self, ts: Series) -> bool:
        """Whether ``ts`` holds every key this metric needs."""
        return all(any(k in ts for k in need) if isinstance(need, tuple) else need in ts for need in self.needs)


#: gamma(0) at most this share of the team's spread sum_i |q_i - q_o|^2 at t = 0 is rounding: a
#: start already in shape, against which a ratio of gamma measures rounding error, not control.
ROUNDING = 1e-12


def _in_shape(ts: Series) -> bool:
    """Whether gamma(0) is at rounding level for the team's spread at t = 0 (:data:`ROUNDING`)."""
    q0 = ts["q"][0]
    return float(ts["gamma"][0]) <= ROUNDING * float(np.sum((q0 - q0.mean(axis=0)) ** 2))


def _gamma_ratio(ts: Series) -> float | None:
    g0 = float(ts["gamma"][0])
    return None if g0 <= 0 or _in_shape(ts) else float(ts["gamma"][-1]) / g0


def _time_to_1pct(ts: Series) -> float | None:
    if _in_shape(ts):
        return 0.0
    g = ts["gamma"]
    hit = np.flatnonzero(g <= 0.01 * g[0])
    return float(ts["t"][hit[0]]) if hit.size else None


def _path_length(ts: Series) -> float:
    steps = np.diff(ts["q"], axis=0)
    return float(np.sum(np.sqrt(np.sum(steps * steps, axis=-1))))


def _effort(ts: Series) -> float:
    power = np.sum(ts["u"] ** 2, axis=(1, 2))
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(ts["t"])))


def _centroid_drift(ts: Series) -> float:
    c = ts["centroid"]
    return float(np.max(np.sqrt(np.sum((c - c[0]) ** 2, axis=-1))))


def _alpha_change(ts: Series) -> float:
    if "alpha_h" in ts:
        a = np.unwrap(ts["alpha_h"])
        return float(abs(a[-1] - a[0]))
    R0, R1 = (rotation_of(ts["rotation"][k]) for k in (0, -1))
    return float(np.linalg.norm(rotation_vector(R1 @ R0.T)))


def _size_change(ts: Series) -> float:
    return float(abs(ts["s_d"][-1] - ts["s_d"][0]))


def _off_diagonal(d: np.ndarray) -> np.ndarray:
    n = d.shape[-1]
    return d[:, ~np.eye(n, dtype=bool)]


def _min_distance(ts: Series) -> float | None:
    d = _off_diagonal(ts["distance"])
    return float(np.min(d)) if d.size else None  # None: a single robot has no pair


def _max_distance(ts: Series) -> float | None:
    d = _off_diagonal(ts["distance"])
    return float(np.max(d)) if d.size else None


def _bound_violations(ts: Series) -> float:
    d, lo, hi = (_off_diagonal(ts[k]) for k in ("distance", "distance_lower", "distance_upper"))
    slack = BOUND_TOLERANCE * (1.0 + np.abs(d))
    return float(np.count_nonzero((d < lo - slack) | (d > hi + slack)))


def _force_norms(ts: Series) -> np.ndarray:
    f = ts["grasp_force"]
    return np.sqrt(np.sum(f * f, axis=-1))


def _peak_force(ts: Series) -> float:
    return float(np.max(_force_norms(ts)))


def _mean_force(ts: Series) -> float:
    return float(np.mean(_force_norms(ts)))


def _peak_strain(ts: Series) -> float:
    return float(np.max(np.abs(ts["strain"])))


def _mean_of(key: str) -> Callable[[Series], float]:
    """The metric mean over the samples of timeseries key ``key``."""
    return lambda ts: float(np.mean(ts[key]))


def _max_of(key: str) -> Callable[[Series], float]:
    """The metric largest value over the samples of timeseries key ``key``."""
    return lambda ts: float(np.max(ts[key]))


def _flagged(key: str) -> Callable[[Series], float]:
    """The metric number of samples at which the flag ``key`` is set."""
    return lambda ts: float(np.count_nonzero(ts[key]))


def _safety_share(ts: Series) -> float:
    return float(np.mean(ts["safety_change"] > SAFETY_TOLERANCE))


def _safety_infeasible(ts: Series) -> float:
    return float(np.count_nonzero(ts["safety_slack"] > 0.0))


#: A command the safety filter changed by less than this, m/s, counts as passed unchanged.
SAFETY_TOLERANCE = 1e-9

METRICS: tuple[Metric, ...] = (
    Metric("gamma_ratio", "final gamma / gamma(0) (null from a start in shape: gamma(0) at rounding level)",
           ("gamma", "q"), _gamma_ratio),
    Metric("time_to_1pct", "first time gamma <= 1 % of gamma(0), s (0 from a start in shape)", ("t", "gamma", "q"),
           _time_to_1pct),
    Metric("path_length", "sum over robots of the distance travelled, m", ("q",), _path_length),
    Metric("control_effort", "integral of sum_i |u_i|^2 dt, m^2/s", ("t", "u"), _effort),
    Metric("centroid_drift", "largest distance of the centroid from its start, m", ("centroid",),
           _centroid_drift),
    Metric("alpha_change", "turn of H: 2D |alpha_h(end) - alpha_h(0)| unwrapped; 3D the angle of "
           "R_h(end) R_h(0)^T, rad", (("alpha_h", "rotation"),), _alpha_change),
    Metric("size_change", "|s_d(end) - s_d(0)|, m", ("s_d",), _size_change),
    Metric("min_distance", "smallest inter-robot distance over the run, m", ("distance",), _min_distance,
           better="higher"),
    Metric("max_distance", "largest inter-robot distance over the run, m", ("distance",), _max_distance),
    Metric("bound_violations", "samples x pairs outside the Prop. 3 bounds (eq. 19)",
           ("distance", "distance_lower", "distance_upper"), _bound_violations),
    Metric("peak_grasp_force", "largest |grasp force| of any gripper, N", ("grasp_force",), _peak_force),
    Metric("mean_grasp_force", "mean |grasp force| over grippers and samples, N", ("grasp_force",),
           _mean_force),
    Metric("peak_strain", "largest |edge strain| of the object (stretch / rest length)", ("strain",),
           _peak_strain),
    Metric("peak_grasp_error", "largest distance of a gripper from the vertices it holds, m",
           ("grasp_error",), _max_of("grasp_error")),
    Metric("overstretched_samples", "samples whose strain or grasp error passed its limit "
           "(deformbench.physics.STRAIN_LIMIT, GRASP_ERROR_LIMIT): past the range in which "
           "check-physics validates the object's linear axial law", ("overstretched",),
           _flagged("overstretched")),
    Metric("peak_bending_energy", "largest bending energy of the object, J", ("bending_energy",),
           _max_of("bending_energy")),
    Metric("gamma_obj_mean", "mean over the samples of gamma_obj, the object's deformation from its rest "
           "shape (similarity fit), m^2", ("gamma_obj",), _mean_of("gamma_obj")),
    Metric("gamma_obj_max", "largest gamma_obj (similarity fit), m^2", ("gamma_obj",), _max_of("gamma_obj")),
    Metric("gamma_obj_rigid_mean", "mean over the samples of gamma_obj_rigid (rotation and translation "
           "fit), m^2", ("gamma_obj_rigid",), _mean_of("gamma_obj_rigid")),
    Metric("gamma_obj_rigid_max", "largest gamma_obj_rigid (rotation and translation fit), m^2",
           ("gamma_obj_rigid",), _max_of("gamma_obj_rigid")),
    Metric("team_self_intersecting", "samples at which the team polygon (robots in order, closed) "
           "self-intersects", ("team_self_intersects",), _flagged("team_self_intersects")),
    Metric("object_self_intersecting", "samples at which the object's boundary self-intersects",
           ("object_self_intersects",), _flagged("object_self_intersects")),
    Metric("safety_share", "share of samples whose command the safety filter changed",
           ("safety_change",), _safety_share),
    Metric("safety_peak_change", "largest change of a robot's command by the safety filter, m/s",
           ("safety_change",), _max_of("safety_change")),
    Metric("safety_infeasible", "samples at which no command met every safety bound (the measured "
           "state was outside them; the filter allowed the least violation)", ("safety_slack",),
           _safety_infeasible),
)


#: The violation counters of every run (summary.json's ``violations``, docs/world.md), each the
#: samples at which its flag of :func:`deformbench.world.flags` is set.
VIOLATIONS: tuple[Metric, ...] = tuple(Metric(name, description, (name,), _flagged(name)) for name, description in (
    ("robot_collisions", "samples at which two robots' discs overlap (|q_i - q_j| < 2 team.radius) or two "
     "robots coincide"),
    ("robot_obstacle", "samples at which a robot's disc penetrates an obstacle (signed distance < team.radius)"),
    ("object_obstacle", "samples at which the object touches an obstacle (physics: a solved contact; kinematic: an "
                        "object vertex inside one)"),
    ("boundary_exits", "samples at which a robot is outside world.bounds"),
    ("at_limit", "samples at an actuator limit of team.dynamics (the recorded at_limit flag)"),
))
#: The metrics of a run's row in results.csv and of `deformbench compare`'s table, in order.
COLUMNS: tuple[Metric, ...] = (*METRICS, *VIOLATIONS)


def violations(flags: Series) -> dict[str, int]:
    """summary.json's ``violations``: {counter: samples flagged} of :data:`VIOLATIONS`, from the
    (T,) flags of :func:`deformbench.world.flags`."""
    return {m.name: int(m.compute(flags)) for m in VIOLATIONS}


def columns(summary: Mapping) -> dict[str, float | None]:
    """{metric of :data:`COLUMNS`: its value} of a run's summary.json (None where it has none)."""
    counts = summary.get("violations") or {}
    return {**{m.name: summary.get(m.name) for m in METRICS}, **{m.name: counts.get(m.name) for m in VIOLATIONS}}


def summarize(ts: Series) -> dict[str, float | None]:
    """Every metric of :data:`METRICS` for a recorded timeseries; None where undefined.

    A run with fewer than two samples has no defined metric.
    """
    out: dict[str, float | None] = {}
    enough = len(ts.get("t", ())) >= 2
    for m in METRICS:
        out[m.name] = m.compute(ts) if enough and m.defined_for(ts) else None
    return out


def safety_summary(ts: Series, counts: np.ndarray | None, max_distances: np.ndarray | None) -> dict:
    """summary.json's keys of a run with a safety filter (docs/safety.md):

    - ``safety_status_counts``: {"ok": n, "active": n, "relaxed": n, "fallback": n}, the commands
      that ended in each status, from ``counts`` (4,) indexed by status code (every control
      period's, not only the samples'; None without counts);
    - ``safety_min_pair_distance``: the smallest inter-robot distance over the samples, m (None
      without a sample or a pair);
    - ``safety_max_stretch``: the largest |q_ij| / D_ij over the samples and the pairs with a
      finite bound in ``max_distances`` (N, N) (None without one).
    """
    from deformbench.control.safety import SafetyStatus  # loaded with the filter already

    d = _off_diagonal(ts["distance"])
    stretch = None
    if max_distances is not None:
        bounded = np.isfinite(max_distances) & ~np.eye(len(max_distances), dtype=bool)
        if d.size and np.any(bounded):
            stretch = float(np.max(ts["distance"][:, bounded] / max_distances[bounded]))
    tally = None if counts is None else {status.value: int(counts[status.code]) for status in SafetyStatus}
    return {"safety_status_counts": tally,
            "safety_min_pair_distance": float(np.min(d)) if d.size else None,
            "safety_max_stretch": stretch}
