"""bench.recorded: the synthetic rope the replay row replays, and the row's shape (never a speed)."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import bench, recordings
from deformbench.bench import recorded
from deformbench.bench.stats import Effort


def test_the_rope_is_dlo1s_layout_a_catenary_of_its_length_and_its_left_end_stays():
    rec = recorded.rope(2.0)
    assert rec.markers.shape == (201, recorded.MARKERS, 3) and rec.rate == recorded.RATE
    assert rec.held == recordings.ends(recorded.MARKERS)
    np.testing.assert_allclose(recordings.lengths(rec.markers[:1]), 1.04, rtol=1e-3)  # the spline through 13 markers
    np.testing.assert_array_equal(rec.markers[:, 0], np.repeat(rec.markers[:1, 0], len(rec.t), axis=0))
    right = rec.markers[:, -1] - rec.markers[0, -1] + [0.1, 0.0, 0.0]  # about the circle's centre
    np.testing.assert_allclose(np.linalg.norm(right[:, [0, 2]], axis=1), 0.1, rtol=1e-12)
    np.testing.assert_allclose(rec.markers[:, :, 1], 0.0)  # in the x-z plane
    z = rec.markers[0, :, 2]
    assert z[0] == pytest.approx(0.6) and z[-1] == pytest.approx(0.6) and z.min() == z[len(z) // 2] < 0.6


def test_the_replay_row_reports_times_real_time_against_its_target(monkeypatch):
    asked = []
    monkeypatch.setattr(recorded, "speeds", lambda seconds, effort: asked.append(seconds) or [(3.0,), (2.5,)])
    (row,) = bench._recorded(Effort(repeat=2, quick=True), "7 safety and next issues")
    assert asked == [1.0] and row.unit == "x real time" and row.target == ">= 2"
    assert row.samples == ((3.0,), (2.5,)) and row.issue is None
