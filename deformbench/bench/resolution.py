"""Object resolution: the rod's physics step cost at 20, 40, 80 and 160 vertices.

Each case is the Fig. 2 rod experiment with ``object.vertices`` = V (a thinner tube so the
finest spacing stays above twice the radius), timed as bare ``mj_step`` on the inputs of a run
(:func:`deformbench.bench.physics.replay_step_times`); the exponent p of cost ~ V^p is the slope
of a least-squares line through log cost against log V.
"""

from __future__ import annotations

import numpy as np

from deformbench.bench.physics import replay_step_times
from deformbench.config import Config

__all__ = ["VERTICES", "scaling"]

VERTICES = (20, 40, 80, 160)


def scaling(configs: dict[int, Config]) -> dict:
    """Step cost per vertex count (configs: V -> experiment) and the fitted exponent."""
    cost = {v: replay_step_times(cfg, repeats=2, least=False)[0] for v, cfg in configs.items()}
    v = np.array(sorted(cost), dtype=float)
    exponent = float(np.polyfit(np.log(v), np.log([cost[int(x)] for x in v]), 1)[0])
    return {"step_us": {int(k): c * 1e6 for k, c in cost.items()}, "exponent": exponent}
