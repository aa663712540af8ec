"""The exact updates and velocity conversions of deformbench.dynamics, on many random teams: the
double integrator's closed form and velocity tracking, the acceleration limit, the unicycle's
arc and straight limit, the offset-point diffeomorphism and the turn-rate and wheel limits."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import dynamics

#: Random configurations per property (seeded loops: each test draws from its own ``rng``).
DRAWS = 50


def _unicycle_rk4(x, th, v, w, dt, n):
    """The unicycle ODE integrated by n RK4 steps over dt: (x (N, 2), th (N,)) new arrays."""
    def f(state):
        return np.column_stack([v * np.cos(state[:, 2]), v * np.sin(state[:, 2]), w])

    s, h = np.column_stack([x, th]), dt / n
    for _ in range(n):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s[:, :2], s[:, 2]


def test_the_double_integrator_update_is_the_closed_form_for_a_constant_acceleration(rng):
    for _ in range(DRAWS):
        n, d, k = rng.integers(1, 8), rng.integers(2, 4), rng.integers(1, 40)
        q0, v0, a = rng.normal(size=(n, d)), rng.normal(size=(n, d)), rng.normal(size=(n, d))
        dt = rng.uniform(1e-3, 0.1)
        q, v = q0.copy(), v0.copy()
        for _ in range(k):
            dynamics.double_integrator_step(q, v, a, dt)
        t = k * dt
        np.testing.assert_allclose(q, q0 + t * v0 + t * t / 2 * a, rtol=0, atol=1e-12 * k)
        np.testing.assert_allclose(v, v0 + t * a, rtol=0, atol=1e-13 * k)


def test_unclipped_tracking_closes_the_velocity_error_by_one_minus_k_v_dt_per_step(rng):
    for _ in range(DRAWS):
        n, d = rng.integers(1, 8), rng.integers(2, 4)
        q, v, u = rng.normal(size=(n, d)), rng.normal(size=(n, d)), rng.normal(size=(n, d))
        dt, gain = rng.uniform(1e-3, 0.05), rng.uniform(0.1, 10.0)
        for _ in range(20):
            before = v - u
            a, clipped = dynamics.track(u, v, gain, None)
            dynamics.double_integrator_step(q, v, a, dt)
            assert not clipped
            np.testing.assert_allclose(v - u, (1 - gain * dt) * before, rtol=0, atol=1e-14)


def test_a_clipped_acceleration_has_norm_max_accel_and_the_tracking_direction(rng):
    for _ in range(DRAWS):
        n, d = rng.integers(1, 8), rng.integers(2, 4)
        u, v = rng.normal(size=(n, d)) * 5, rng.normal(size=(n, d))
        gain, limit = rng.uniform(1.0, 20.0), rng.uniform(0.1, 5.0)
        free = gain * (u - v)
        a, clipped = dynamics.track(u, v, gain, limit)
        norm, free_norm = np.linalg.norm(a, axis=1), np.linalg.norm(free, axis=1)
        over = free_norm > limit
        assert clipped == bool(over.any())
        assert np.all(norm <= limit * (1 + 1e-15))
        np.testing.assert_allclose(norm[over], limit, rtol=1e-15)
        np.testing.assert_allclose(a[over] / norm[over, None], free[over] / free_norm[over, None], rtol=0, atol=1e-15)
        assert np.array_equal(a[~over], free[~over])


def test_the_acceleration_stays_within_max_accel_on_every_step_of_a_tracking_run(rng):
    for _ in range(DRAWS // 5):
        n, d = rng.integers(1, 8), rng.integers(2, 4)
        q, v = np.zeros((n, d)), np.zeros((n, d))
        gain, limit, dt = rng.uniform(5.0, 50.0), rng.uniform(0.1, 2.0), 0.01
        for _ in range(100):
            u = rng.normal(size=(n, d)) * 3
            a, _ = dynamics.track(u, v, gain, limit)
            assert np.all(np.linalg.norm(a, axis=1) <= limit * (1 + 1e-15))
            dynamics.double_integrator_step(q, v, a, dt)


def test_the_unicycle_arc_equals_a_fine_step_integration_to_1e_9(rng):
    for _ in range(DRAWS // 2):
        n = rng.integers(1, 8)
        x0, th0 = rng.normal(size=(n, 2)), rng.uniform(-np.pi, np.pi, n)
        v, w, dt = rng.normal(size=n), rng.normal(size=n) * 5, rng.uniform(1e-3, 0.2)
        x, th = x0.copy(), th0.copy()
        dynamics.unicycle_step(x, th, v, w, dt)
        fine_x, fine_th = _unicycle_rk4(x0, th0, v, w, dt, 200)
        np.testing.assert_allclose(x, fine_x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(th, fine_th, rtol=0, atol=1e-9)


def test_the_unicycle_arc_is_the_textbook_formula_away_from_straight(rng):
    for _ in range(DRAWS):
        n = rng.integers(1, 8)
        x0, th0 = rng.normal(size=(n, 2)), rng.uniform(-np.pi, np.pi, n)
        v, w = rng.normal(size=n), rng.choice([-1, 1], n) * rng.uniform(0.5, 5.0, n)
        dt = rng.uniform(1e-2, 0.2)
        x, th = x0.copy(), th0.copy()
        dynamics.unicycle_step(x, th, v, w, dt)
        np.testing.assert_allclose(x[:, 0], x0[:, 0] + v / w * (np.sin(th0 + w * dt) - np.sin(th0)), rtol=0, atol=1e-14)
        np.testing.assert_allclose(x[:, 1], x0[:, 1] - v / w * (np.cos(th0 + w * dt) - np.cos(th0)), rtol=0, atol=1e-14)
        np.testing.assert_allclose(th, th0 + w * dt, rtol=0, atol=1e-15)


@pytest.mark.parametrize("w", [0.0, 1e-300, -1e-12, 1e-9])
def test_a_vanishing_turn_rate_drives_the_straight_line_without_cancellation(rng, w):
    n = 6
    x0, th0 = rng.normal(size=(n, 2)), rng.uniform(-np.pi, np.pi, n)
    v, dt = rng.normal(size=n), 0.05
    x, th = x0.copy(), th0.copy()
    dynamics.unicycle_step(x, th, v, np.full(n, w), dt)
    straight = x0 + (v * dt)[:, None] * np.column_stack([np.cos(th0), np.sin(th0)])
    np.testing.assert_allclose(x, straight, rtol=0, atol=1e-15 + abs(w) * dt)
    assert np.all(np.isfinite(x))


def test_the_offset_point_moves_at_the_command_when_no_limit_is_active(rng):
    for _ in range(DRAWS):
        n = rng.integers(1, 8)
        u, th, offset = rng.normal(size=(n, 2)), rng.uniform(-10, 10, n), rng.uniform(0.01, 1.0)
        v, w = dynamics.offset_command(u, th, offset)
        np.testing.assert_allclose(dynamics.offset_velocity(v, w, th, offset), u, rtol=0, atol=1e-14)
        v2, w2, clipped = dynamics.limit_unicycle(v, w, None, None, None)
        assert not clipped and np.array_equal(v2, v) and np.array_equal(w2, w)


def test_the_offset_point_of_a_short_arc_moves_by_the_command_times_dt(rng):
    """The diffeomorphism in the discrete update: over a short step the offset point's
    displacement is u dt to second order in dt."""
    for _ in range(DRAWS):
        n = rng.integers(1, 8)
        u, th, offset = rng.normal(size=(n, 2)), rng.uniform(-np.pi, np.pi, n), rng.uniform(0.05, 1.0)
        x = rng.normal(size=(n, 2))
        p0 = dynamics.offset_point(x, th, offset)
        dt = 1e-6
        dynamics.unicycle_step(x, th, *dynamics.offset_command(u, th, offset), dt)
        np.testing.assert_allclose((dynamics.offset_point(x, th, offset) - p0) / dt, u, rtol=0, atol=1e-4)


def test_the_turn_rate_never_exceeds_max_turn_rate(rng):
    for _ in range(DRAWS):
        n = rng.integers(1, 8)
        u, th, offset = rng.normal(size=(n, 2)) * 3, rng.uniform(-np.pi, np.pi, n), rng.uniform(0.01, 0.2)
        limit = rng.uniform(0.1, 5.0)
        v0, w0 = dynamics.offset_command(u, th, offset)
        v, w, clipped = dynamics.limit_unicycle(v0, w0, limit, None, None)
        assert np.all(np.abs(w) <= limit)
        assert clipped == bool(np.any(np.abs(w0) > limit))
        assert np.array_equal(v, v0)
        np.testing.assert_array_equal(w, np.clip(w0, -limit, limit))


def test_wheel_speeds_are_scaled_within_max_wheel_speed_keeping_the_curvature(rng):
    for _ in range(DRAWS):
        n = rng.integers(1, 8)
        v0, w0 = rng.normal(size=n) * 2, rng.normal(size=n) * 10
        limit, base, turn = rng.uniform(0.1, 1.0), rng.uniform(0.05, 0.3), rng.uniform(1.0, 20.0)
        v, w, clipped = dynamics.limit_unicycle(v0, w0, turn, limit, base)
        wheels = np.abs(np.column_stack([v - w * base / 2, v + w * base / 2]))
        assert np.all(wheels <= limit * (1 + 1e-15)) and np.all(np.abs(w) <= turn)
        w_turn = np.clip(w0, -turn, turn)
        np.testing.assert_allclose(v * w_turn, w * v0, rtol=0, atol=1e-14)  # the same v : w as after the turn limit
        assert clipped == bool(np.any(np.abs(w0) > turn) or np.any(np.abs(v0) + base / 2 * np.abs(w_turn) > limit))
