"""The strategies in 3D (deformbench.control.spatial), checked as the 2D ones are: on many seeded
random teams, against the exact expectations derived in docs/spatial.md."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import control, shape
from deformbench.kinematic import simulate
from deformbench.shape import rotation, rotation_vector
from tests.support import seeds

SEEDS = range(12)
#: Fewer random teams for the tests that run thousands of 3D fits each; the fast suite runs one
#: of them, `make test-slow` the other five.
LONG_SEEDS = seeds(6, fast=1)


def team(seed: int, n: int = 5):
    """A random 3D desired shape c, and positions q0 near a rotated, scaled copy of it."""
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(n, 3))
    R0 = rotation(rng.normal(size=3), rng.uniform(0.2, 2.5))
    q0 = 1.3 * c @ R0.T + rng.normal(size=3) + 0.2 * rng.normal(size=(n, 3))
    return c, q0


def rot(fit) -> np.ndarray:
    return fit.H / fit.s_h


@pytest.mark.parametrize("seed", SEEDS)
def test_rotation_and_its_log_map_are_inverse(seed):
    rng = np.random.default_rng(seed)
    for angle in (1e-10, 1e-3, rng.uniform(0, math.pi), math.pi - 1e-7, math.pi):
        axis = rng.normal(size=3)
        R = rotation(axis, angle)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        v = rotation_vector(R)
        np.testing.assert_allclose(rotation(v, np.linalg.norm(v)) if np.linalg.norm(v) > 0 else np.eye(3), R,
                                   atol=1e-6 if math.pi - angle < 1e-6 else 1e-12)


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_s1_keeps_the_rotation_and_drives_the_scale_exponentially(seed):
    """Each Euler step adds R_h times a symmetric matrix to Sigma: R_h stays, and
    s_h - s_1 shrinks by exactly (1 - k dt |c_0o|^2 / c_s) per step."""
    c, q0 = team(seed)
    S = shape.Shape(c)
    k, dt, steps = 1.3, 2e-3, 200
    law = control.FixSize3(c, size=0.7, gain=k)
    traj = simulate(law, q0, dt=dt, duration=steps * dt)
    fits = [S.fit(q) for q in traj.q]
    R0 = rot(fits[0])
    assert max(np.abs(rot(f) - R0).max() for f in fits) < 1e-10
    rate = 1 - k * dt * float(np.sum(S.c_io[0] ** 2)) / S.c_s
    expected = law.s_1 + (fits[0].s_h - law.s_1) * rate ** np.arange(len(fits))
    np.testing.assert_allclose([f.s_h for f in fits], expected, rtol=1e-9)
    for f, q in zip(fits, traj.q):  # Prop. 3 in 3D
        lower, upper = shape.distance_bounds(f)
        d = shape.distances(q)
        assert np.all(d >= lower - 1e-9) and np.all(d <= upper + 1e-9)


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_spin_turns_the_shape_at_its_rate_and_keeps_the_scale(seed):
    """At the shape, spin3 turns R_h by exp(t [omega]x); the scale changes only by Euler's
    O(dt^2) per step; off the shape gamma decays as exp(-2 k t)."""
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(5, 3))
    S = shape.Shape(c)
    axis, rate, dt, T = rng.normal(size=3), 0.8, 1e-3, 1.0
    law = control.Spin3(c, rate=rate, axis=axis, gain=1.0)
    q0 = 1.5 * c @ rotation(rng.normal(size=3), 1.0).T
    traj = simulate(law, q0, dt=dt, duration=T)
    first, last = S.fit(traj.q[0]), S.fit(traj.q[-1])
    turn = rotation(axis, rate * T)
    assert np.abs(rot(last) - turn @ rot(first)).max() < 2e-3
    assert abs(last.s_h / first.s_h - 1) < 2 * T / dt * (rate * dt) ** 2
    off = c + 0.3 * rng.normal(size=c.shape)
    traj = simulate(law, off, dt=dt, duration=T)
    g = [S.fit(q).gamma for q in (traj.q[0], traj.q[-1])]
    assert g[1] / g[0] == pytest.approx(math.exp(-2 * T), rel=0.02)


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_s2_reaches_the_target_rotation_without_rescaling(seed):
    c, q0 = team(seed)
    S = shape.Shape(c)
    rng = np.random.default_rng(100 + seed)
    target = rotation(rng.normal(size=3), rng.uniform(0.5, 2.5))
    law = control.Rotate3(c, target=target, k_r=-2.0, gain=2.0)
    traj = simulate(law, q0, dt=5e-3, duration=8.0, record_every=1600)
    first, last = S.fit(traj.q[0]), S.fit(traj.q[-1])
    assert np.linalg.norm(rotation_vector(target @ rot(last).T)) < 1e-4
    assert last.s_h == pytest.approx(first.s_h, rel=0.02)
    assert last.gamma < 1e-8 * max(1.0, first.gamma)


@pytest.mark.parametrize("make, message", [
    (lambda c: control.Spin3(c, rate=1.0, axis=[0, 0, 0]), "zero length"),
    (lambda c: control.Spin3(c, rate=1.0, axis=[0, 1]), "three finite numbers"),
    (lambda c: control.Rotate3(c, target=np.diag([1.0, 1.0, -1.0])), "proper rotation"),
    (lambda c: control.Rotate3(c, target=np.eye(3), k_r=1.0), "negative"),
    (lambda c: control.FixSize3(c, size=-1.0), "positive"),
    (lambda c: control.FixSize3(c[:, :2], size=1.0), r"defined for d in \(3,\)"),
])
def test_bad_3d_input_says_what_is_wrong(make, message):
    c = np.random.default_rng(0).normal(size=(4, 3))
    with pytest.raises(ValueError, match=message):
        make(c)


@pytest.mark.parametrize("seed", SEEDS)
def test_standard_law_keeps_H_and_the_centroid_and_gamma_decays_per_step(seed):
    """Prop. 2 and Theorem 1 in 3D: each Euler step moves every q_io along H c_io - q_io, so
    Sigma = sum q_io c_io^T changes by k dt (H C - Sigma), which Umeyama maps to the same H; the
    centroid is fixed and gamma shrinks by exactly (1 - k dt)^2 per step."""
    c, q0 = team(seed)
    S = shape.Shape(c)
    k, dt = 1.7, 0.02
    traj = simulate(control.Standard(c, gain=k), q0, dt=dt, duration=60 * dt)
    fits = [S.fit(q) for q in traj.q]
    assert max(np.abs(f.H - fits[0].H).max() for f in fits) < 1e-12
    assert max(np.abs(f.q_o - fits[0].q_o).max() for f in fits) < 1e-12
    np.testing.assert_allclose([f.gamma for f in fits], fits[0].gamma * (1 - k * dt) ** (2 * np.arange(61)),
                               rtol=1e-9)


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_track3_enforces_the_target_similarity(seed):
    """Prop. 6 in 3D: H goes to H_1 = s_1 R_1 and gamma to 0 from random starts (a random team,
    a random target). At the shape, the scale error shrinks by (1 - k dt |c_0o|^2 / c_s) per
    step as in S1, to Euler's O(dt^2), and the rotation error's angle as exp(k_r t)."""
    c, q0 = team(seed)
    S = shape.Shape(c)
    rng = np.random.default_rng(200 + seed)
    s_1, R_1 = rng.uniform(0.5, 2.0), rotation(rng.normal(size=3), rng.uniform(0.0, 3.0))
    k, k_r, dt = 5.0, -1.2, 1e-2
    robot = int(np.argmax(np.sum(S.c_io**2, axis=1)))  # the scale's rate is k |c_0o|^2 / c_s >= k / N
    law = control.Track3(c, H1=s_1 * R_1, k_r=k_r, gain=k, robot=robot)
    traj = simulate(law, q0, dt=dt, duration=25.0, record_every=2500)
    last = S.fit(traj.q[-1])
    np.testing.assert_allclose(last.H, s_1 * R_1, atol=1e-7)
    assert last.gamma < 1e-12
    # at the shape: both errors decay at their rates
    q = S.c_io @ (0.9 * s_1 * R_1 @ rotation(rng.normal(size=3), 0.4)).T
    f0 = S.fit(q)
    traj = simulate(law, q, dt=dt, duration=1.0, record_every=100)
    f1 = S.fit(traj.q[-1])
    rate = 1 - k * dt * float(np.sum(S.c_io[robot] ** 2)) / S.c_s
    assert (f1.s_h - s_1) / (f0.s_h - s_1) == pytest.approx(rate ** 100, rel=0.02)
    angle = [np.linalg.norm(rotation_vector(R_1 @ (f.H / f.s_h).T)) for f in (f0, f1)]
    assert angle[1] / angle[0] == pytest.approx(math.exp(k_r * 1.0), rel=0.03)


def test_one_special_robot_leaves_the_turn_about_its_point_free():
    """Why track3 does not steer the rotation by one special robot (docs/spatial.md): with
    eq. 28 on robot 0 alone, every H = H_1 R(c_0o, phi) is an equilibrium (every command is
    zero) though H != H_1."""
    rng = np.random.default_rng(7)
    c = rng.normal(size=(5, 3))
    S = shape.Shape(c)
    H1 = 1.2 * rotation(rng.normal(size=3), 0.9)
    for phi in (0.3, 1.0, 2.5):
        H = H1 @ rotation(S.c_io[0], phi)
        q = S.c_io @ H.T + 3.0
        f = S.fit(q)
        np.testing.assert_allclose(f.H, H, atol=1e-12)
        u = 1.0 * f.d
        u[0] = H1 @ S.c_io[0] - f.q_io[0]  # eq. 28 on robot 0
        np.testing.assert_allclose(u, 0.0, atol=1e-12)
        assert np.abs(H - H1).max() > 0.1


@pytest.mark.parametrize("make, message", [
    (lambda c: control.Track3(c, H1=np.diag([1.0, 1.0, -1.0])), "proper rotation"),
    (lambda c: control.Track3(c, H1=np.diag([1.0, 2.0, 1.0])), "similarity"),
    (lambda c: control.Track3(c, H1=np.eye(3), k_r=0.5), "negative"),
    (lambda c: control.Track3(c, H1=np.eye(3), robot=9), "0..3"),
])
def test_bad_track3_input_says_what_is_wrong(make, message):
    c = np.random.default_rng(0).normal(size=(4, 3))
    with pytest.raises(ValueError, match=message):
        make(c)
