"""Formation-control baselines: each converges to its own fixed point and keeps its invariances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deformbench import control, shape, simulate
from tests.support import random_rotation, random_team

seeds = st.integers(0, 2**32 - 1)
#: The 3D properties draw fewer examples: each 3D fit is an SVD, and the 2D tests cover the laws' algebra.
#: At most 20, and no more than the profile's count (tests/conftest.py: 10 fast, 200 thorough).
fewer = settings(max_examples=min(20, settings.default.max_examples))


def setup(seed, n, dim=2):
    rng = np.random.default_rng(seed)
    c = shape.Shape(random_team(rng, n, dim))
    return rng, c, random_team(rng, n, dim, spread=2.0)


def random_graph(rng, n):
    """Edges of a connected graph on n robots: a ring (a path for n = 2) plus random chords."""
    ring = [(i, (i + 1) % n) for i in range(n if n > 2 else 1)]
    chords = [(i, j) for i in range(n) for j in range(i + 2, n - (i == 0)) if rng.random() < 0.3]
    return ring + chords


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
        # dt 0.04: gain * dt = 0.008, a stable Euler step; the team converges to 1e-14 long before 40 s
        traj = simulate(control.Distance(c, scale=1.0, gain=0.2), q0, dt=0.04, duration=40.0, record_every=125)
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


# --- 3D teams: the same laws, with Umeyama's fit (a proper rotation) in place of eq. 3 ---------


@fewer
@given(seeds, st.integers(3, 8))
def test_displacement_3d_converges_to_s_c_with_the_world_orientation(seed, n):
    rng, c, q0 = setup(seed, n, 3)
    law = control.Displacement(c, gain=1.0 / n)
    traj = simulate(law, q0, dt=0.05, duration=30.0, record_every=100)
    s0 = shape.fit(q0, c).s_h  # the first-seen scale is the s_h of Umeyama's fit
    q = traj.q[-1]
    np.testing.assert_allclose(q - q.mean(0), s0 * c.c_io, atol=1e-6)  # rotation vector 0: the world's
    np.testing.assert_allclose(traj.q.mean(axis=1), np.broadcast_to(q0.mean(0), (len(traj.t), 3)), atol=1e-12)


def edge_objective(q, c, edges, R):
    """sum over edges of q_ji . R c_ji for one rotation R, (3, 3), or many, (K, 3, 3)."""
    M = sum(np.outer(q[j] - q[i], c[j] - c[i]) for i, j in edges)  # sum_e q_e c_e^T, (3, 3)
    return np.einsum("...ab,ab->...", R, M)


@settings(max_examples=40)
@given(seeds, st.integers(2, 8), st.booleans())
def test_coordinate_free_3d_rotation_is_the_best_proper_rotation(seed, n, mirrored):
    rng, c, q = setup(seed, n, 3)
    if mirrored:  # a mirror image of c: the best orthogonal map is a reflection, R must not be
        q = c.c * [1.0, 1.0, -1.0] + rng.normal(size=(n, 3)) * 0.01
    edges = random_graph(rng, n)
    R = control.CoordinateFree(c, edges=edges).rotation(q)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    best = edge_objective(q, c.c, edges, R)
    tol = 1e-9 * (1.0 + abs(best))
    # brute force: no random rotation and no small turn of R does better
    others = np.array([random_rotation(rng, 3) for _ in range(100)])
    assert np.all(edge_objective(q, c.c, edges, others) <= best + tol)
    turns = np.array([shape.rotation(axis, sign * 1e-3) @ R for axis in np.eye(3) for sign in (-1, 1)])
    assert np.all(edge_objective(q, c.c, edges, turns) <= best + tol)
    # Kabsch on the edge vectors, enumerated one by one: the same optimum
    M = sum(np.outer(q[j] - q[i], c.c[j] - c.c[i]) for i, j in edges)
    U, _, Vt = np.linalg.svd(M)
    kabsch = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    assert edge_objective(q, c.c, edges, kabsch) == pytest.approx(best, rel=1e-9, abs=1e-12)


@fewer
@given(seeds, st.integers(3, 8))  # two robots leave the turn about their edge free: R is not unique
def test_coordinate_free_3d_is_invariant_to_a_rotation_of_the_world(seed, n):
    rng, c, q = setup(seed, n, 3)
    Q, t = random_rotation(rng, 3), rng.uniform(-5, 5, size=3)
    for scale in (None, 1.3):  # None: the first-seen s_h, itself invariant
        law = control.CoordinateFree(c, edges=random_graph(rng, n), scale=scale)
        u, R = law(q), law.rotation(q)
        law.reset()
        np.testing.assert_allclose(law(q @ Q.T + t), u @ Q.T, atol=1e-9 * (1.0 + np.abs(u).max()))
        np.testing.assert_allclose(law.rotation(q @ Q.T + t), Q @ R, atol=1e-9)


@fewer
@given(seeds, st.integers(3, 8))
def test_coordinate_free_3d_converges_to_a_rotated_copy_at_the_first_scale(seed, n):
    rng, c, q0 = setup(seed, n, 3)
    law = control.CoordinateFree(c, gain=1.0 / n)
    f0 = shape.fit(q0, c)
    traj = simulate(law, q0, dt=0.1, duration=30.0, record_every=300)
    f = shape.fit(traj.q[-1], c)
    assert f.gamma < 1e-10 * (1.0 + f0.gamma)
    assert f.s_h == pytest.approx(f0.s_h, rel=1e-6)
    np.testing.assert_allclose(f.q_o, f0.q_o, atol=1e-10)
    # complete graph: N k (s R_h c_io - q_io), the paper's law with the scale frozen
    law.reset()
    paper_law = f0.c_io @ f0.H.T - f0.q_io
    np.testing.assert_allclose(law(q0), paper_law, atol=1e-10 * (1.0 + np.abs(paper_law).max()))


@fewer
@given(seeds, st.integers(5, 9))
def test_affine_3d_converges_to_an_affine_image(seed, n):
    rng, c, q0 = setup(seed, n, 3)
    law = control.Affine(c)
    eig = np.linalg.eigvalsh(law.omega)
    assert np.all(eig > -1e-12) and np.sum(eig > 1e-9) == n - 4  # PSD of rank N - 4
    np.testing.assert_allclose(law.omega @ c.c, 0.0, atol=1e-10)
    traj = simulate(law, q0, dt=0.1, duration=30.0, record_every=100)
    q = traj.q[-1]
    basis = np.column_stack([c.c, np.ones(n)])
    coef, *_ = np.linalg.lstsq(basis, q, rcond=None)
    np.testing.assert_allclose(basis @ coef, q, atol=1e-8)  # q = A c + b, A (3, 3)
    np.testing.assert_allclose(q.mean(0), q0.mean(0), atol=1e-10)


def test_affine_on_a_planar_3d_shape_converges_to_a_planar_affine_image(rng):
    """A cloth square in a tilted plane: the kernel is span{c_io, 1} of rank 3, the limit planar."""
    grid = np.array([[x, y, 0.0] for x in range(3) for y in range(3)]) * 0.2
    c = shape.Shape(grid @ random_rotation(rng, 3).T + 1.0)
    law = control.Affine(c)
    eig = np.linalg.eigvalsh(law.omega)
    assert np.all(eig > -1e-12) and np.sum(eig > 1e-9) == 9 - 3
    q0 = random_team(rng, 9, 3)
    q = simulate(law, q0, dt=0.1, duration=30.0, record_every=300).q[-1]
    basis = np.column_stack([c.c, np.ones(9)])
    coef, *_ = np.linalg.lstsq(basis, q, rcond=None)
    np.testing.assert_allclose(basis @ coef, q, atol=1e-8)
    assert np.linalg.svd(q - q.mean(0), compute_uv=False)[2] < 1e-8  # in one plane
    np.testing.assert_allclose(q.mean(0), q0.mean(0), atol=1e-10)


@pytest.mark.parametrize("points, message", [
    (np.eye(4, 3) + [0.0, 0.0, 1.0], "needs N >= 5 robots for a non-trivial stress on a non-coplanar 3D shape"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "needs N >= 4 robots"),
    ([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4]], "not collinear"),
])
def test_affine_refuses_3d_shapes_without_a_stress(points, message):
    with pytest.raises(ValueError, match=message):
        control.Affine(points)


@fewer
@given(seeds, st.integers(2, 8))
def test_anchored_3d_converges_to_the_optimal_similarity_at_the_start(seed, n):
    rng, c, q0 = setup(seed, n, 3)
    law = control.Anchored(c, scale=2.0)
    traj = simulate(law, q0, dt=0.05, duration=30.0, record_every=100)
    f0 = shape.fit(q0, c)
    targets = 2.0 * c.c_io @ (f0.H / f0.s_h).T + f0.q_o
    np.testing.assert_allclose(law.targets, targets, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], targets, atol=1e-6)


def distance_potential(law, q, s):
    """V = 1/4 sum over edges of (|q_ij|^2 - s^2 |c_ij|^2)^2, of which the distance law is -k grad V."""
    e = law.A * (shape.distances(q) ** 2 - s**2 * shape.distances(law.shape.c) ** 2)
    return float(np.sum(e * e)) / 8.0


@fewer
@given(seeds, st.integers(2, 7))
def test_distance_3d_descends_its_potential_and_keeps_the_centroid(seed, n):
    rng, c, q0 = setup(seed, n, 3)
    law = control.Distance(c, edges=random_graph(rng, n), scale=1.0, gain=0.5)
    h = 1e-6
    grad = np.zeros((n, 3))
    for i in range(n):
        for a in range(3):
            dq = np.zeros((n, 3))
            dq[i, a] = h
            grad[i, a] = (distance_potential(law, q0 + dq, 1.0) - distance_potential(law, q0 - dq, 1.0)) / (2 * h)
    np.testing.assert_allclose(law(q0), -0.5 * grad, rtol=1e-5, atol=1e-6 * (1.0 + np.abs(grad).max()))
    step = 0.02 / (1.0 + np.abs(law(q0)).max())  # small enough for Euler to descend
    traj = simulate(law, q0, dt=step, duration=200 * step, record_every=10)
    V = [distance_potential(law, q, 1.0) for q in traj.q]
    assert np.all(np.diff(V) <= 1e-12 * V[0])
    np.testing.assert_allclose(traj.q.mean(axis=1), np.broadcast_to(q0.mean(0), (len(traj.t), 3)), atol=1e-10)


def test_distance_3d_converges_near_the_shape(rng):
    for _ in range(2):
        c = shape.Shape(random_team(rng, 6, 3))
        q0 = c.c @ random_rotation(rng, 3).T + rng.normal(size=(6, 3)) * 0.05
        traj = simulate(control.Distance(c, scale=1.0, gain=0.2), q0, dt=0.01, duration=40.0, record_every=500)
        np.testing.assert_allclose(shape.distances(traj.q[-1]), shape.distances(c.c), atol=1e-5)
