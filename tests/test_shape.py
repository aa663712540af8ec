"""The Procrustes fit (eqs. 3-10) and the results of Sec. III-IV: Lemmas 1-3, Props. 1 and 3."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from deformbench import shape
from tests.support import random_rotation, random_similarity_image, random_team

seeds = st.integers(0, 2**32 - 1)
team_sizes = st.integers(2, 12)
dims = st.sampled_from([2, 3])


def brute_force_2d(q, c):
    """min over (h1, h2, t) of the SSD of eq. 2, by linear least squares: (gamma, H)."""
    n = len(q)
    A = np.zeros((2 * n, 4))
    A[0::2] = np.column_stack([c[:, 0], -c[:, 1], np.ones(n), np.zeros(n)])
    A[1::2] = np.column_stack([c[:, 1], c[:, 0], np.zeros(n), np.ones(n)])
    x, *_ = np.linalg.lstsq(A, q.reshape(-1), rcond=None)
    r = A @ x - q.reshape(-1)
    return 0.5 * float(r @ r), shape.similarity(math.hypot(x[0], x[1]), math.atan2(x[1], x[0]))


def gamma_of(q, c):
    return shape.fit(q, c).gamma


@given(seeds, team_sizes)
def test_closed_form_is_the_least_squares_optimum(seed, n):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, n), random_team(rng, n, spread=3.0)
    f = shape.fit(q, c)
    gamma, H = brute_force_2d(q, c)
    assert f.gamma == pytest.approx(gamma, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(f.H, H, atol=1e-9)
    # eq. 4 restated, and d of eq. 10 against its definition
    np.testing.assert_allclose(f.d, f.c_io @ f.H.T - f.q_io, atol=1e-12)
    assert f.gamma == pytest.approx(0.5 * np.sum(f.d**2))
    np.testing.assert_allclose(f.destination, f.c_io @ f.H.T + f.q_o, atol=1e-12)


@given(seeds, team_sizes, dims)
def test_lemma1_similarity_images_have_zero_gamma(seed, n, dim):
    rng = np.random.default_rng(seed)
    c = random_team(rng, n, dim)
    q, s, R, t = random_similarity_image(rng, c)
    f = shape.fit(q, c)
    assert f.gamma <= 1e-20 * f.s_q**2 * n
    assert f.s_h == pytest.approx(s, rel=1e-12)
    if dim == 2 or n >= 3:  # two points in 3D leave the rotation about their axis free
        np.testing.assert_allclose(f.H, s * R, atol=1e-10 * s)
    np.testing.assert_allclose(f.d, 0.0, atol=1e-10 * s)


@given(seeds, st.integers(3, 12), dims)
def test_lemma1_other_configurations_have_positive_gamma(seed, n, dim):
    rng = np.random.default_rng(seed)
    c = random_team(rng, n, dim)
    q, *_ = random_similarity_image(rng, c)
    # move one robot off the similarity image: now no similarity maps c onto q
    q[rng.integers(n)] += rng.normal(size=dim) * 0.1 + 0.05
    f = shape.fit(q, c)
    assert f.gamma > 1e-8
    # and gamma is the smallest residual: no other similarity, near H or anywhere, does better
    for _ in range(10):
        Hg = f.s_h * rng.uniform(0.9, 1.1) * random_rotation(rng, dim)
        if dim == 2 and rng.random() < 0.5:
            Hg = shape.similarity(f.s_h * rng.uniform(0.99, 1.01), f.alpha_h + rng.normal() * 1e-2)
        assert 0.5 * np.sum((f.q_io - f.c_io @ Hg.T) ** 2) >= f.gamma - 1e-12


@given(seeds, team_sizes, dims)
def test_lemma2_and_prop1_sizes(seed, n, dim):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, n, dim), random_team(rng, n, dim, spread=2.0)
    f = shape.fit(q, c)
    assert f.gamma == pytest.approx(n / 2 * (f.s_q**2 - f.s_d**2), rel=1e-9, abs=1e-12)
    assert f.s_d <= f.s_q * (1 + 1e-12)
    assert f.s_d == pytest.approx(f.s_h * math.sqrt(f.c_s / n))
    assert f.s_q == pytest.approx(math.sqrt(np.sum(f.q_io**2) / n))


@given(seeds, team_sizes, dims)
def test_lemma3_pairwise_cost(seed, n, dim):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, n, dim), random_team(rng, n, dim)
    f = shape.fit(q, c)
    qij = q[:, None, :] - q[None, :, :]
    cij = c[:, None, :] - c[None, :, :]
    gamma_p = 0.5 * np.sum((qij - cij @ f.H.T) ** 2)
    assert gamma_p == pytest.approx(2 * n * f.gamma, rel=1e-9, abs=1e-12)


@given(seeds, team_sizes, dims)
def test_prop3_distance_bounds(seed, n, dim):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, n, dim), random_team(rng, n, dim)
    f = shape.fit(q, c)
    lower, upper = shape.distance_bounds(f)
    dist = shape.distances(q)
    assert lower.shape == upper.shape == dist.shape == (n, n)
    assert np.all(lower <= dist + 1e-12) and np.all(dist <= upper + 1e-12)
    e = 2 * math.sqrt(n) * math.sqrt(f.gamma)
    np.testing.assert_allclose(upper - lower, 2 * e, atol=1e-12)
    np.testing.assert_allclose(dist, np.linalg.norm(q[:, None] - q[None, :], axis=-1))


@given(seeds, team_sizes, dims)
def test_motion_vector_is_minus_the_gradient(seed, n, dim):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, n, dim), random_team(rng, n, dim)
    f = shape.fit(q, c)
    h = 1e-6
    grad = np.zeros_like(q)
    for i in range(n):
        for j in range(dim):
            dq = np.zeros_like(q)
            dq[i, j] = h
            grad[i, j] = (gamma_of(q + dq, c) - gamma_of(q - dq, c)) / (2 * h)
    np.testing.assert_allclose(f.d, -grad, atol=1e-6 * max(1.0, np.abs(f.d).max()))


@given(seeds, team_sizes, dims, st.floats(0.05, 20.0))
def test_fit_invariances(seed, n, dim, a):
    """fit(a R q + t): gamma scales by a^2, H becomes a R H, d becomes a R d."""
    rng = np.random.default_rng(seed)
    n = max(n, dim)  # in 3D, two points leave a rotation free and H is not unique
    c, q = random_team(rng, n, dim), random_team(rng, n, dim)
    R = random_rotation(rng, dim)
    t = rng.uniform(-10, 10, size=dim)
    f, g = shape.fit(q, c), shape.fit(a * q @ R.T + t, c)
    assert g.gamma == pytest.approx(a**2 * f.gamma, rel=1e-8, abs=1e-12)
    assert g.s_h == pytest.approx(a * f.s_h, rel=1e-9)
    np.testing.assert_allclose(g.H, a * R @ f.H, atol=1e-8 * a * f.s_h)
    np.testing.assert_allclose(g.d, a * f.d @ R.T, atol=1e-8 * a * (1 + np.abs(f.d).max()))
    np.testing.assert_allclose(g.q_o, a * R @ f.q_o + t, atol=1e-9 * a * 10)
    if dim == 2:
        angle = math.atan2(R[1, 0], R[0, 0])
        assert shape.Shape(c).c_s == pytest.approx(f.c_s)
        diff = (g.alpha_h - f.alpha_h - angle + math.pi) % (2 * math.pi) - math.pi
        assert abs(diff) < 1e-9


@given(seeds, st.integers(3, 12))
def test_3d_fit_recovers_random_similarities(seed, n):
    rng = np.random.default_rng(seed)
    c = random_team(rng, n, 3)
    q, s, R, t = random_similarity_image(rng, c)
    f = shape.fit(q, c)
    np.testing.assert_allclose(f.H, s * R, atol=1e-9 * s)
    np.testing.assert_allclose(f.q_o, c.mean(0) @ (s * R).T + t, atol=1e-9 * (1 + s))
    assert f.alpha_h is None


@given(seeds, st.integers(4, 12))
def test_3d_fit_keeps_a_proper_rotation_for_mirror_images(seed, n):
    rng = np.random.default_rng(seed)
    c = random_team(rng, n, 3)
    mirror = np.diag([1.0, 1.0, -1.0])
    q = c @ mirror.T  # a reflection: no proper similarity maps c onto it exactly
    f = shape.fit(q, c)
    R = f.H / f.s_h
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-10)
    # it is the best proper similarity: no random rotation does better
    for _ in range(20):
        Hg = f.s_h * random_rotation(rng, 3)
        assert 0.5 * np.sum((f.q_io - f.c_io @ Hg.T) ** 2) >= f.gamma - 1e-12


@given(seeds, dims)
def test_proper_rotation_is_the_polar_factor_of_a_rotation_and_flips_a_reflection(seed, dim):
    rng = np.random.default_rng(seed)
    R = random_rotation(rng, dim)
    near, trace = shape.proper_rotation(R + 1e-9 * rng.standard_normal((dim, dim)))
    np.testing.assert_allclose(near, R, atol=1e-8)
    assert trace == pytest.approx(dim, abs=1e-7)
    mirror = np.diag([1.0] * (dim - 1) + [-1.0])
    flipped, trace = shape.proper_rotation(R @ mirror)
    assert np.linalg.det(flipped) == pytest.approx(1.0)
    assert trace == pytest.approx(dim - 2.0, abs=1e-9)  # one axis reversed: the best a rotation does


def test_scale_of_a_size_is_the_size_over_the_unit_size_of_eq_7():
    s = shape.Shape([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])  # c_s = 8, N = 4
    assert s.unit_size == math.sqrt(2.0)
    assert s.scale_of(1.0) == 1.0 / math.sqrt(2.0)
    assert shape.fit(s.c * s.scale_of(0.5), s).s_d == pytest.approx(0.5)


@pytest.mark.parametrize("size", [0.0, -1.0, math.nan, math.inf])
def test_scale_of_refuses_a_size_that_is_not_a_positive_number(size):
    with pytest.raises(ValueError, match="target size must be a positive number of metres"):
        shape.Shape([[0.0, 0.0], [1.0, 0.0]]).scale_of(size)


def test_alpha_is_zero_when_the_scale_is_zero():
    c = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    q = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])  # orthogonal to c's images
    f = shape.fit(q, np.array([[0.0, 0], [1, 1], [0, 0], [1, 1]]) - 0.5)
    assert f.s_h == pytest.approx(0.0, abs=1e-15) and f.alpha_h == 0.0
    assert f.gamma == pytest.approx(0.5 * np.sum(f.q_io**2))
    assert shape.fit(c * 2, c).alpha_h == pytest.approx(0.0)


def test_results_are_immutable():
    c = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    f = shape.fit(c + 1, c)
    with pytest.raises(AttributeError):
        f.gamma = 1.0
    with pytest.raises(ValueError):
        f.H[0, 0] = 2.0
    with pytest.raises(ValueError):
        f.d[0, 0] = 2.0


def test_perp_and_similarity():
    a = np.array([[1.0, 2.0], [-3.0, 0.5]])
    np.testing.assert_array_equal(shape.perp(a), [[-2.0, 1.0], [-0.5, -3.0]])
    H = shape.similarity(2.0, math.pi / 2)
    np.testing.assert_allclose(H, [[0.0, -2.0], [2.0, 0.0]], atol=1e-15)


@pytest.mark.parametrize(
    "q, c, message",
    [
        (np.zeros((3, 2)), np.zeros((4, 2)) + np.arange(4)[:, None], "expected N = 4"),
        (np.zeros((4, 3)), np.arange(8.0).reshape(4, 2), "expected d = 2"),
        (np.zeros((0, 2)), np.zeros((0, 2)), "at least N = 1"),
        (np.zeros((3, 2)), np.ones((3, 2)), "all its points at one place (c_s = 0)"),
        (np.zeros((3, 4)), np.arange(12.0).reshape(3, 4), "d = 2 or 3"),
        (np.zeros(6), np.arange(6.0), "(N, d) array"),
        (np.array([[0.0, np.nan], [1, 1], [2, 0]]), np.arange(6.0).reshape(3, 2), "q[0, 1] = nan"),
        (np.zeros((3, 2)), np.array([[0.0, np.inf], [1, 1], [2, 0]]), "must be finite"),
        ([["a", "b"], ["c", "d"]], np.arange(4.0).reshape(2, 2), "array of numbers"),
    ],
)
def test_bad_input_is_refused_with_a_clear_error(q, c, message):
    with pytest.raises(ValueError) as err:
        shape.fit(q, c)
    assert message in str(err.value)


@given(st.integers(0, 2**32 - 1), st.integers(2, 9), st.sampled_from([2, 3]), st.integers(0, 6))
def test_fit_rows_is_fit_of_every_row(seed, n, dim, rows):
    rng = np.random.default_rng(seed)
    c = random_team(rng, n, dim)
    geometry = shape.Shape(c)
    q = np.array([random_team(rng, n, dim, spread=rng.uniform(0.1, 3.0)) for _ in range(rows)]).reshape(rows, n, dim)
    batch = geometry.fit_rows(q)
    lower, upper = shape.distance_bounds(batch)
    assert shape.distances(q).shape == lower.shape == upper.shape == (rows, n, n)
    np.testing.assert_allclose(shape.distances(q), np.reshape([shape.distances(x) for x in q], (rows, n, n)),
                               atol=1e-12)
    for k, row in enumerate(q):
        f = geometry.fit(row)
        for name in ("gamma", "s_h", "s_d", "s_q"):
            assert getattr(batch, name)[k] == pytest.approx(getattr(f, name), rel=1e-12, abs=1e-12)
        if dim == 2:
            assert batch.alpha_h[k] == pytest.approx(f.alpha_h, abs=1e-12)
        np.testing.assert_allclose(batch.H[k], f.H, atol=1e-12)
        np.testing.assert_allclose(batch.q_o[k], f.q_o, atol=1e-12)
        np.testing.assert_allclose(batch.d[k], f.d, atol=1e-11)
        np.testing.assert_allclose(batch.destination[k], f.destination, atol=1e-11)
        np.testing.assert_allclose(geometry.destination(row), f.destination, atol=1e-11)
        lo, up = shape.distance_bounds(f)
        np.testing.assert_allclose(lower[k], lo, atol=1e-11)
        np.testing.assert_allclose(upper[k], up, atol=1e-11)
