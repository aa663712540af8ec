"""check-physics' cantilever_weight: one clamping gripper holds a beam sagging under gravity in its plane."""

import pytest

from deformbench.physics import validation


def test_a_single_gripper_holds_a_cantilever_sagging_as_beam_theory_says():
    (row,) = validation.run(["cantilever_weight"])
    assert row.ok, validation.format_table([row])
    assert row.ratio == pytest.approx(1.0, abs=0.005)  # measured 1.003: the clamp's rotational compliance
    b = validation.BEAM
    q = b["mass"] * validation.WEAK_GRAVITY / b["length"]
    EI = b["young"] * validation.second_moment(b["radius"])
    continuum = q * b["length"] ** 4 / (8 * EI)
    # n = 20 edges: sum_{i=1}^{19} i^2 (i + 1) = 38570, so w / (q L^4 / 8 E I) = 4 * 38570 / (V n^3)
    assert row.theory == pytest.approx(4 * 38570 / (21 * 20**3) * continuum, rel=1e-12)
    assert row.note.startswith("settled")
