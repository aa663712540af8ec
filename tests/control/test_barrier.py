"""deformbench.control.barrier: the braking-distance barriers of double integrators (Herguedas et
al. 2022, eqs. 27, 33), their exact time derivative, the program's statuses, and robots that
brake in time for each other, obstacles (static and moving) and the sides of the bounds."""

from __future__ import annotations

import copy
import math
import pickle

import clarabel
import numpy as np
import pytest

from deformbench import world
from deformbench.control.barrier import BarrierFilter
from deformbench.control.safety import SafetyStatus
from deformbench.dynamics import double_integrator_step
from tests.support import barrier_rates

BOX = world.Obstacle(world.Motion.constant([3.0, 2.0], [-0.4, 0.3]), half=np.array([0.5, 0.3]), angle=0.4)
CIRCLE = world.Obstacle(world.Motion.waypoints([0.0, 2.0], [[-1.0, 1.0], [0.0, 3.0]]), radius=0.6)
WORLD = world.World((CIRCLE, BOX), world.Bounds(np.array([-6.0, -5.0]), np.array([7.0, 6.0])))


def _filter(n: int = 4, **kw) -> BarrierFilter:
    args = dict(period=0.01, max_accel=5.0, min_distance=0.5, max_distance=4.0, world=WORLD, clearance=0.2,
                gain=2.0, stretch_gain=2.0) | kw
    return BarrierFilter(n, **args)


def _state(rng, n: int = 4):
    return rng.uniform(-4, 4, (n, 2)), rng.uniform(-3, 3, (n, 2)), rng.uniform(-6, 6, (n, 2)), rng.uniform(0, 1.5)


@pytest.mark.parametrize("seed", range(10))
def test_each_rows_derivative_is_the_barriers_exact_rate(seed):
    """dh/dt = b - gamma h - 2 rho_c n . U_ij (the module's derivation), against a central difference
    of h along the exact motion under U (obstacles moving at their velocity)."""
    rng = np.random.default_rng(seed)
    f = _filter()
    q, v, u, t = _state(rng)
    rate, difference = barrier_rates(f, q, v, u, t)
    np.testing.assert_allclose(rate, difference, rtol=1e-5, atol=1e-4)
    assert len(rate) == 6 + 6 + 4 * 2 + 4 * 4  # pairs (min, max), obstacles, sides


def test_the_barriers_count_the_closing_speed_one_period_ahead():
    f = BarrierFilter(2, period=0.01, max_accel=[5.0, 3.0], min_distance=1.35, max_distance=5.0)
    q, v = np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([[1.0, 0.5], [-1.0, 0.0]])
    bars = f.evaluate(q, v)  # d = 3, rho = -2 (closing), a = 8: rho - T a = -2.08
    assert bars.h.tolist() == [2 * 8 * (3 - 1.35) - (-2 - 0.08) ** 2, 2 * 8 * (5 - 3)]
    apart = f.evaluate(q, -v)  # rho = +2: the maximum barrier counts it, the minimum one does not
    assert apart.h.tolist() == [2 * 8 * (3 - 1.35), 2 * 8 * (5 - 3) - (2 + 0.08) ** 2]
    slow = f.evaluate(q, 0.02 * v)  # rho = -0.04: one period of full acceleration may reach -0.12 or +0.04
    assert slow.h.tolist() == [2 * 8 * (3 - 1.35) - (-0.04 - 0.08) ** 2, 2 * 8 * (5 - 3) - (-0.04 + 0.08) ** 2]


def test_a_command_meeting_every_barrier_passes_unchanged_bit_for_bit():
    f = _filter(2, world=None, max_distance=None)
    q, v, u = np.array([[0.0, 0.0], [3.0, 0.0]]), np.zeros((2, 2)), np.array([[0.1, 0.2], [-0.3, 4.0]])
    assert f(q, u, velocity=v) is u
    assert (f.last.status, f.last.change, f.last.slack) == (SafetyStatus.OK, 0.0, 0.0)


@pytest.mark.parametrize("seed", range(10))
def test_an_active_command_meets_every_row_and_bound_and_is_the_closest(seed):
    rng = np.random.default_rng(50 + seed)
    f = _filter()
    while True:  # a state inside every barrier, a command outside some
        q, v, u, t = _state(rng)
        v *= 0.3
        bars = f.evaluate(q, v, t)
        if np.all(bars.h >= 0):
            break
    out = f(q, 5.0 * u, velocity=v, t=t)
    assert f.last.status is SafetyStatus.ACTIVE and f.last.slack == 0.0
    assert np.all(bars.lhs(out) <= bars.b + 1e-7)
    assert np.all(np.linalg.norm(out, axis=1) <= 5.0)
    assert f.last.change == pytest.approx(float(np.max(np.linalg.norm(out - 5.0 * u, axis=1))), rel=1e-15)


def _active(seed: int):
    """A filter after an ``active`` call: (filter, positions, velocities, nominal command, time, output)."""
    rng = np.random.default_rng(seed)
    f = _filter()
    while True:
        q, v, u, t = _state(rng)
        out = f(q, 5.0 * u, velocity=0.3 * v, t=t)
        if f.last.status is SafetyStatus.ACTIVE:
            return f, q, 0.3 * v, 5.0 * u, t, out


def test_the_last_program_has_the_barriers_rows_then_each_robots_bound():
    f, q, v, u, t, out = _active(3)
    P, c, A, b, cones, settings = f.program()
    bars, K = f.barriers, len(f.barriers.h)
    assert A.shape == (K + 3 * 4, 8) and P.toarray().tolist() == np.eye(8).tolist()
    assert c.tolist() == (-u).ravel().tolist()
    x = np.random.default_rng(0).normal(size=(4, 2))
    np.testing.assert_allclose(A[:K] @ x.ravel(), bars.lhs(x), rtol=1e-14, atol=1e-12)
    assert b[:K].tolist() == bars.b.tolist() and b[K:].tolist() == [5.0, 0.0, 0.0] * 4
    assert (A[K:] @ x.ravel()).tolist() == np.column_stack([np.zeros(4), -x]).ravel().tolist()
    assert [type(k).__name__ for k in cones] == ["NonnegativeConeT"] + ["SecondOrderConeT"] * 4
    assert (settings.tol_gap_abs, settings.tol_gap_rel, settings.tol_feas) == (1e-10, 1e-10, 1e-10)


def test_clarabel_on_the_last_program_gives_the_filters_command():
    f, *_, out = _active(4)
    x = np.array(clarabel.DefaultSolver(*f.program()).solve().x)
    np.testing.assert_allclose(x, out.ravel(), rtol=0, atol=1e-9)  # the filter scales inside each bound exactly


def test_the_program_handed_out_is_not_changed_by_later_calls():
    f, q, v, u, t, _ = _active(5)
    P, c, A, b, _, _ = f.program()
    before = [P.toarray(), c.copy(), A.toarray(), b.copy()]
    f(q + 0.3, 2.0 * u, velocity=-v, t=t + 0.1)
    assert all(np.array_equal(x, y) for x, y in zip(before, [P.toarray(), c, A.toarray(), b]))
    assert not np.array_equal(f.program()[3], b)


def test_the_program_before_any_call_is_refused():
    with pytest.raises(ValueError, match="the filter has no program yet: call it with finite positions"):
        _filter().program()

def test_a_state_outside_a_barrier_is_relaxed_with_its_slack_and_the_bound_kept():
    f = BarrierFilter(2, period=0.01, max_accel=5.0, min_distance=1.0)
    q, v = np.array([[0.0, 0.0], [1.2, 0.0]]), np.array([[3.0, 0.0], [-3.0, 0.0]])  # h = 20 (0.2) - 36 < 0
    out = f(q, np.zeros((2, 2)), velocity=v)
    assert f.last.status is SafetyStatus.RELAXED and f.last.slack > 0
    np.testing.assert_allclose(out, [[-5.0, 0.0], [5.0, 0.0]], rtol=0, atol=1e-6)  # full braking
    assert np.all(np.linalg.norm(out, axis=1) <= 5.0)


@pytest.mark.parametrize("bad", ["q", "velocity", "u"])
def test_non_finite_input_falls_back_to_braking(bad):
    f = BarrierFilter(2, period=0.1, max_accel=5.0, min_distance=1.0)
    args = {"q": np.array([[0.0, 0.0], [3.0, 0.0]]), "velocity": np.array([[2.0, 0.0], [0.0, 0.1]]),
            "u": np.zeros((2, 2))}
    args[bad] = np.full((2, 2), np.nan)
    out = f(args["q"], args["u"], velocity=args["velocity"])
    assert f.last.status is SafetyStatus.FALLBACK and f.last.slack == math.inf
    if bad == "velocity":
        assert out.tolist() == [[0.0, 0.0], [0.0, 0.0]]
    else:  # full braking, or the stop within the period
        assert out.tolist() == [[-5.0, 0.0], [0.0, -1.0]]
    assert f.last.change == (math.inf if bad == "u" else float(np.max(np.linalg.norm(out, axis=1))))


def _run(f: BarrierFilter, q, v, goal, seconds: float, obstacles_t: bool = True):
    """Drive the double integrators to ``goal`` by a PD law through the filter, dt = 0.01 s; the
    smallest barrier value at every step and the statuses seen."""
    q, v, lowest, seen = q.copy(), v.copy(), np.inf, set()
    for k in range(int(round(seconds / 0.01))):
        t = 0.01 * k
        u = f(q, 4.0 * (goal - q) - 1.0 * v, velocity=v, t=t)
        lowest, seen = min(lowest, float(f.barriers.h.min())), seen | {f.last.status}
        double_integrator_step(q, v, u, 0.01)
    return q, v, lowest, seen


def test_two_robots_head_on_brake_in_time():
    f = BarrierFilter(2, period=0.01, max_accel=5.0, min_distance=1.35)
    q, v = np.array([[0.0, 0.0], [6.0, 0.0]]), np.array([[2.0, 0.0], [-2.0, 0.0]])
    end, _, lowest, seen = _run(f, q, v, np.array([[6.0, 0.0], [0.0, 0.0]]), 3.0)
    assert lowest >= 0.0 and SafetyStatus.ACTIVE in seen and SafetyStatus.FALLBACK not in seen
    assert np.linalg.norm(end[0] - end[1]) >= 1.35


def test_a_robot_stops_short_of_a_moving_obstacle_and_a_side():
    moving = world.Obstacle(world.Motion.constant([4.0, 0.0], [-1.0, 0.0]), radius=0.5)
    w = world.World((moving,), world.Bounds(np.array([-3.0, -3.0]), np.array([3.0, 3.0])))
    f = BarrierFilter(1, period=0.01, max_accel=5.0, world=w, clearance=0.2)
    end, _, lowest, seen = _run(f, np.zeros((1, 2)), np.zeros((1, 2)), np.array([[5.0, 0.0]]), 3.0)
    assert lowest >= 0.0 and SafetyStatus.FALLBACK not in seen
    assert end[0, 0] <= 3.0 - 0.2 and moving.signed_distance(end, 3.0)[0] >= 0.2


def test_a_robot_pair_is_kept_within_the_maximum_distance():
    f = BarrierFilter(2, period=0.01, max_accel=5.0, max_distance=3.0)
    end, _, lowest, _ = _run(f, np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros((2, 2)),
                             np.array([[-4.0, 0.0], [4.0, 0.0]]), 3.0)
    assert lowest >= 0.0 and np.linalg.norm(end[1] - end[0]) <= 3.0


def test_a_filter_pickles_and_copies_and_filters_alike():
    f = _filter()
    q, v, u, t = _state(np.random.default_rng(9))
    for twin in (pickle.loads(pickle.dumps(f)), copy.deepcopy(f)):
        assert np.array_equal(twin(q, u, velocity=0.1 * v, t=t), f(q, u, velocity=0.1 * v, t=t))


@pytest.mark.parametrize("kw, message", [
    ({"period": 0.0}, "period must be a positive number of seconds, got 0.0"),
    ({"gain": -1.0}, r"gain must be a positive number \(1/s\), got -1.0"),
    ({"stretch_gain": math.nan}, r"stretch_gain must be a positive number \(1/s\), got nan"),
    ({"min_distance": 0.0}, "min_distance must be a positive number or None, got 0.0"),
    ({"clearance": None}, r"a world's barriers need a clearance >= 0, m, got None"),
    ({"max_distance": -1.0}, r"max_distance must be positive \(inf: no bound on a pair\)"),
])
def test_bad_arguments_are_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        _filter(**kw)
