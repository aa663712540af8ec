"""Record journal_bar's desired shape by bending its bar "by hand" (the journal's Sec. VI-C).

    PYTHONPATH=$PWD python tools/journal_bar_record.py [EXPERIMENT] [ANGLE_DEG]

Builds the experiment's plant (default experiments/journal_bar.yaml: its team start, MSM bar
and dt; its law, shape and noise are not used), then moves the robots along a scripted path:
the bar's centre line bent into a circular arc whose angle grows smoothly from 0 to ANGLE_DEG
(default 120) over BEND seconds, every robot keeping its place along the bar and across it, so
the bar keeps its length; then holds them still HOLD seconds while the free particles settle.
Prints the robots' final positions, rounded to 0.1 mm, as the YAML of team.shape.points, and
gamma_obj / gamma_obj_rigid of the bent bar (its particles against their rest shape).
"""
import sys

import numpy as np

from deformbench import config, measures
from deformbench.sim import kinematic

BEND, HOLD = 3.0, 1.0  # s


def bent(rest: np.ndarray, angle: float, length: float) -> np.ndarray:
    """(N, 2) the points ``rest`` (N, 2) of a straight bar along x (centred at 0) on the bar bent
    into an arc of ``angle`` rad over its centre line of ``length`` m, turning towards +y."""
    if angle == 0.0:
        return rest.copy()
    radius = length / angle
    x, y = rest[:, 0], rest[:, 1]
    return np.column_stack([(radius - y) * np.sin(x / radius), radius - (radius - y) * np.cos(x / radius)])


def record(path: str, angle_deg: float) -> tuple[np.ndarray, dict[str, float]]:
    """The robots' final positions (N, 2) and the bent bar's measures after the scripted bend."""
    cfg = config.load(path)
    plant = kinematic.plant(cfg)
    plant.reset()
    rest, dt, length = plant.positions().copy(), cfg.dt, cfg.object.length
    steps = round(BEND / dt)

    def ramp(k: int) -> float:  # smoothstep: at rest at both ends
        return (3 - 2 * k / steps) * (k / steps) ** 2

    for k in range(steps):
        now, then = (bent(rest, np.radians(angle_deg) * ramp(j), length) for j in (k, k + 1))
        plant.apply((then - now) / dt)
        plant.step()
    plant.apply(np.zeros_like(rest))
    for _ in range(round(HOLD / dt)):
        plant.step()
    index, closed = plant.boundary()
    measure = measures.ObjectMeasure(plant.rest_vertices(), index, closed, planar=True)
    values = measure(plant.vertices()[None])
    return plant.positions().copy(), {k: float(values[k][0]) for k in ("gamma_obj", "gamma_obj_rigid")}


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else "experiments/journal_bar.yaml"
    angle = float(sys.argv[2]) if len(sys.argv) > 2 else 120.0
    q, values = record(path, angle)
    points = ", ".join(f"[{x:.4f}, {y:.4f}]" for x, y in np.round(q, 4))
    print(f"  shape: {{points: [{points}]}}")
    print(f"# the bar bent by {angle:g} degrees: gamma_obj {values['gamma_obj']:.4g} m^2, "
          f"gamma_obj_rigid {values['gamma_obj_rigid']:.4g} m^2")


if __name__ == "__main__":
    main()
