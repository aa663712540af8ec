"""control.saturate and the laws' max_speed: one speed limit for every robot, or one per robot."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from deformbench import control
from deformbench.kinematic import simulate
from tests.support import random_team

#: A team's commands, (N, d), N in 2..8 and d in 2..3, from still to far above any limit.
commands = st.tuples(st.integers(2, 8), st.integers(2, 3)).flatmap(
    lambda shape: hnp.arrays(np.float64, shape, elements=st.floats(-50.0, 50.0)))
#: Four desired points on the unit circle.
SQUARE = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])


def limits_for(n: int, seed: int) -> np.ndarray:
    """(n,) distinct speed limits in [0.1, 2] m/s."""
    return np.random.default_rng(seed).uniform(0.1, 2.0, n)


@given(commands, st.integers(0, 2**32 - 1), st.sampled_from([(-1,), (-1, 1)]))
def test_a_robot_faster_than_its_own_limit_ends_at_it_with_its_direction_kept(u, seed, layout):
    limit = limits_for(len(u), seed)
    speed = np.linalg.norm(u, axis=1)
    fast = speed > limit
    out = control.saturate(u.copy(), limit.reshape(layout))
    got = np.linalg.norm(out, axis=1)
    assert np.all(np.abs(got[fast] - limit[fast]) <= 4 * np.spacing(limit[fast]))
    unit_in, unit_out = u[fast] / speed[fast, None], out[fast] / got[fast, None]
    np.testing.assert_allclose(unit_out, unit_in, rtol=0, atol=1e-15)


@given(commands, st.integers(0, 2**32 - 1))
def test_a_robot_slower_than_its_own_limit_is_untouched_bit_for_bit(u, seed):
    limit = limits_for(len(u), seed)
    limit[0] = 2.0 * np.linalg.norm(u[0]) or 1.0  # robot 0 at least is slow
    slow = np.linalg.norm(u, axis=1) < limit * (1 - 1e-12)  # (not at it up to rounding of the norm)
    out = control.saturate(u.copy(), limit)
    assert slow[0]
    assert np.array_equal(out[slow], u[slow])


@given(commands, st.floats(0.05, 5.0))
def test_n_equal_limits_saturate_as_one_limit_bit_for_bit(u, v):
    one = control.saturate(u.copy(), v)
    each = control.saturate(u.copy(), np.full(len(u), v))
    assert np.array_equal(one, each)


def test_saturate_refuses_limits_of_another_team_size():
    with pytest.raises(ValueError) as err:
        control.saturate(np.ones((4, 2)), np.array([0.1, 0.2, 0.3]))
    assert str(err.value) == "max_speed must be one number or N = 4 (one per robot), got 3"


def test_a_law_saturates_each_robot_at_its_own_limit():
    q = SQUARE * [3.0, 0.2]  # stretched along x: every raw speed is 2.8 m/s
    raw = control.Standard(SQUARE, gain=2.0)(q)
    limits = [0.1, 0.2, 0.3, 0.4]
    u = control.Standard(SQUARE, gain=2.0, max_speed=limits)(q)
    assert np.all(np.linalg.norm(raw, axis=1) > 1.0)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), limits, rtol=1e-15, atol=0)
    np.testing.assert_allclose(u, raw * (np.array(limits) / np.linalg.norm(raw, axis=1))[:, None],
                               rtol=1e-15, atol=0)


def test_one_limit_and_n_equal_limits_give_the_same_kinematic_run_bit_for_bit():
    rng = np.random.default_rng(3)
    c, q0 = random_team(rng, 5), random_team(rng, 5, spread=2.0)
    runs = [simulate(control.Standard(c, gain=1.5, max_speed=limit), q0, dt=0.01, duration=0.5)
            for limit in (0.3, [0.3] * 5)]
    assert np.array_equal(runs[0].q, runs[1].q)
    assert np.array_equal(runs[0].u, runs[1].u)
    assert abs(np.max(np.linalg.norm(runs[0].u, axis=-1)) - 0.3) <= 4 * np.spacing(0.3)  # the limit was active


@pytest.mark.parametrize(("max_speed", "message"), [
    ([0.1, 0.2], "max_speed must be one or N = 4 positive numbers, got [0.1, 0.2]"),
    ([0.1, 0.2, 0.0, 0.3], "max_speed must be one or N = 4 positive numbers, got [0.1, 0.2, 0.0, 0.3]"),
    ([0.1, -0.2, 0.3, 0.3], "max_speed must be one or N = 4 positive numbers, got [0.1, -0.2, 0.3, 0.3]"),
    ([[0.1, 0.2, 0.3, 0.4]], "max_speed must be one or N = 4 positive numbers, got [[0.1, 0.2, 0.3, 0.4]]"),
], ids=["wrong-length", "zero", "negative", "nested"])
def test_a_law_refuses_limits_that_are_not_one_or_n_positive_numbers(max_speed, message):
    with pytest.raises(ValueError) as err:
        control.Standard(SQUARE, max_speed=max_speed)
    assert str(err.value) == message


@given(st.integers(0, 2**32 - 1), st.sampled_from(["team", "fastest"]),
       st.sampled_from([-1e-6, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-6]), st.booleans())
def test_a_law_near_its_limit_commands_what_saturate_makes_of_its_raw_commands_bit_for_bit(seed, of, nudge, per_robot):
    """The law skips saturate() when one dot product shows every robot below its limit: at
    limits on either side of that bound (the team's norm sqrt(sum |u_i|^2), or the fastest
    robot's speed, each nudged by ``nudge``) its command is exactly saturate's."""
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, 5), random_team(rng, 5, spread=2.0)
    raw = control.Standard(c, gain=1.5)(q)
    speed = float(np.sqrt(np.sum(raw**2))) if of == "team" else float(np.max(np.linalg.norm(raw, axis=1)))
    limit = speed * (1.0 + nudge)
    limits = np.full(5, limit) * [1.0, 2.0, 1.5, 3.0, 1.25] if per_robot else limit
    u = control.Standard(c, gain=1.5, max_speed=limits.tolist() if per_robot else limits)(q)
    assert np.array_equal(u, control.saturate(raw.copy(), limits))
