"""bench.physics: a run and its bare replay measured together, the replay stepping between the
run's controller periods in chunks (never a speed: what is replayed, and when)."""

from __future__ import annotations

import math

import numpy as np

from deformbench.bench import physics
from tests.support import shortened


def _spied(monkeypatch) -> tuple:
    """(config, Replay) of a short rod run (a controller period per physics step), and the list
    the replay's ``_segment`` calls append to: (first, end, controller, qpos where it starts)."""
    cfg = shortened("paper_fig2_rod", 0.02, ["render.enabled=false", "control_dt=0.002"])
    replay = physics.Replay(cfg)
    segments, segment = [], replay._segment

    def spy(first, end, controller):
        segments.append((first, end, controller, replay.plant.data.qpos.copy()))
        return segment(first, end, controller)

    monkeypatch.setattr(replay, "_segment", spy)
    return cfg, replay, segments


def _assert_the_chunks(replay: physics.Replay, ranges: list[tuple[int, int]]) -> None:
    """``ranges`` are the replay's chunks: consecutive, every period once, in order, each
    CHUNK_STEPS steps but the last (1 to CHUNK_STEPS)."""
    assert ranges == list(replay._chunks())
    assert [a for a, _ in ranges] == [0] + [b for _, b in ranges[:-1]] and ranges[-1][1] == len(replay.periods)
    sizes = [sum(n for n, _, _ in replay.periods[a:b]) for a, b in ranges]
    assert sizes[:-1] == [physics.CHUNK_STEPS] * (len(sizes) - 1) and 0 < sizes[-1] <= physics.CHUNK_STEPS
    assert len(sizes) == math.ceil(replay.steps / physics.CHUNK_STEPS)


def test_the_replay_takes_the_runs_steps_in_order_in_chunks_between_its_periods(monkeypatch):
    cfg, replay, segments = _spied(monkeypatch)
    run, bare = replay.interleaved(cfg)  # raises unless the replay ends where the run did
    assert math.isfinite(run) and run > 0 and math.isfinite(bare) and bare > 0
    steps = [n for n, _, _ in replay.periods]
    assert len(steps) == cfg.steps and set(steps) == {1}  # a controller period per physics step here
    _assert_the_chunks(replay, [s[:2] for s in segments])
    assert not any(s[2] for s in segments)  # the bare replay
    np.testing.assert_array_equal(replay.plant.data.qpos, replay.end)


def test_the_least_controller_and_the_bare_replay_take_turns_on_each_chunk_from_one_state(monkeypatch):
    _, replay, segments = _spied(monkeypatch)
    least, bare = replay.least()  # raises unless the replay ends where the run did
    assert math.isfinite(least) and least > 0 and math.isfinite(bare) and bare > 0
    assert [s[2] for s in segments] == [True, False] * (len(segments) // 2)  # controller first, then bare
    for a, b in zip(segments[::2], segments[1::2]):
        assert a[:2] == b[:2]  # the same periods
        np.testing.assert_array_equal(a[3], b[3])  # from the same state
    _assert_the_chunks(replay, [s[:2] for s in segments[::2]])
    np.testing.assert_array_equal(replay.plant.data.qpos, replay.end)
