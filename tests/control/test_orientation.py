"""The 3D gripper orientation law: omega_i = k_a log(R_h B_i R_i^T)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import quaternion
from deformbench.control.orientation import FrameLaw
from deformbench.shape import Shape, rotation

SQUARE = Shape(np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]))


def test_grippers_turn_toward_their_start_frame_in_the_turned_team():
    rng = np.random.default_rng(3)
    q0 = SQUARE.c * 0.4 + [0.1, -0.2, 0.3]
    quats = quaternion.from_rotation_vector(rng.normal(size=(4, 3)) * 0.5)
    law = FrameLaw(2.0, SQUARE)
    law.reset(q0, quats)
    np.testing.assert_allclose(law(q0, quats), 0.0, atol=1e-12)  # at its target: no turn
    R = rotation([1.0, 2.0, 0.5], 0.7)
    q = q0 @ R.T  # the team turned rigidly by R; the grippers did not
    omega = law(q, quats)
    # the error of every gripper is R itself: omega_i = k_a (axis * angle) of R
    np.testing.assert_allclose(omega, np.tile(2.0 * 0.7 * np.array([1.0, 2.0, 0.5]) / math.sqrt(5.25), (4, 1)),
                               atol=1e-9)
    turned = quaternion.multiply(quaternion.from_rotation_vector(omega / 2.0), quats)  # 1/k_a s at omega
    np.testing.assert_allclose(law(q, turned), 0.0, atol=1e-9)


def test_the_law_needs_a_3d_shape_and_a_reset():
    with pytest.raises(ValueError, match="FrameLaw is the 3D orientation law"):
        FrameLaw(1.0, Shape(np.array([[0.0, 0], [1, 0], [0, 1]])))
    with pytest.raises(ValueError, match="positive number"):
        FrameLaw(0.0, SQUARE)
    with pytest.raises(RuntimeError, match="reset"):
        FrameLaw(1.0, SQUARE)(SQUARE.c, np.tile(quaternion.IDENTITY, (4, 1)))
    assert FrameLaw.observes == "orientation"
