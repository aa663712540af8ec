"""The barrier filter's bench rows (issue 23): the scene is inside every barrier with a command
the filter must change (with virtual agents too), and the section holds the N = 5 row with the
issue's target, a ratio row per team size and one at N = 5 with virtual agents."""

from __future__ import annotations

import numpy as np
import pytest

import deformbench.bench as bench
from deformbench.bench import barrier
from deformbench.bench.stats import Effort
from deformbench.dynamics import clip_norm


@pytest.mark.parametrize("n", barrier.CASES)
def test_the_scene_is_inside_every_barrier_and_the_filter_acts(n):
    f, q, v, u = barrier.scene(n)
    out = f(q, u, velocity=v)
    assert np.all(f.barriers.h >= 0.0) and f.last.status == "active" and f.last.slack == 0.0
    assert len(f.world.obstacles) == 3 and sum(o.motion.moves for o in f.world.obstacles) == 2
    assert clip_norm(out, barrier.ALPHA)[1] is False  # the plant's own check: nothing to clip


def test_the_virtual_agents_scene_is_inside_every_barrier_and_the_filter_acts():
    f, q, v, u = barrier.scene(5, barrier.VIRTUAL)
    out = f(q, u, velocity=v)
    assert len(f.barriers.h) == len(barrier.scene(5)[0].evaluate(q, v).h) + 5 * 3 * 3  # an agent and obstacle each
    assert np.all(f.barriers.h >= 0.0) and f.last.status == "active" and f.last.slack == 0.0
    assert clip_norm(out, barrier.ALPHA)[1] is False


@pytest.mark.slow  # bench rows measured; fast: tests/control/test_barrier.py (the program the rows time)
def test_the_section_has_the_target_row_and_a_ratio_row_per_size(monkeypatch):
    monkeypatch.setattr(barrier, "CASES", (4, 5))
    rows = bench._barriers(Effort(repeat=1, quick=True), "7 x")
    assert [r.case for r in rows] == [
        "barrier filter (QP) vs its Clarabel solve, 3 obstacles, N = 4",
        "barrier filter (QP) per call, 3 obstacles, N = 5",
        "barrier filter (QP) vs its Clarabel solve, 3 obstacles, N = 5",
        "barrier filter (QP) vs its Clarabel solve, 3 obstacles, N = 5, 3 virtual agents an edge"]
    assert [r.target for r in rows] == ["", "<= 1000", "", ""] and {r.unit for r in rows} == {"us/call"}
    assert [len(r.samples[0]) for r in rows] == [2, 1, 2, 2] and all(len(r.samples) == 1 for r in rows)
    assert rows[1].samples[0][0] == rows[2].samples[0][0]  # the same calls, with and without the reference
