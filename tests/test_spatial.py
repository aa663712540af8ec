"""The strategies in 3D (deformbench.control.spatial), checked as the 2D ones are: on many seeded
random teams, against the exact expectations derived in docs/spatial.md."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import control, shape
from deformbench.shape import rotation, rotation_vector
from deformbench.kinematic import simulate

SEEDS = range(12)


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


@pytest.mark.parametrize("seed", SEEDS)
def test_s1_keeps_the_rotation_and_drives_the_scale_exponentially(seed):
    """Each Euler step adds R_h times a symmetric matrix to Sigma: R_h stays, and
    s_h - s_1 shrinks by exactly (1 - k dt |c_0o|^2 / c_s) per step."""
    c, q0 = team(seed)
    S = shape.Shape(c)
    k, dt, steps = 1.3, 1e-3, 400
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


@pytest.mark.parametrize("seed", SEEDS)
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


@pytest.mark.parametrize("seed", SEEDS)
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
