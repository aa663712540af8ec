"""The bench rows of issue 22 (deformbench.bench.journal): the decoupled law against the
standard law per kinematic step, and the MSM sheet against the same run without it (their shape
is checked, never a speed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import bench
from deformbench.bench import Effort, journal
from deformbench.control import Decoupled, Standard

SECTION = "7 safety and next issues"


@pytest.mark.slow  # bench rows measured
def test_journal_rows_are_interleaved_pairs_with_their_targets():
    rows = bench._journal(Effort(repeat=2, quick=True), SECTION)
    assert [(r.case, r.unit, r.target) for r in rows] == [
        ("decoupled law (eq. 18) vs standard, kinematic N = 4, alpha_g = 0", "us/step", "<= 1.5"),
        ("decoupled law (eq. 18) vs standard, kinematic N = 4, alpha_g = 10", "us/step", "<= 1.5"),
        ("decoupled law (eq. 18) vs standard, kinematic N = 10000, alpha_g = 0", "us/step", "<= 1.5"),
        ("decoupled law (eq. 18) vs standard, kinematic N = 10000, alpha_g = 10", "us/step", "<= 1.5"),
        ("MSM sheet 10 x 10 (msm_sheet) vs without the object, kinematic step", "steps/s", ""),
        ("MSM sheet 10 x 10 (msm_sheet), kinematic step", "steps/s", ">= 10000"),
        ("MSM sheet 10 x 10 (msm_sheet) vs without the object, whole run recording every step", "steps/s", ""),
    ]
    assert all(r.section == SECTION and r.issue is None and len(r.samples) == 2 for r in rows)
    assert [len(r.samples[0]) for r in rows] == [2, 2, 2, 2, 2, 1, 2]
    assert all(math.isfinite(x) and x > 0 for r in rows for s in r.samples for x in s)
    assert rows[5].samples == tuple((a,) for a, _ in rows[4].samples)  # the kinematic step's own rate
    assert all(isinstance(r.met, bool) for r in rows if r.target)
    assert rows[6].note.endswith("250 steps")  # --quick: 0.25 s of msm_sheet at dt = 1 ms


def test_the_decoupled_rows_measure_every_term_against_the_standard_law_on_one_team():
    for n, alpha_g in journal.LAW_CASES:
        law, standard, q0 = journal.laws(n, alpha_g)
        assert isinstance(law, Decoupled) and isinstance(standard, Standard)
        assert (law.alpha_h, law.alpha_g, law._rate_0, law._rate_theta, law._rate_s) == (1.0, alpha_g, 1.0, 1.0, 1.0)
        assert law.shape.N == standard.shape.N == n and q0.shape == (n, 2)
        np.testing.assert_array_equal(law.shape.c, standard.shape.c)
