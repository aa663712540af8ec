"""deformbench.measures: gamma_obj with both fits, the self-intersection test on hand-made and
random polylines against an exact brute force, and the keys a kinematic and a MuJoCo run record."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
import yaml

from deformbench import config, measures, runner, timeseries
from deformbench.config import topology
from deformbench.shape import Shape, proper_rotation
from tests.support import ROD_SCENE, random_rotation, random_similarity_image, random_team

# ---------------------------------------------------------------------------------- gamma_obj


@pytest.mark.parametrize("dim", [2, 3])
def test_gamma_obj_is_zero_for_any_similarity_image_of_the_rest_shape(rng, dim):
    rest = random_team(rng, 30, dim)
    images = np.array([random_similarity_image(rng, rest)[0] for _ in range(20)])
    gamma, _ = measures.gamma_rows(Shape(rest), images)
    assert gamma.shape == (20,)
    np.testing.assert_allclose(gamma, 0.0, atol=1e-9 * np.sum(images**2))


@pytest.mark.parametrize("dim", [2, 3])
def test_gamma_obj_is_the_residual_of_the_similarity_fit(rng, dim):
    rest = random_team(rng, 25, dim)
    nodes = rest + rng.normal(scale=0.3, size=(12, *rest.shape))
    gamma, _ = measures.gamma_rows(Shape(rest), nodes)
    for x, g in zip(nodes, gamma):
        x_o, r_o = x - x.mean(0), rest - rest.mean(0)
        R, trace = proper_rotation(x_o.T @ r_o)  # Umeyama: s = trace / c_s
        residual = x_o - (trace / np.sum(r_o**2)) * r_o @ R.T
        assert g == pytest.approx(0.5 * np.sum(residual**2), rel=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_gamma_obj_rigid_is_zero_for_rigid_motions(rng, dim):
    rest = random_team(rng, 30, dim)
    moved = np.array([rest @ random_rotation(rng, dim).T + rng.uniform(-5, 5, dim) for _ in range(10)])
    gamma, rigid = measures.gamma_rows(Shape(rest), moved)
    np.testing.assert_allclose(rigid, 0.0, atol=1e-9 * np.sum(rest**2))
    np.testing.assert_allclose(gamma, 0.0, atol=1e-9 * np.sum(rest**2))


@pytest.mark.parametrize("dim", [2, 3])
def test_gamma_obj_rigid_of_a_scaled_copy_is_c_s_times_the_scale_error_squared_over_2(rng, dim):
    # |x_o - R r_o|^2 with x_o = k R r_o is (k - 1)^2 c_s: gamma_rigid = c_s (k - 1)^2 / 2
    rest = random_team(rng, 20, dim)
    c_s = float(np.sum((rest - rest.mean(0)) ** 2))
    k = np.array([0.5, 1.0, 1.5, 3.0])
    scaled = np.array([s * rest @ random_rotation(rng, dim).T + 2.0 for s in k])
    gamma, rigid = measures.gamma_rows(Shape(rest), scaled)
    np.testing.assert_allclose(rigid, 0.5 * c_s * (k - 1.0) ** 2, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gamma, 0.0, atol=1e-9 * c_s)
    assert np.all(rigid[k != 1.0] > 0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_gamma_obj_rigid_is_the_residual_of_the_best_rotation_and_translation(rng, dim):
    rest = random_team(rng, 25, dim)
    nodes = 1.3 * rest + rng.normal(scale=0.4, size=(12, *rest.shape))
    _, rigid = measures.gamma_rows(Shape(rest), nodes)
    for x, g in zip(nodes, rigid):
        x_o, r_o = x - x.mean(0), rest - rest.mean(0)
        R = proper_rotation(x_o.T @ r_o)[0]
        assert g == pytest.approx(0.5 * np.sum((x_o - r_o @ R.T) ** 2), rel=1e-10)


def test_a_planar_object_is_fitted_in_its_plane_so_a_mirror_image_is_deformed(rng):
    rest = np.column_stack([random_team(rng, 12, 2), np.full(12, 0.3)])
    mirror = rest * np.array([-1.0, 1.0, 1.0])  # x -> -x: a half turn about y in 3D
    boundary = np.arange(12)
    planar = measures.ObjectMeasure(rest, boundary, closed=False, planar=True)(mirror[None])
    spatial = measures.ObjectMeasure(rest, boundary, closed=False, planar=False)(mirror[None])
    assert planar["gamma_obj"][0] > 0.01
    assert spatial["gamma_obj"][0] == pytest.approx(0.0, abs=1e-12)


# --------------------------------------------------------------------------- self-intersection

SQUARE = [(0, 0), (2, 0), (2, 2), (0, 2)]


@pytest.mark.parametrize("points, closed, crosses", [
    ([(0, 0), (2, 2), (2, 0), (0, 2)], True, True),  # bow-tie
    (SQUARE, True, False),  # convex
    ([(0, 0), (4, 0), (4, 4), (2, 1), (0, 4)], True, False),  # concave, simple
    ([(0, 0), (1, 1), (2, 0), (2, 2), (1, 1), (0, 2)], True, True),  # two vertices at one point
    ([(0, 0), (2, 0), (2, 2), (1, 0), (0, 2)], True, True),  # vertex 3 touches edge 0 inside
    ([(0, 0), (4, 0), (4, 1), (3, 0), (1, 0), (0, 1)], True, True),  # edges 0 and 3 overlap on a line
    ([(2, 0), (3, 0), (3, 1), (0, 1), (0, 0), (2, 0)], False, True),  # collinear, end on end
    ([(0, 0), (1, 0), (1, 1), (2, 1), (2, 0), (3, 0), (3, 2), (0, 2)], True, False),  # collinear, apart
    ([(0, 0), (2, 0), (1, 0)], False, False),  # folding back along the next edge: adjacent
    ([(0, 0), (2, 0), (1, 0), (1, 1)], False, True),  # ... and vertex 2 then lies on edge 0
    ([(3, 2), (3, 2), (3, 1), (2, 3)], False, False),  # a point edge off the other edge's segment
    ([(0, 0), (1, 0), (2, 0)], True, False),  # a triangle (flat): every pair of edges adjacent
    ([(0, 0), (2, 0), (2, 1), (0, 1)], False, False),  # open: the missing closing edge
    ([(0, 2), (2, 2), (0, 0), (2, 0)], False, False),  # a Z: edges 0 and 2 do not meet
    ([(0, 2), (2, 2), (0, 0), (2, 0)], True, True),  # closed, the Z's closing edge crosses its diagonal
    ([(0, 0), (2, 0), (2, 2), (1, -1)], False, True),  # open: the last edge crosses the first
    ([(0, 0), (2, 0), (2, 2), (1, 0)], False, True),  # open: the end touches the first edge
    ([(0, 0), (2, 0), (3, 1), (1, 1), (1, 1e-11)], False, True),  # the end 1e-11 off edge 0: in the band
])
def test_self_intersection_on_hand_made_polylines(points, closed, crosses):
    p = np.array(points, dtype=float)[None]
    assert measures.self_intersecting(p, closed).tolist() == [crosses]


@pytest.mark.parametrize("closed, m, pairs", [(True, 3, 0), (True, 4, 2), (True, 6, 9), (False, 2, 0),
                                              (False, 3, 0), (False, 4, 1), (False, 6, 6)])
def test_edge_pairs_are_every_pair_sharing_no_vertex(closed, m, pairs):
    i, j = measures.edge_pairs(m, closed)
    edges = m if closed else m - 1
    ends = [{k, (k + 1) % m} for k in range(edges)]
    assert len(i) == pairs
    assert {(a, b) for a, b in zip(i.tolist(), j.tolist())} == {
        (a, b) for a, b in itertools.combinations(range(edges), 2) if not ends[a] & ends[b]}


def _meet_exactly(a, b, c, d) -> bool:
    """Whether closed segments ab and cd share a point, in rationals: p + t r = s + u w."""
    a, b, c, d = ([Fraction(float(x)) for x in p] for p in (a, b, c, d))
    r, w, cs = (b[0] - a[0], b[1] - a[1]), (d[0] - c[0], d[1] - c[1]), (c[0] - a[0], c[1] - a[1])
    den = r[0] * w[1] - r[1] * w[0]
    if den != 0:
        t, u = (cs[0] * w[1] - cs[1] * w[0]) / den, (cs[0] * r[1] - cs[1] * r[0]) / den
        return 0 <= t <= 1 and 0 <= u <= 1
    if cs[0] * r[1] - cs[1] * r[0] != 0 or cs[0] * w[1] - cs[1] * w[0] != 0:
        return False  # parallel, on different lines
    points = [a, b, c, d]
    if a == b and c == d:
        return a == c
    axis = max(range(2), key=lambda k: max(p[k] for p in points) - min(p[k] for p in points))
    lo1, hi1 = sorted((a[axis], b[axis]))
    lo2, hi2 = sorted((c[axis], d[axis]))
    return max(lo1, lo2) <= min(hi1, hi2)


def _brute_force(p: np.ndarray, closed: bool) -> bool:
    m = len(p)
    edges = [(k, (k + 1) % m) for k in range(m if closed else m - 1)]
    return any(_meet_exactly(p[e[0]], p[e[1]], p[f[0]], p[f[1]])
               for e, f in itertools.combinations(edges, 2) if not set(e) & set(f))


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("grid", [False, True])
def test_self_intersection_matches_an_exact_brute_force_on_random_polylines(rng, closed, grid):
    # on a 4 x 4 integer grid, touching and collinear edges are frequent and float64 is exact
    outcomes = set()
    for m in range(3, 10):
        p = rng.integers(0, 4, size=(60, m, 2)).astype(float) if grid else rng.normal(size=(60, m, 2))
        expected = [_brute_force(row, closed) for row in p]
        assert measures.self_intersecting(p, closed).tolist() == expected
        outcomes |= set(expected)
    assert outcomes == {True, False}  # both simple and self-intersecting polylines were drawn


def _pairwise(p: np.ndarray, closed: bool) -> np.ndarray:
    """(T,) bool: :func:`measures._meet` on every pair of non-adjacent edges of ``p`` (T, M, 2),
    none pruned."""
    m = p.shape[1]
    i, j = measures.edge_pairs(m, closed)
    nxt = (np.arange(m) + 1) % m
    return measures._meet(p[:, i], p[:, nxt[i]], p[:, j], p[:, nxt[j]]).any(axis=1)


def _jittered_polygons(rng, rows: int, m: int, scale: float) -> np.ndarray:
    """(rows, m, 2) regular m-gons (opposite edges parallel for even m), each vertex moved by
    normal noise of ``scale`` times the radius."""
    angle = 2 * np.pi * np.arange(m) / m + rng.uniform(0, 2 * np.pi, (rows, 1))
    polygon = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    return polygon + rng.normal(scale=scale, size=polygon.shape)


def _nearly_collinear(rng, rows: int, m: int) -> np.ndarray:
    """(rows, m, 2) points spread along a random line, each moved off it by up to 1e-10 of the
    spread: edges whose orientations sit around COLLINEAR's band."""
    along = rng.uniform(-1, 1, (rows, m, 1))
    across = rng.uniform(-1e-10, 1e-10, (rows, m, 1)) * rng.choice([0.0, 1.0, 30.0], (rows, 1, 1))
    direction = rng.normal(size=(rows, 1, 2))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    normal = direction[..., ::-1] * [1, -1]
    return along * direction + across * normal


def _polylines(rng, kind: str, m: int) -> np.ndarray:
    """(80, m, 2) random polylines of one ``kind``."""
    if kind == "normal":
        return rng.normal(size=(80, m, 2))
    if kind == "grid":
        return rng.integers(0, 4, size=(80, m, 2)).astype(float)
    if kind.startswith("ring"):
        return _jittered_polygons(rng, 80, m, 1e-9 if kind == "ring_1e-9" else 0.2)
    return _nearly_collinear(rng, 80, m) + (1e9 if kind == "far" else 0.0)  # far: the coordinates' ulp 1e-7


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("kind", ["normal", "grid", "ring", "ring_1e-9", "collinear", "far"])
def test_self_intersection_is_the_pairwise_test_of_every_edge_pair(rng, closed, kind):
    # the pruned test (boxes apart by a margin, nearly parallel pairs kept) says what the test
    # of every pair says, bit for bit, on polylines that cross, touch, or sit within the
    # collinear band
    outcomes = set()
    for m in (4, 5, 8, 13, 40):
        p = _polylines(rng, kind, m)
        expected = _pairwise(p, closed)
        np.testing.assert_array_equal(measures.self_intersecting(p, closed), expected)
        outcomes |= set(expected.tolist())
    assert outcomes == ({False} if kind == "ring_1e-9" else {True, False})  # the nearly regular ones are simple


def test_nearly_parallel_edges_the_band_accepts_far_apart_are_still_tested():
    # edge 0 (x in [-2, -1], on y = 0) and edge 2 (x in [-0.6, 10], at 3e-10 rad to it) are
    # 0.4 apart, yet both of edge 0's ends lie within the collinear band of edge 2's line
    # and edge 2 crosses edge 0's line: the rule counts the pair, so no box may prune it
    s = 3e-10
    c = np.sqrt(1 - s * s)
    p = np.array([[(-2, 0), (-1, 0), (10 * c, 10 * s), (-0.6 * c, -0.6 * s)]])
    assert _pairwise(p, False).tolist() == [True]
    assert measures.self_intersecting(p, False).tolist() == [True]


def test_a_regular_40_gon_tests_only_its_20_pairs_of_opposite_edges():
    # every other pair's boxes are apart: only the parallel ones are left for the exact test
    m = 40
    angle = 2 * np.pi * np.arange(m) / m + 0.1
    p = 0.25 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)[None]
    i, j = measures.edge_pairs(m, True)
    pairs = np.zeros((m, m), dtype=bool)
    pairs[i, j] = True
    t, e, f = measures._candidates(p, (np.arange(m) + 1) % m, pairs)
    assert t.tolist() == [0] * 20
    assert list(zip(e.tolist(), f.tolist())) == [(k, k + 20) for k in range(20)]


def test_self_intersection_is_the_same_whatever_the_block_of_samples(rng, monkeypatch):
    p = rng.normal(size=(50, 7, 2))
    whole = measures.self_intersecting(p, True)
    monkeypatch.setattr(measures, "CELLS", 13)  # 1 sample at a time
    np.testing.assert_array_equal(measures.self_intersecting(p, True), whole)


def test_a_3d_polygon_is_tested_in_its_best_fit_plane(rng):
    flat = np.array([[(0, 0), (2, 2), (2, 0), (0, 2)], SQUARE], dtype=float)  # a bow-tie, a square
    tilted = np.concatenate([flat - 1.0, np.zeros((2, 4, 1))], axis=-1) @ random_rotation(rng, 3).T + 4.0
    assert measures.self_intersecting(tilted, True).tolist() == [True, False]


def test_team_rows_flag_the_robots_polygon_as_int8():
    q = np.array([[(0, 0), (2, 2), (2, 0), (0, 2)], SQUARE], dtype=float)
    flags = measures.team_rows(q)
    assert flags.dtype == np.int8 and flags.tolist() == [1, 0]


def test_object_boundary_of_a_sheet_is_its_border_loop():
    # a 3 x 3 sheet whose centre vertex moves far out: the border loop is untouched, no crossing;
    # moving a border vertex across the opposite side makes the loop cross itself
    corners = [[0, 0], [1, 0], [1, 1], [0, 1]]
    obj = config.validate({"simulator": "mujoco", "duration": 1.0, "dt": 0.002, "team": {"shape": {"points": corners}},
                           "object": {"kind": "sheet", "vertices": 3}}).object
    rest = topology.rest_vertices(obj)
    measure = measures.ObjectMeasure(rest, topology.contour(obj), closed=True, planar=True)
    centre, far = rest.copy(), rest.copy()
    centre[4, 0] += 5.0
    far[1, 0] += 5.0  # (ix 0, iy 1): the middle of the left side, past the right side
    flags = measure(np.array([rest, centre, far]))["object_self_intersects"]
    assert flags.tolist() == [0, 0, 1]


# ------------------------------------------------------------------------------------ runs

BOW_TIE = """\
duration: 2.0
dt: 0.01
team:
  shape: {points: [[0, 0], [1, 0], [1, 1], [0, 1]]}
  initial: {points: [[0, 0], [1, 1], [1, 0], [0, 1]]}
controller: {law: deformation, gain: 1.0}
record: {every: 0.1}
"""


def test_a_kinematic_run_records_and_counts_the_team_polygon_crossings():
    cfg = config.validate(yaml.safe_load(BOW_TIE), "bow_tie")
    result = runner.execute(cfg)
    flags = result.data["team_self_intersects"]
    assert timeseries.shapes(cfg)["team_self_intersects"] == (None,)
    assert flags.shape == (21,) and flags.dtype == np.int8
    assert flags[0] == 1  # the bow-tie start
    expected = [_brute_force(q, True) for q in result.data["q"]]
    assert flags.astype(bool).tolist() == expected
    assert result.summary["team_self_intersecting"] == sum(expected)
    assert "gamma_obj" not in result.data and result.summary["gamma_obj_mean"] is None




def test_a_mujoco_run_records_gamma_obj_against_the_rest_shape_not_the_start(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo would drop MUJOCO_LOG.TXT here
    cfg = config.validate(yaml.safe_load(ROD_SCENE) | {"duration": 0.3}, "rod")
    result = runner.execute(cfg)
    data, s = result.data, result.summary
    shapes = timeseries.shapes(cfg)
    for key in ("gamma_obj", "gamma_obj_rigid", "object_self_intersects", "team_self_intersects"):
        assert data[key].shape == (16,) and shapes[key] == (None,)
        assert data[key].dtype == timeseries.KEYS[key].dtype
    rest = topology.rest_vertices(cfg.object)[:, :2]
    gamma, rigid = measures.gamma_rows(Shape(rest), data["object"][:, :, :2])
    np.testing.assert_array_equal(data["gamma_obj"], gamma)
    np.testing.assert_array_equal(data["gamma_obj_rigid"], rigid)
    start = Shape(rest).fit(cfg.object.start_vertices()[:, :2]).gamma  # the 90 degree arc, > 0
    assert start > 1e-3 and data["gamma_obj"][0] == pytest.approx(start, rel=1e-3)
    assert s["gamma_obj_mean"] == pytest.approx(float(np.mean(gamma)))
    assert s["gamma_obj_max"] == float(np.max(gamma)) and s["gamma_obj_rigid_max"] == float(np.max(rigid))
    assert s["object_self_intersecting"] == 0 and s["team_self_intersecting"] == 0


def test_a_straight_row_of_points_with_rounding_is_collinear_not_crossed():
    """Points on one line but off it by rounding (a straight border row of particles turned by an
    angle): disjoint segments along the row never count as meeting, whatever the rounding."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        angle, offset = rng.uniform(0, 2 * np.pi), rng.uniform(-1, 1, 2)
        along = np.linspace(0.0, 0.4, 10)
        row = offset + np.outer(along, [np.cos(angle), np.sin(angle)])
        assert not measures.self_intersecting(row[None], closed=False)[0]
