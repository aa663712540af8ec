"""Object resolution: the rod's physics step cost at 20, 40, 80 and 160 vertices.

Each case is the Fig. 2 rod experiment with ``object.vertices`` = V (a thinner tube so the
finest spacing stays above twice the radius), timed as bare ``mj_step`` on the inputs of a run
(:class:`deformbench.bench.physics.Replay`), the sizes in turn round after round
(:func:`deformbench.bench.stats.rounds`). Each round's exponent p of cost ~ V^p is the slope of
a least-squares line through log cost against log V.
"""

from __future__ import annotations

import numpy as np

from deformbench.bench.physics import Replay
from deformbench.bench.stats import Effort, rounds
from deformbench.config import Config

__all__ = ["VERTICES", "exponent", "scaling"]

VERTICES = (20, 40, 80, 160)


def exponent(vertices, cost) -> float:
    """The slope p of log ``cost`` against log ``vertices`` (cost ~ V^p), least squares."""
    return float(np.polyfit(np.log(np.asarray(vertices, float)), np.log(np.asarray(cost, float)), 1)[0])


def scaling(configs: dict[int, Config], effort: Effort) -> list[tuple[float, ...]]:
    """Seconds per step of bare replay of each experiment of ``configs`` (V -> experiment), in
    the order of its keys: one tuple per round."""
    replays = [Replay(cfg) for cfg in configs.values()]
    return rounds([r.bare for r in replays], effort)
