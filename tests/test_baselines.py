"""Formation-control baselines: each converges to its own fixed point and keeps its invariances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import random_team
from deformbench import control, shape, simulate

seeds = st.integers(0, 2**32 - 1)


def setup(seed, n):
    rng = np.random.default_rng(seed)
    c = shape.Shape(random_team(rng, n))
    return rng, c, random_team(rng, n, spread=2.0)


@given(seeds, st.integers(3, 8))
def test_displacement_converges_to_s_c_up_to_translation(seed, n):
    rng, c, q0 = setup(seed, n)
    law = control.Displacement(c, scale=1.5, gain=1.0 / n)
    traj = simulate(law, q0, dt=0.05, duration=30.0, record_every=100)
    q = traj.q[-1]
    np.testing.assert_allclose(q - q.mean(0), 1.5 * c.c_io, atol=1e-6)
    # the centroid never moves on an undirected graph
    np.testing.assert_allclose(traj.q.mean(axis=1), np.broadcast_to(q0.mean(0), (len(traj.t), 2)), atol=1e-12)


def test_displacement_on_a_ring_graph_and_first_seen_scale(rng):
    c = shape.Shape(random_team(rng, 6))
    q0 = random_team(rng, 6)
    ring = [(i, (i + 1) % 6) for i in range(6)]
    law = control.Displacement(c, edges=ring)
    traj = simulate(law, q0, dt=0.05, duration=80.0, record_every=200)
    s0 = shape.fit(q0, c).s_h
    q = traj.q[-1]
    np.testing.assert_allclose(q - q.mean(0), s0 * c.c_io, atol=1e-6)
    # the orientation is the world's: no rotation is left free
    assert shape.fit(q, c).alpha_h == pytest.approx(0.0, abs=1e-6)


@given(seeds, st.integers(3, 8))
def test_coordinate_free_converges_to_a_rotated_scaled_copy(seed, n):
    rng, c, q0 = setup(seed, n)
    law = control.CoordinateFree(c, gain=1.0 / n)
    f0 = shape.fit(q0, c)
    traj = simulate(law, q0, dt=0.05, duration=40.0, record_every=100)
    f = shape.fit(traj.q[-1], c)
    assert f.gamma < 1e-10
    assert f.s_h == pytest.approx(f0.s_h, rel=1e-6)  # the scale frozen at s_h(0)
    np.testing.assert_allclose(f.q_o, f0.q_o, atol=1e-10)  # centroid kept
    # complete graph: N k (s R_h c_io - q_io), the paper's law with the scale frozen
    q = random_team(rng, n)
    law.reset()  # forget s_h(0): the scale is now the s_h of q
    fq = shape.fit(q, c)
    paper_law = fq.c_io @ fq.H.T - fq.q_io  # s R_h c_io - q_io with s = s_h
    np.testing.assert_allclose(law(q), (1.0 / n) * n * paper_law, atol=1e-10)  # gain 1/N


@given(seeds, st.integers(4, 8))
def test_affine_converges_to_an_affine_image(seed, n):
    rng, c, q0 = setup(seed, n)
    law = control.Affine(c, gain=1.0)
    eig = np.linalg.eigvalsh(law.omega)
    assert np.all(eig > -1e-12) and np.sum(eig > 1e-9) == n - 3  # PSD of rank N - 3
    np.testing.assert_allclose(law.omega @ c.c, 0.0, atol=1e-10)  # sum_j w_ij (c_i - c_j) = 0
    traj = simulate(law, q0, dt=0.1, duration=30.0, record_every=100)
    q = traj.q[-1]
    basis = np.column_stack([c.c, np.ones(n)])
    coef, *_ = np.linalg.lstsq(basis, q, rcond=None)
    np.testing.assert_allclose(basis @ coef, q, atol=1e-8)  # q = A c + b
    np.testing.assert_allclose(q.mean(0), q0.mean(0), atol=1e-10)


def test_affine_does_not_preserve_shape():
    c = shape.Shape([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    sheared = c.c @ np.array([[1.0, 0.8], [0.0, 1.0]]).T  # an affine image: an equilibrium
    traj = simulate(control.Affine(c), sheared, dt=0.1, duration=5.0)
    np.testing.assert_allclose(traj.q[-1], sheared, atol=1e-12)
    assert shape.fit(traj.q[-1], c).gamma > 0.05


@given(seeds, st.integers(2, 8))
def test_anchored_converges_to_its_fixed_targets(seed, n):
    rng, c, q0 = setup(seed, n)
    law = control.Anchored(c, scale=2.0)
    traj = simulate(law, q0, dt=0.05, duration=30.0, record_every=100)
    f0 = shape.fit(q0, c)
    targets = 2.0 * c.c_io @ (f0.H / f0.s_h).T + f0.q_o
    np.testing.assert_allclose(law.targets, targets, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], targets, atol=1e-6)
    law.reset()
    assert law.targets is None


def test_anchored_targets_do_not_follow_a_transport():
    """With an external push the anchored team is pulled back; the deformation law is not."""
    c = shape.Shape(random_team(np.random.default_rng(1), 4))
    q0 = c.c + 0.1
    push = control.Anchored(c, centroid_velocity=[0.5, 0.0])
    traj = simulate(push, q0, dt=0.05, duration=20.0)
    # the steady-state lag of a first-order loop under a constant push: v / k
    np.testing.assert_allclose(traj.q[-1] - push.targets, np.tile([0.5, 0.0], (4, 1)), atol=1e-4)
    free = simulate(control.Standard(c, centroid_velocity=[0.5, 0.0]), q0, dt=0.05, duration=20.0)
    np.testing.assert_allclose(free.q[-1].mean(0), q0.mean(0) + [10.0, 0.0], atol=1e-9)


def test_distance_law_converges_near_the_shape_and_keeps_the_centroid(rng):
    for _ in range(10):
        pentagon = [[math.cos(a), math.sin(a)] for a in 2 * math.pi * np.arange(5) / 5]
        c = shape.Shape(pentagon + rng.normal(size=(5, 2)) * 0.1)  # well spread: a clear minimum
        q0 = c.c @ shape.similarity(1.0, rng.uniform(-3, 3)).T + rng.normal(size=(5, 2)) * 0.05
        traj = simulate(control.Distance(c, scale=1.0, gain=0.2), q0, dt=0.01, duration=40.0, record_every=500)
        q = traj.q[-1]
        np.testing.assert_allclose(shape.distances(q), shape.distances(c.c), atol=1e-5)
        np.testing.assert_allclose(q.mean(0), q0.mean(0), atol=1e-10)


def test_distance_law_stalls_in_a_wrong_shape_from_a_collinear_start():
    """The gradient keeps a collinear team on its line: a wrong equilibrium, never the shape."""
    c = shape.Shape([[math.cos(a), math.sin(a)] for a in 2 * math.pi * np.arange(4) / 4])
    q0 = np.column_stack([np.array([0.0, 0.3, 1.1, 2.0]), np.zeros(4)])
    traj = simulate(control.Distance(c, scale=1.0, gain=0.2), q0, dt=0.01, duration=60.0, record_every=1000)
    np.testing.assert_allclose(traj.q[:, :, 1], 0.0, atol=1e-12)
    u = control.Distance(c, scale=1.0, gain=0.2)(traj.q[-1])
    assert np.abs(u).max() < 1e-5  # it stopped,
    assert shape.fit(traj.q[-1], c).gamma > 0.1  # in the wrong shape


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: control.Affine(np.eye(3)[:, :2] * [1, 1]), "needs N >= 4"),
        (lambda: control.Affine([[0, 0], [1, 0], [2, 0], [3, 0]]), "not collinear"),
        (lambda: control.Affine(random_team(np.random.default_rng(0), 4), edges=[(0, 1), (1, 2), (2, 3)]),
         "only the complete sensing graph"),
        (lambda: control.Displacement(np.eye(3)[:, :2], edges=[(0, 1)]), "robots [2] are not linked"),
        (lambda: control.Displacement(np.eye(3)[:, :2], edges=[(0, 5)]), "outside 0..2"),
        (lambda: control.Displacement(np.eye(3)[:, :2], edges=[(1, 1)]), "to itself"),
        (lambda: control.Displacement(np.eye(3)[:, :2], edges=[(0, 1, 2)]), "a pair of robot indices"),
        (lambda: control.Distance(np.eye(3)[:, :2], scale=-1.0), "scale must be a positive"),
    ],
)
def test_bad_baseline_parameters(build, message):
    with pytest.raises(ValueError) as err:
        build()
    assert message in str(err.value)


def test_baselines_are_registered():
    assert {"displacement", "distance", "coordinate_free", "affine", "anchored"} <= set(control.available())
