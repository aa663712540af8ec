"""check-physics in 3D: the catenary, and the 3D cases within their tolerances."""

from __future__ import annotations

import math

import pytest

from deformbench.physics import validation

CASES_3D = ("cable_weight", "cable_sag", "cloth_weight", "cloth_table", "grasp_frame_3d")


def test_catenary_parameter_solves_its_equation():
    for length, span in ((1.0, 0.8), (1.0, 0.1), (2.0, 1.99)):
        a = validation.catenary(length, span)
        assert 2 * a * math.sinh(span / (2 * a)) == pytest.approx(length, rel=1e-12)


def test_a_cloth_held_at_its_corners_weighs_m_g():
    (row,) = validation.run(["cloth_weight"])
    assert row.ok and abs(row.ratio - 1.0) < 1e-4, row  # measured 1 - 3e-6


@pytest.mark.slow
def test_every_3d_case_is_within_tolerance():
    rows = validation.run(list(CASES_3D))
    assert {r.case for r in rows} == set(CASES_3D)
    off = [r for r in rows if not r.ok]
    assert not off, "\n" + validation.format_table(off)
    sag = next(r for r in rows if r.case == "cable_sag")
    assert abs(sag.ratio - 1.0) < 2e-3  # measured 1.0006
