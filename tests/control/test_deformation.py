"""The control laws: Theorem 1, Props. 2 and 4-6, strategies S1 and S2, transport, saturation.

Directional derivatives are exact: h1 and h2 (eq. 3) are linear in q, so along velocities u the
rates are dH/dt = H(u), the fit's H evaluated on u itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from deformbench import control, shape, simulate
from deformbench.blas import BLOCK as BLAS_BLOCK
from deformbench.control import deformation
from tests.support import random_team

seeds = st.integers(0, 2**32 - 1)
team_sizes = st.integers(3, 10)


def H_rate(c_shape: shape.Shape, u: np.ndarray) -> np.ndarray:
    """dH/dt along velocities u, (N, 2): exact because H is linear in q."""
    return c_shape.H_of(u - u.mean(axis=0))


def setup(seed, n, dim=2):
    rng = np.random.default_rng(seed)
    c = shape.Shape(random_team(rng, n, dim))
    q = random_team(rng, n, dim, spread=2.0)
    return rng, c, q


def regular_polygon(n, radius=1.0):
    a = 2 * np.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(a), np.sin(a)])


# --- the standard law (eq. 11) -------------------------------------------------------------


@given(seeds, st.integers(2, 60), st.floats(0.1, 5.0))
def test_standard_law_is_gain_times_motion_vector(seed, n, k):
    rng, c, q = setup(seed, n)
    gains = rng.uniform(0.5, 2.0, n)
    np.testing.assert_allclose(control.Standard(c, gain=k)(q), k * shape.fit(q, c).d, atol=1e-10)
    np.testing.assert_allclose(
        control.Standard(c, gain=gains)(q), gains[:, None] * shape.fit(q, c).d, atol=1e-10
    )


def test_standard_law_dense_and_vectorised_paths_agree(rng):
    for n in (deformation.DENSE_MAX_N, deformation.DENSE_MAX_N + 1, 500, 2 * BLAS_BLOCK + 3):
        c, q = shape.Shape(random_team(rng, n)), random_team(rng, n)
        law = control.Standard(c, gain=1.3)
        u = law(q)
        np.testing.assert_allclose(u, 1.3 * shape.fit(q, c).d, atol=1e-10)
        assert not np.shares_memory(u, law(q)) and not np.shares_memory(u, q)  # a new array each call
        q32 = q.astype(np.float32)  # any float input, any layout
        np.testing.assert_allclose(control.Standard(c)(q32), shape.fit(q32, c).d, atol=1e-10)
        qf = np.asfortranarray(q)
        np.testing.assert_allclose(control.Standard(c)(qf), shape.fit(q, c).d, atol=1e-10)


@given(seeds, team_sizes)
def test_standard_law_in_3d_descends_the_gradient(seed, n):
    rng, c, q = setup(seed, n, dim=3)
    f = shape.fit(q, c)
    np.testing.assert_allclose(control.Standard(c, gain=2.0)(q), 2.0 * f.d, atol=1e-10)
    # d gamma / dt = grad . u = -k |d|^2 = -2 k gamma (Theorem 1 with equal gains)
    h = 1e-6
    u = control.Standard(c)(q)
    rate = (shape.fit(q + h * u, c).gamma - shape.fit(q - h * u, c).gamma) / (2 * h)
    assert rate == pytest.approx(-2 * f.gamma, rel=1e-5, abs=1e-9)


@given(seeds, team_sizes, st.floats(0.2, 3.0))
def test_prop2_H_and_centroid_constant_under_equal_gains(seed, n, k):
    rng, c, q0 = setup(seed, n)
    dt = 0.5 / k / 10
    traj = simulate(control.Standard(c, gain=k), q0, dt=dt, duration=200 * dt)
    fits = [shape.fit(q, c) for q in traj.q]
    scale = fits[0].s_q + 1.0
    assert max(np.abs(f.H - fits[0].H).max() for f in fits) < 1e-12 * scale
    assert max(np.abs(f.q_o - fits[0].q_o).max() for f in fits) < 1e-12 * (scale + 10)
    # exactly: dH/dt = 0 and d q_o/dt = 0 along the law
    u = control.Standard(c, gain=k)(q0)
    np.testing.assert_allclose(H_rate(c, u), 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(u.mean(axis=0), 0.0, atol=1e-12 * scale)


def test_prop2_and_theorem1_hold_on_the_vectorised_path(rng):
    """Past DENSE_MAX_N and over several BLAS blocks: H and q_o constant, gamma *= (1 - k dt)^2."""
    n, k, dt = BLAS_BLOCK + 5, 1.3, 0.05
    c, q0 = shape.Shape(random_team(rng, n)), random_team(rng, n, spread=2.0)
    traj = simulate(control.Standard(c, gain=k), q0, dt=dt, duration=10 * dt)
    fits = [shape.fit(q, c) for q in traj.q]
    scale = fits[0].s_q + 1.0
    assert max(np.abs(f.H - fits[0].H).max() for f in fits) < 1e-12 * scale
    assert max(np.abs(f.q_o - fits[0].q_o).max() for f in fits) < 1e-12 * (scale + 10)
    gamma = np.array([f.gamma for f in fits])
    np.testing.assert_allclose(gamma[1:], (1 - k * dt) ** 2 * gamma[:-1], rtol=1e-8)


@given(seeds, team_sizes, st.floats(0.2, 3.0), st.floats(0.01, 0.5))
def test_theorem1_gamma_contracts_by_one_minus_k_dt_squared(seed, n, k, kdt):
    rng, c, q0 = setup(seed, n)
    dt = kdt / k
    traj = simulate(control.Standard(c, gain=k), q0, dt=dt, duration=30 * dt)
    gamma = np.array([shape.fit(q, c).gamma for q in traj.q])
    resolved = gamma[:-1] > 1e-10 * gamma[0]  # below that, rounding of q (~1e-16 |q|) dominates
    assert resolved.sum() >= min(30, 10)
    np.testing.assert_allclose(gamma[1:][resolved], ((1 - k * dt) ** 2 * gamma[:-1])[resolved], rtol=1e-8)


@given(seeds, team_sizes, st.floats(0.01, 0.9))
def test_theorem1_unequal_gains_decay_at_least_at_the_k_min_rate(seed, n, kdt):
    rng, c, q0 = setup(seed, n)
    gains = rng.uniform(0.5, 3.0, n)
    k_min, dt = gains.min(), kdt / gains.max()
    law = control.Standard(c, gain=gains)
    # continuous time: d gamma/dt = -sum k_i |d_i|^2 <= -2 k_min gamma (eq. 12)
    f, u = shape.fit(q0, c), law(q0)
    rate = float(np.sum(-f.d * u))
    assert rate == pytest.approx(-np.sum(gains * np.sum(f.d**2, axis=1)))
    assert rate <= -2 * k_min * f.gamma * (1 - 1e-12)
    # Euler with dt k_max <= 1: gamma_{k+1} <= (1 - k_min dt)^2 gamma_k at every step
    traj = simulate(law, q0, dt=dt, duration=40 * dt)
    gamma = np.array([shape.fit(q, c).gamma for q in traj.q])
    resolved = gamma[:-1] > 1e-10 * gamma[0]
    assert np.all(gamma[1:][resolved] <= ((1 - k_min * dt) ** 2 * gamma[:-1] * (1 + 1e-8))[resolved])


@given(seeds, team_sizes)
def test_prop3_bounds_hold_along_trajectories(seed, n):
    rng, c, q0 = setup(seed, n)
    law = control.Phased([(1.0, control.Standard(c)), (2.0, control.FixSize(c, size=1.5)),
                          (3.0, control.Rotate(c, angle=2.0))])
    traj = simulate(law, q0, dt=0.02, duration=3.0)
    for q in traj.q:
        lower, upper = shape.distance_bounds(shape.fit(q, c))
        dist = shape.distances(q)
        assert np.all(lower <= dist + 1e-9) and np.all(dist <= upper + 1e-9)


# --- rotation- and scale-preserving motions (Props. 4, 5) ----------------------------------


@given(seeds, team_sizes)
def test_prop4_rotation_preserving_keeps_alpha(seed, n):
    rng, c, q = setup(seed, n)
    w, k = rng.uniform(0.1, 5.0, n), rng.uniform(0.2, 3)
    u = control.RotationPreserving(c, w=w, gain=k)(q)
    f = shape.fit(q, c)
    np.testing.assert_allclose(u, k * (w[:, None] * (f.c_io @ f.H.T) - f.q_io), atol=1e-10)  # eq. 20
    H, Hd = f.H, H_rate(c, u)
    alpha_rate = (H[0, 0] * Hd[1, 0] - Hd[0, 0] * H[1, 0]) / (H[0, 0] ** 2 + H[1, 0] ** 2)
    assert abs(alpha_rate) < 1e-12 * (1 + np.abs(Hd).max() / np.abs(H).max())


@given(seeds, team_sizes)
def test_prop5_scale_preserving_keeps_s_h(seed, n):
    rng, c, q = setup(seed, n)
    z = rng.normal(size=n) * 3
    law = control.ScalePreserving(c, z=z, gain=rng.uniform(0.2, 3))
    u = law(q)
    H, Hd = shape.fit(q, c).H, H_rate(c, u)
    s_rate = (H[0, 0] * Hd[0, 0] + H[1, 0] * Hd[1, 0]) / math.hypot(H[0, 0], H[1, 0])
    assert abs(s_rate) < 1e-12 * (1 + np.abs(Hd).max())
    f = shape.fit(q, c)
    hc = f.c_io @ f.H.T
    np.testing.assert_allclose(u, law.k * (hc - f.q_io - z[:, None] * shape.perp(hc)), atol=1e-10)


@given(seeds, team_sizes, st.floats(-2.0, 2.0))
def test_spin_turns_alpha_at_the_given_rate_at_constant_scale(seed, n, rate):
    rng, c, q = setup(seed, n)
    u = control.Spin(c, rate=rate, gain=1.7)(q)
    H, Hd = shape.fit(q, c).H, H_rate(c, u)
    s2 = H[0, 0] ** 2 + H[1, 0] ** 2
    assert (H[0, 0] * Hd[1, 0] - Hd[0, 0] * H[1, 0]) / s2 == pytest.approx(rate, abs=1e-10)
    assert (H[0, 0] * Hd[0, 0] + H[1, 0] * Hd[1, 0]) / math.sqrt(s2) == pytest.approx(0.0, abs=1e-10)


# --- the special robot (eq. 28, Prop. 6) and strategies S1, S2 -----------------------------


@given(seeds, team_sizes, st.floats(0.1, 5.0), st.floats(-math.pi, math.pi), st.integers(0, 9))
def test_prop6_H_tracks_H1_exactly(seed, n, s1, a1, robot):
    rng, c, q = setup(seed, n)
    robot = robot % n
    H1 = shape.similarity(s1, a1)
    law = control.Track(c, H1=H1, robot=robot, gain=1.3)
    k_f1 = 1.3 * np.sum(c.c_io[robot] ** 2) / c.c_s
    assert law.k_f1 == pytest.approx(k_f1)
    H = shape.fit(q, c).H
    np.testing.assert_allclose(H_rate(c, law(q)), -k_f1 * (H - H1), atol=1e-10 * (1 + np.abs(H).max()))


@given(seeds, team_sizes)
def test_prop6_fitted_decay_rate_matches_k_f1(seed, n):
    rng, c, q0 = setup(seed, n)
    H1 = shape.similarity(rng.uniform(0.5, 2), rng.uniform(-3, 3))
    law = control.Track(c, H1=H1)
    # Euler: |H - H1| shrinks by exactly (1 - k_f1 dt) a step, a fitted rate of -ln(1 - k_f1 dt) / dt,
    # k_f1 (1 + k_f1 dt / 2 + ...): 0.2 % above k_f1 at k_f1 dt = 4e-3, within the 1 % tolerance
    dt, duration = 4e-3 / max(law.k_f1, 1e-3), 2.0 / max(law.k_f1, 1e-3)
    traj = simulate(law, q0, dt=dt, duration=duration, record_every=10)
    err = np.array([np.linalg.norm(shape.fit(q, c).H - H1) for q in traj.q])
    slope = np.polyfit(traj.t, np.log(err), 1)[0]
    assert -slope == pytest.approx(law.k_f1, rel=0.01)


def test_track_follows_a_time_varying_target(rng):
    c = shape.Shape(regular_polygon(5))
    law = control.Track(c, H1=lambda t: shape.similarity(1.0, 0.1 * t), gain=5.0)
    traj = simulate(law, regular_polygon(5, 1.0), dt=0.01, duration=20.0)
    alpha = shape.fit(traj.q[-1], c).alpha_h
    # first-order tracking of a ramp lags by rate / k_f1
    assert alpha == pytest.approx(0.1 * 20.0 - 0.1 / law.k_f1, abs=2e-3)


@given(seeds, team_sizes, st.floats(0.2, 4.0))
def test_s1_reaches_the_size_without_rotating(seed, n, size):
    rng, c, q0 = setup(seed, n)
    law = control.FixSize(c, size=size)
    f0 = shape.fit(q0, c)
    traj = simulate(law, q0, dt=0.05, duration=10.0, record_every=10)
    alphas = [shape.fit(q, c).alpha_h for q in traj.q]
    np.testing.assert_allclose(alphas, f0.alpha_h, atol=1e-10)
    # exactly: rotation-preserving (Prop. 4) with H tracking s_1 R_h (Prop. 6)
    u = law(q0)
    H, Hd = f0.H, H_rate(c, u)
    assert abs(H[0, 0] * Hd[1, 0] - Hd[0, 0] * H[1, 0]) < 1e-10 * (1 + np.abs(H).max() ** 2)
    k_f1 = np.sum(c.c_io[0] ** 2) / c.c_s
    np.testing.assert_allclose(Hd, -k_f1 * (H - law.s_1 * H / f0.s_h), atol=1e-10 * (1 + np.abs(H).max()))


def test_s1_reaches_the_paper_fig3_size():
    c = shape.Shape(regular_polygon(5, 0.3))
    q0 = regular_polygon(5, 0.5) @ shape.similarity(1.0, 0.4).T + [1.0, -2.0]
    q0[2] += [0.2, -0.1]
    traj = simulate(control.FixSize(c, size=1.0), q0, dt=0.02, duration=100.0)  # k_f1 = 1/5
    f = shape.fit(traj.q[-1], c)
    assert f.s_d == pytest.approx(1.0, rel=1e-6)
    assert f.s_q == pytest.approx(1.0, rel=1e-6) and f.gamma < 1e-10
    assert f.alpha_h == pytest.approx(shape.fit(q0, c).alpha_h, abs=1e-12)


@given(seeds, team_sizes, st.floats(-3.0, 3.0), st.floats(-3.0, -0.2))
def test_s2_rotation_rate_and_scale(seed, n, angle, k_r):
    rng, c, q = setup(seed, n)
    law = control.Rotate(c, angle=angle, k_r=k_r, gain=1.5)
    f = shape.fit(q, c)
    H, Hd = f.H, H_rate(c, law(q))
    s2 = f.s_h**2
    alpha_rate = (H[0, 0] * Hd[1, 0] - Hd[0, 0] * H[1, 0]) / s2
    error = control.wrap(angle - f.alpha_h)
    expected = -1.5 * k_r * np.sum(c.c_io[0] ** 2) / c.c_s * error
    assert alpha_rate == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert (H[0, 0] * Hd[0, 0] + H[1, 0] * Hd[1, 0]) / f.s_h == pytest.approx(0.0, abs=1e-10 * (1 + f.s_h))


def test_s2_reaches_the_angle_without_rescaling():
    c = shape.Shape(regular_polygon(4, 1.0))
    q0 = regular_polygon(4, 0.7) + [[0.05, 0], [0, 0.1], [0, 0], [-0.1, 0]]
    s_h0 = shape.fit(q0, c).s_h
    target = math.radians(150.0)
    traj = simulate(control.Rotate(c, angle=target, k_r=-4.0), q0, dt=2e-3, duration=20.0, record_every=100)
    fits = [shape.fit(q, c) for q in traj.q]
    assert fits[-1].alpha_h == pytest.approx(target, abs=1e-6)
    # s_h is constant in continuous time. Euler turns H by d_alpha = omega dt a step, which
    # scales s_h by sqrt(1 + d_alpha^2): with omega = lam e0 exp(-lam t) that adds up to
    # dt lam e0^2 / 4 (relative), first order in dt.
    lam = 4.0 * 1.0 / 4.0  # -k_c k_r |c_0o|^2 / c_s: exp(-lam t) is 2e-9 at the end
    e0 = target - shape.fit(q0, c).alpha_h
    drift = fits[-1].s_h / s_h0 - 1
    assert drift == pytest.approx(2e-3 * lam * e0**2 / 4, rel=0.05)


def test_wrap_angle():
    assert control.wrap(3 * math.pi) == pytest.approx(math.pi)
    assert control.wrap(-math.pi) == pytest.approx(math.pi)
    assert control.wrap(2 * math.pi - 0.1) == pytest.approx(-0.1)
    assert control.wrap(0.5) == 0.5


def test_wrap_of_an_array_is_the_array_of_the_wraps_of_its_floats():
    a = np.array([[3 * math.pi, -math.pi], [2 * math.pi - 0.1, 0.5]])
    w = control.wrap(a)
    assert w.shape == (2, 2)
    np.testing.assert_allclose(w, [[control.wrap(float(x)) for x in row] for row in a], rtol=0, atol=1e-15)
    assert w[0, 1] == math.pi  # the interval is (-pi, pi] for arrays too


# --- transport and saturation --------------------------------------------------------------


@given(seeds, team_sizes)
def test_centroid_velocity_transports_without_changing_shape_dynamics(seed, n):
    rng, c, q0 = setup(seed, n)
    v = rng.normal(size=2)
    plain = simulate(control.Standard(c), q0, dt=0.05, duration=2.0)
    moved = simulate(control.Standard(c, centroid_velocity=v), q0, dt=0.05, duration=2.0)
    for a, b, t in zip(plain.q, moved.q, moved.t):
        fa, fb = shape.fit(a, c), shape.fit(b, c)
        np.testing.assert_allclose(fb.q_o, fa.q_o + v * t, atol=1e-10)
        np.testing.assert_allclose(fb.H, fa.H, atol=1e-10)
        assert fb.gamma == pytest.approx(fa.gamma, rel=1e-9, abs=1e-15)


@given(seeds, team_sizes, st.floats(0.01, 2.0))
def test_speed_limit_saturates_keeping_direction(seed, n, limit):
    rng, c, q = setup(seed, n)
    free = control.Standard(c, gain=3.0)(q)
    capped = control.Standard(c, gain=3.0, max_speed=limit)(q)
    speed, capped_speed = np.linalg.norm(free, axis=1), np.linalg.norm(capped, axis=1)
    assert np.all(capped_speed <= limit * (1 + 1e-12))
    np.testing.assert_allclose(capped_speed, np.minimum(speed, limit), rtol=1e-12)
    # directions kept: the two commands are parallel and point the same way
    cross = free[:, 0] * capped[:, 1] - free[:, 1] * capped[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-12 * (1 + speed.max()))
    assert np.all(np.einsum("ij,ij->i", free, capped) >= 0)


# --- gripper orientation (eq. 31) ----------------------------------------------------------


def test_orientation_targets_follow_the_chain():
    q = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    theta_d = control.desired_orientations(q)
    np.testing.assert_allclose(theta_d, [0.0, math.pi / 4, 3 * math.pi / 4, math.pi])
    rates = control.orientation_rates(q, np.array([0.1, 0.0, 3.0, -3.0]), gain=2.0)
    np.testing.assert_allclose(rates, 2.0 * np.array([-0.1, math.pi / 4, 3 * math.pi / 4 - 3.0,
                                                      math.pi - (-3.0) - 2 * math.pi]))


@given(seeds, st.integers(2, 10), st.floats(0.1, 5.0))
def test_orientation_law_converges_and_wraps(seed, n, k_a):
    rng = np.random.default_rng(seed)
    q = random_team(rng, n)
    theta = rng.uniform(-math.pi, math.pi, n)
    target = control.desired_orientations(q)
    rates = control.orientation_rates(q, theta, k_a)
    assert np.all(np.abs(rates) <= k_a * math.pi + 1e-12)
    dt = 0.2 / k_a  # the error shrinks by (1 - k_a dt) = 0.8 a step
    for _ in range(200):
        theta = theta + dt * control.orientation_rates(q, theta, k_a)
    np.testing.assert_allclose(np.angle(np.exp(1j * (theta - target))), 0.0, atol=1e-6)


# --- the registry, phases and bad input ----------------------------------------------------


def test_registry_builds_every_law_by_name():
    assert {"standard", "rotation_preserving", "scale_preserving", "track", "fix_size",
            "rotate", "spin"} <= set(control.available())
    c = regular_polygon(4)
    law = control.make("fix_size", c, size=2.0)
    assert isinstance(law, control.FixSize) and law.name == "fix_size"
    with pytest.raises(ValueError, match="unknown control law 'standrad' \\(did you mean 'standard'\\?\\)"):
        control.get("standrad")


def test_a_new_law_is_one_small_registered_class():
    @control.register("test_freeze")
    class Freeze(control.Controller):
        def velocity(self, q, t):
            return np.zeros_like(q)

    try:
        c = regular_polygon(3)
        law = control.make("test_freeze", c, centroid_velocity=[1.0, 0.0])
        np.testing.assert_array_equal(law(c + 1.0, 0.0), [[1.0, 0.0]] * 3)
        with pytest.raises(ValueError, match="registered already"):
            control.register("test_freeze")(Freeze)
    finally:
        from deformbench.control import base

        base._REGISTRY.unregister("test_freeze")


def test_phases_switch_at_their_end_times():
    c = regular_polygon(4)
    a, b = control.Standard(c), control.Spin(c, rate=1.0)
    phased = control.Phased([(1.0, a), (2.0, b)])
    assert [phased.index(t) for t in (0.0, 0.999, 1.0, 1.5, 2.0, 5.0)] == [0, 0, 1, 1, 1, 1]
    q = regular_polygon(4) * 2 + 0.1
    np.testing.assert_array_equal(phased(q, 1.5), b(q, 1.5))
    with pytest.raises(ValueError, match="increase strictly"):
        control.Phased([(2.0, a), (1.0, b)])


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda c: control.Standard(c, gain=0.0), "gain must be one or N = 4 positive numbers"),
        (lambda c: control.Standard(c, gain=[1, 1, -1, 1]), "positive numbers"),
        (lambda c: control.Standard(c, gain=[1, 1]), "N = 4"),
        (lambda c: control.RotationPreserving(c, w=[1, 0, 1, 1]), "w must be one or N = 4 positive"),
        (lambda c: control.RotationPreserving(c, w=-1.0), "positive"),
        (lambda c: control.ScalePreserving(c, z=[0, np.nan, 0, 0]), "finite numbers"),
        (lambda c: control.FixSize(c, size=0.0), "target size must be a positive"),
        (lambda c: control.FixSize(c, size=1.0, robot=7), "index in 0..3"),
        (lambda c: control.Rotate(c, angle=1.0, k_r=0.5), "k_r must be a negative"),
        (lambda c: control.Track(c, H1=np.eye(3)), "(2, 2) matrix"),
        (lambda c: control.Track(c, H1=[[1, 0], [0, 2]]), "must be a similarity"),
        (lambda c: control.Standard(c, max_speed=0), "max_speed must be one or N = 4 positive numbers"),
        (lambda c: control.Standard(c, centroid_velocity=[1.0]), "centroid_velocity must be 2"),
        (lambda c: control.Standard(np.zeros((4, 2))), "c_s = 0"),
    ],
)
def test_bad_parameters_are_refused(build, message):
    with pytest.raises(ValueError) as err:
        build(regular_polygon(4))
    assert message in str(err.value)


def test_special_robot_at_the_centroid_is_refused():
    c = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    with pytest.raises(ValueError, match="robot 0 sits at the centroid"):
        control.FixSize(c, size=1.0)
    assert control.FixSize(c, size=1.0, robot=1).robot == 1


def test_planar_laws_refuse_3d_and_commands_check_shapes():
    c3 = np.random.default_rng(0).normal(size=(4, 3))
    with pytest.raises(ValueError, match="defined for d in \\(2,\\), got a 3D"):
        control.Rotate(c3, angle=1.0)
    law = control.Standard(regular_polygon(4))
    with pytest.raises(ValueError, match="shape \\(4, 2\\), got \\(3, 2\\)"):
        law(np.zeros((3, 2)))
