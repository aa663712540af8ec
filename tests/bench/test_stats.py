"""The statistics of deformbench bench on synthetic samples: rounds, median and range, targets,
the straddle rule (no timing is measured or asserted here)."""

from __future__ import annotations

import gc
import itertools

from deformbench.bench.stats import Effort, Spread, meets, rounds, spread, straddles


def test_rounds_interleave_the_measures_after_a_discarded_warmup():
    calls = []
    counter = itertools.count()

    def measure(name):
        def call():
            calls.append(name)
            return next(counter)
        return call

    out = rounds([measure("A"), measure("B")], Effort(repeat=3))
    assert calls == ["A", "B"] * 4
    assert out == [(2.0, 3.0), (4.0, 5.0), (6.0, 7.0)]


def test_rounds_go_on_until_the_budget_is_used():
    done = []  # each measure takes one second of this clock

    def measure():
        done.append(1)
        return 1.0

    out = rounds([measure], Effort(repeat=2, budget=5.0), warmup=0, clock=lambda: float(len(done)))
    assert len(out) == 5
    done.clear()
    assert len(rounds([measure], Effort(repeat=7, budget=5.0), warmup=0, clock=lambda: float(len(done)))) == 7


def test_rounds_flatten_a_measure_of_several_parts():
    out = rounds([lambda: (1.0, 2.0), lambda: 3.0], Effort(repeat=2), warmup=0)
    assert out == [(1.0, 2.0, 3.0), (1.0, 2.0, 3.0)]


def test_every_measurement_runs_with_the_collector_off_and_it_is_restored_after():
    assert gc.isenabled()
    assert rounds([gc.isenabled, gc.isenabled], Effort(repeat=3)) == [(0.0, 0.0)] * 3
    assert gc.isenabled()
    gc.disable()
    try:  # a collector the caller switched off stays off
        rounds([gc.isenabled], Effort(repeat=1))
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_spread_is_median_min_max_and_count():
    assert spread([3.0, 1.0, 2.0, 10.0]) == Spread(median=2.5, low=1.0, high=10.0, n=4)
    assert spread([0.9, 1.1, 1.0]) == Spread(median=1.0, low=0.9, high=1.1, n=3)


def test_meets_reads_both_directions_of_a_target():
    assert meets(1.05, "<= 1.05") and not meets(1.0501, "<= 1.05")
    assert meets(0.9, ">= 0.9") and not meets(0.89, ">= 0.9")


def test_a_range_straddles_a_target_only_with_ends_on_both_sides():
    assert straddles(Spread(1.04, 1.0, 1.1, 5), "<= 1.05")
    assert not straddles(Spread(1.02, 1.0, 1.04, 5), "<= 1.05")
    assert not straddles(Spread(1.2, 1.1, 1.3, 5), "<= 1.05")
    assert straddles(Spread(0.95, 0.8, 1.0, 5), ">= 0.9")


def test_at_least_raises_the_rounds_of_a_full_effort_only():
    assert Effort(repeat=5).at_least(15) == Effort(repeat=15)
    assert Effort(repeat=20, budget=3.0).at_least(15) == Effort(repeat=20, budget=3.0)
    assert Effort(repeat=2, quick=True).at_least(15) == Effort(repeat=2, quick=True)  # the CI shape check

