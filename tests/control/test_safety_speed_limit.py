"""The safety filter's speed limit, one per robot: each robot's cone has its own radius."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import env as dm
from deformbench.control.safety import SafetyFilter, SafetyStatus

T = 0.01  # the control period, s
#: Robot i's speed limit, m/s.
LIMITS = np.array([0.1, 0.4, 0.25, 0.7, 1.0])


def spread_team(rng: np.random.Generator) -> np.ndarray:
    """(5, 2) positions on a circle of radius 1 m, each moved by at most 0.05 m: every pair at
    least 1.07 m apart."""
    angle = 2 * np.pi * np.arange(5) / 5
    return np.column_stack([np.cos(angle), np.sin(angle)]) + rng.uniform(-0.05, 0.05, (5, 2))


@pytest.mark.parametrize("seed", range(8))
def test_a_filtered_command_keeps_each_robot_within_its_own_limit(seed):
    rng = np.random.default_rng(seed)
    f = SafetyFilter(5, 2, period=T, min_distance=0.2, max_speed=LIMITS)
    u_nom = rng.normal(size=(5, 2)) * 2.0
    u = f(spread_team(rng), u_nom)
    assert f.last.status is SafetyStatus.ACTIVE
    assert np.all(np.linalg.norm(u, axis=1) <= LIMITS * (1 + 1e-12))
    # only the speed cones bind: a robot below its limit is nearly untouched, a faster one at it
    fast = np.linalg.norm(u_nom, axis=1) > LIMITS
    np.testing.assert_allclose(np.linalg.norm(u[fast], axis=1), LIMITS[fast], rtol=1e-6)
    np.testing.assert_allclose(u[~fast], u_nom[~fast], atol=1e-6 * LIMITS.max())


def test_a_relaxed_command_keeps_each_robot_within_its_own_limit():
    """Robots 0 and 1 already closer than min_distance: the least-violation program, the
    speed limits kept exactly."""
    f = SafetyFilter(5, 2, period=T, min_distance=0.2, max_speed=LIMITS)
    q = spread_team(np.random.default_rng(0))
    q[1] = q[0] + [0.1, 0.0]
    u = f(q, np.full((5, 2), 3.0))
    assert f.last.status is SafetyStatus.RELAXED and f.last.slack > 0
    assert np.all(np.linalg.norm(u, axis=1) <= LIMITS * (1 + 1e-15))


@pytest.mark.parametrize("seed", range(4))
def test_one_limit_and_n_equal_limits_filter_alike_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    q, u_nom = spread_team(rng), rng.normal(size=(5, 2))
    one = SafetyFilter(5, 2, period=T, min_distance=0.2, max_speed=0.3)
    each = SafetyFilter(5, 2, period=T, min_distance=0.2, max_speed=[0.3] * 5)
    assert np.array_equal(one(q, u_nom), each(q, u_nom))
    assert one.last == each.last


def test_the_filter_refuses_limits_of_another_team_size():
    with pytest.raises(ValueError) as err:
        SafetyFilter(5, 2, period=T, max_speed=[0.1, 0.2])
    assert str(err.value) == "max_speed must be one or N = 5 positive numbers, got [0.1, 0.2]"


def test_an_experiments_safety_max_speed_list_bounds_each_robot_by_its_own_limit():
    env = dm.make("paper_fig3_pentagon_noiseless",
                  ["duration=0.5", f"safety={{min_distance: 0.1, max_speed: {LIMITS.tolist()}}}"])
    env.reset()
    v = env.command(np.full((5, 2), 3.0)).velocity
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), LIMITS, rtol=1e-6)
    assert np.all(np.linalg.norm(v, axis=1) <= LIMITS * (1 + 1e-12))
