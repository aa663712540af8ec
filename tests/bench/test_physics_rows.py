"""bench.physics: a run and its bare replay measured together, the replay stepping between the
run's controller periods in chunks (never a speed: what is replayed, and when)."""

from __future__ import annotations

import math

import numpy as np

from deformbench.bench import physics
from tests.support import shortened


def test_the_replay_takes_the_runs_steps_in_order_in_chunks_between_its_periods(monkeypatch):
    cfg = shortened("paper_fig2_rod", 0.02, ["render.enabled=false", "control_dt=0.002"])
    replay = physics.Replay(cfg)
    segments, segment = [], replay._segment

    def spy(first, end, controller):
        segments.append((first, end, controller))
        return segment(first, end, controller)

    monkeypatch.setattr(replay, "_segment", spy)
    run, bare = replay.interleaved(cfg)  # raises unless the replay ends where the run did
    assert math.isfinite(run) and run > 0 and math.isfinite(bare) and bare > 0
    steps = [n for n, _, _ in replay.periods]
    assert len(steps) == cfg.steps and set(steps) == {1}  # a controller period per physics step here
    # consecutive segments cover every period once, in order: the chunks of Replay._chunks
    assert [s[:2] for s in segments] == list(replay._chunks()) and segments[-1][1] == len(steps)
    sizes = [sum(steps[a:b]) for a, b, _ in segments]
    assert sizes[:-1] == [physics.CHUNK_STEPS] * (len(sizes) - 1) and 0 < sizes[-1] <= physics.CHUNK_STEPS
    assert len(sizes) == math.ceil(cfg.steps / physics.CHUNK_STEPS)
    assert not any(s[2] for s in segments)  # the bare replay
    np.testing.assert_array_equal(replay.plant.data.qpos, replay.end)


def test_the_least_controller_and_the_bare_replay_take_turns_on_each_chunk_from_one_state(monkeypatch):
    cfg = shortened("paper_fig2_rod", 0.02, ["render.enabled=false", "control_dt=0.002"])
    replay = physics.Replay(cfg)
    segments, segment = [], replay._segment

    def spy(first, end, controller):
        segments.append((first, end, controller, replay.plant.data.qpos.copy()))
        return segment(first, end, controller)

    monkeypatch.setattr(replay, "_segment", spy)
    least, bare = replay.least()  # raises unless the replay ends where the run did
    assert math.isfinite(least) and least > 0 and math.isfinite(bare) and bare > 0
    assert [s[2] for s in segments] == [True, False] * (len(segments) // 2)  # controller first, then bare
    for a, b in zip(segments[::2], segments[1::2]):
        assert a[:2] == b[:2]  # the same periods
        np.testing.assert_array_equal(a[3], b[3])  # from the same state
    chunks = [s[:2] for s in segments[::2]]
    assert [c[0] for c in chunks] == [0] + [c[1] for c in chunks[:-1]] and chunks[-1][1] == len(replay.periods)
    sizes = [sum(n for n, _, _ in replay.periods[a:b]) for a, b in chunks]
    assert sizes[:-1] == [physics.CHUNK_STEPS] * (len(sizes) - 1) and 0 < sizes[-1] <= physics.CHUNK_STEPS
    np.testing.assert_array_equal(replay.plant.data.qpos, replay.end)
