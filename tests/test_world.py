"""deformbench.world: obstacle positions, exact signed distances, bounds, and the violation flags
of a recorded run, against brute-force recounts on random configurations."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import world
from deformbench.world import Bounds, Motion, Obstacle, World

#: Points on each side of a box's boundary in the brute-force distance (spacing 5e-4 of a side).
BOUNDARY_SAMPLES = 4001


def _box_boundary(box: Obstacle, t: float) -> np.ndarray:
    """(4 BOUNDARY_SAMPLES, 2) points on the boundary of ``box`` at time t, world frame."""
    hx, hy = box.half
    s = np.linspace(-1.0, 1.0, BOUNDARY_SAMPLES)
    local = np.concatenate([np.stack([hx * s, np.full_like(s, hy)], 1), np.stack([hx * s, np.full_like(s, -hy)], 1),
                            np.stack([np.full_like(s, hx), hy * s], 1), np.stack([np.full_like(s, -hx), hy * s], 1)])
    c, si = np.cos(box.angle), np.sin(box.angle)
    return local @ np.array([[c, si], [-si, c]]) + box.motion.at(t)


def _random_box(rng) -> Obstacle:
    return Obstacle(Motion.constant(rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)), half=rng.uniform(0.05, 1.5, 2),
                    angle=rng.uniform(-np.pi, np.pi))


@pytest.mark.parametrize("seed", range(20))
def test_box_signed_distance_matches_brute_force_boundary_sampling(seed):
    rng = np.random.default_rng(seed)
    box, t = _random_box(rng), rng.uniform(0, 3)
    points = rng.uniform(-5, 5, (100, 2))
    boundary = _box_boundary(box, t)
    nearest = np.min(np.linalg.norm(points[:, None] - boundary[None], axis=-1), axis=1)
    c, s = np.cos(box.angle), np.sin(box.angle)
    rel = points - box.motion.at(t)
    local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], 1)
    inside = np.all(np.abs(local) < box.half, axis=1)
    brute = np.where(inside, -nearest, nearest)
    spacing = 2 * float(np.max(box.half)) / (BOUNDARY_SAMPLES - 1)
    got = box.signed_distance(points, t)
    assert got.shape == (100,)
    assert np.all(np.abs(got - brute) <= spacing)  # the samples lie within spacing / 2 of any boundary point
    assert np.array_equal(got < 0, inside)


@pytest.mark.parametrize("seed", range(10))
def test_box_signed_distance_is_exact_on_its_axes_and_at_corners(seed):
    rng = np.random.default_rng(100 + seed)
    box = _random_box(rng)
    (hx, hy), a = box.half, box.angle
    ex, ey = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    c0 = box.motion.at(0.0)
    k = rng.uniform(0.1, 3.0)
    points = np.array([c0 + (hx + k) * ex, c0 - (hy + k) * ey, c0 + hx * ex + hy * ey + k * (ex + ey) / np.sqrt(2),
                       c0, c0 + 0.5 * hx * ex])
    want = [k, k, k, -min(hx, hy), -min(0.5 * hx, hy)]
    np.testing.assert_allclose(box.signed_distance(points, 0.0), want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_circle_signed_distance_is_the_distance_to_its_centre_less_its_radius(seed):
    rng = np.random.default_rng(200 + seed)
    center, v, r = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(0.1, 2)
    circle = Obstacle(Motion.constant(center, v), radius=r)
    t = rng.uniform(0, 2, 7)
    points = rng.uniform(-4, 4, (7, 5, 2))
    got = circle.signed_distance(points, t)
    want = np.linalg.norm(points - (center + t[:, None] * v)[:, None], axis=-1) - r
    assert got.shape == (7, 5)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)


@pytest.mark.parametrize("seed", range(10))
def test_waypoints_are_reached_exactly_at_their_times_and_held_after_the_last(seed):
    rng = np.random.default_rng(300 + seed)
    times = np.cumsum(rng.uniform(0.1, 1.0, 6))
    points = rng.uniform(-3, 3, (6, 2))
    motion = Motion.waypoints(times, points)
    assert np.array_equal(motion.at(times), points)
    assert np.array_equal(motion.at(times[-1] + np.array([0.5, 100.0])), [points[-1], points[-1]])
    assert np.array_equal(motion.at(0.0), points[0])  # held before the first
    mid = 0.5 * (times[2] + times[3])
    np.testing.assert_allclose(motion.at(mid), 0.5 * (points[2] + points[3]), rtol=0, atol=1e-14)


def test_a_static_obstacle_does_not_move_and_a_moving_one_does():
    assert not Motion.static([1.0, 2.0]).moves
    assert Motion.constant([1.0, 2.0], [0.0, 0.1]).moves and Motion.waypoints([0, 1], [[0, 0], [0, 1]]).moves
    assert np.array_equal(Motion.static([1.0, 2.0]).at(np.array([0.0, 5.0])), [[1.0, 2.0], [1.0, 2.0]])


def test_signed_distances_stack_every_obstacle_and_take_no_obstacles():
    w = World((Obstacle(Motion.static([0, 0]), radius=1.0), Obstacle(Motion.static([3, 0]), half=np.array([1.0, 1.0]))))
    got = world.signed_distances(w, np.array([[0.0, 0.0], [3.0, 3.0]]), 0.0)
    np.testing.assert_allclose(got, [[-1.0, 2.0], [np.sqrt(18) - 1, 2.0]], rtol=0, atol=1e-14)
    assert world.signed_distances(World(), np.zeros((4, 3, 2)), np.zeros(4)).shape == (4, 3, 0)


def test_in_bounds_includes_the_boundary():
    b = Bounds(np.array([-1.0, 0.0]), np.array([1.0, 2.0]))
    points = np.array([[0.0, 1.0], [1.0, 2.0], [-1.0, 0.0], [1.0 + 1e-12, 1.0], [0.0, -1e-12]])
    assert world.in_bounds(b, points).tolist() == [True, True, True, False, False]


def _brute_flags(data, w: World, radius: float) -> dict[str, list[bool]]:
    """The flags, sample by sample and pair by pair, in plain loops."""
    out = {k: [] for k in world.COUNTERS}
    for k, t in enumerate(data["t"]):
        q = data["q"][k]
        n = len(q)
        out["robot_collisions"].append(any(np.linalg.norm(q[i] - q[j]) < 2 * radius or np.array_equal(q[i], q[j])
                                           for i in range(n) for j in range(n) if i != j))
        out["robot_obstacle"].append(any(o.signed_distance(q[i:i + 1], t)[0] < radius
                                         for o in w.obstacles for i in range(n)))
        obj = data.get("object")
        out["object_obstacle"].append(obj is not None and any(o.signed_distance(obj[k, v:v + 1], t)[0] < 0
                                                              for o in w.obstacles for v in range(obj.shape[1])))
        out["boundary_exits"].append(any(not (np.all(q[i] >= w.bounds.lo) and np.all(q[i] <= w.bounds.hi))
                                         for i in range(n)))
        out["at_limit"].append(bool(data["at_limit"][k]) if "at_limit" in data else False)
    return out


@pytest.mark.parametrize("seed", range(12))
def test_flags_equal_a_brute_force_recount(seed):
    rng = np.random.default_rng(400 + seed)
    T, n = 30, 5
    q = rng.uniform(-2, 2, (T, n, 2))
    q[3, 1] = q[3, 0]  # two coinciding robots
    data = {"t": np.arange(T) * 0.1, "q": q, "distance": np.linalg.norm(q[:, :, None] - q[:, None], axis=-1)}
    if seed % 2:
        data["object"] = np.concatenate([rng.uniform(-2, 2, (T, 8, 2)), np.zeros((T, 8, 1))], axis=-1)
        data["at_limit"] = rng.integers(0, 2, T).astype(np.int8)
    w = World((Obstacle(Motion.static(rng.uniform(-1, 1, 2)), radius=rng.uniform(0.1, 0.4)), _random_box(rng),
               Obstacle(Motion.waypoints([0.0, 1.0, 2.0], rng.uniform(-2, 2, (3, 2))), half=rng.uniform(0.1, 0.5, 2))),
              Bounds(np.array([-1.8, -1.8]), np.array([1.8, 1.8])))
    radius = [0.0, 0.05, 0.2][seed % 3]
    got = world.flags(data, w, radius)
    want = _brute_flags(data, w, radius)
    assert list(got) == list(world.COUNTERS)
    assert {k: v.tolist() for k, v in got.items()} == want
    assert got["robot_collisions"][3]


def test_without_a_world_only_collisions_and_limits_are_flagged():
    q = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.3, 0.0]]])
    data = {"t": np.arange(3.0), "q": q, "distance": np.linalg.norm(q[:, :, None] - q[:, None], axis=-1),
            "at_limit": np.array([0, 1, 1], dtype=np.int8)}
    got = world.flags(data, None, 0.2)
    assert {k: v.tolist() for k, v in got.items()} == {
        "robot_collisions": [False, True, True], "robot_obstacle": [False] * 3, "object_obstacle": [False] * 3,
        "boundary_exits": [False] * 3, "at_limit": [False, True, True]}
    assert world.flags(data, None, 0.0)["robot_collisions"].tolist() == [False, True, False]


@pytest.mark.parametrize("seed", range(5))
def test_outlines_lie_on_the_boundary_and_close(seed):
    rng = np.random.default_rng(500 + seed)
    box = _random_box(rng)
    circle = Obstacle(Motion.constant(rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)), radius=rng.uniform(0.1, 2))
    t = rng.uniform(0, 3)
    for obstacle in (box, circle):
        ring = obstacle.outline(t, 64)
        assert ring.shape == (65, 2) and np.array_equal(ring[0], ring[-1])
        np.testing.assert_allclose(obstacle.signed_distance(ring, t), 0.0, rtol=0, atol=1e-12)
    corners = box.outline(t, 64)[::16]  # a box's corners every 16 points
    np.testing.assert_allclose(np.abs(box.signed_distance(corners + 1e-3 * (corners - box.motion.at(t)), t)
                                      - 1e-3 * np.linalg.norm(box.half)), 0.0, atol=1e-12)
    bounds = Bounds(np.array([-1.0, -2.0]), np.array([3.0, 1.0])).outline(64)
    assert bounds.shape == (65, 2) and np.array_equal(bounds[::16],
                                                       [[3, 1], [-1, 1], [-1, -2], [3, -2], [3, 1]])


def test_flags_measure_in_blocks_as_at_once(monkeypatch):
    rng = np.random.default_rng(600)
    T, n = 40, 4
    q = rng.uniform(-2, 2, (T, n, 2))
    data = {"t": np.arange(T) * 0.1, "q": q, "distance": np.linalg.norm(q[:, :, None] - q[:, None], axis=-1),
            "object": np.concatenate([rng.uniform(-2, 2, (T, 6, 2)), np.zeros((T, 6, 1))], axis=-1)}
    w = World((_random_box(rng), Obstacle(Motion.static([0.0, 0.0]), radius=0.5)))
    whole = world.flags(data, w, 0.1)
    monkeypatch.setattr(world, "BLOCK", 7)  # one sample of robots, or of object vertices, a block
    blocks = world.flags(data, w, 0.1)
    assert {k: v.tolist() for k, v in blocks.items()} == {k: v.tolist() for k, v in whole.items()}
    sd = world.signed_distances(w, data["q"], data["t"])
    assert whole["robot_obstacle"].tolist() == np.any(sd < 0.1, axis=(1, 2)).tolist()


def _random_circle(rng) -> Obstacle:
    return Obstacle(Motion.constant(rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)), radius=rng.uniform(0.05, 1.5))


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("make", [_random_box, _random_circle], ids=["box", "circle"])
def test_normal_gives_the_signed_distance_its_gradient_and_hessian(make, seed):
    rng = np.random.default_rng(700 + seed)
    o, t, h = make(rng), rng.uniform(0, 2), 1e-5
    p = o.motion.at(t) + rng.uniform(-3, 3, (200, 2))
    d, n, kappa = o.normal(p, t)
    assert np.array_equal(d, o.signed_distance(p, t))
    steps = h * np.eye(2)
    grad = np.stack([(o.signed_distance(p + e, t) - o.signed_distance(p - e, t)) / (2 * h) for e in steps], axis=-1)
    np.testing.assert_allclose(n, grad, rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.sum(n * n, axis=-1), 1.0, rtol=0, atol=1e-12)
    # the Hessian along the tangent -n_y, n_x is kappa (second difference, h = 1e-4)
    tangent, k = np.stack([-n[:, 1], n[:, 0]], axis=-1), 1e-4
    second = (o.signed_distance(p + k * tangent, t) - 2 * o.signed_distance(p, t)
              + o.signed_distance(p - k * tangent, t)) / k**2
    np.testing.assert_allclose(kappa, second, rtol=1e-3, atol=1e-3)


def test_the_normal_at_a_circles_centre_is_x_with_no_curvature():
    d, n, kappa = Obstacle(Motion.static([1.0, 2.0]), radius=0.5).normal(np.array([[1.0, 2.0]]), 0.0)
    assert d.tolist() == [-0.5] and n.tolist() == [[1.0, 0.0]] and kappa.tolist() == [0.0]


def test_velocity_at_is_the_waypoint_segments_and_the_constant_velocity_after():
    motion = Motion.waypoints([1.0, 2.0, 4.0], [[0.0, 0.0], [1.0, 0.0], [1.0, 4.0]])
    assert motion.velocity_at(0.5).tolist() == [0.0, 0.0]  # held before the first waypoint
    assert motion.velocity_at(1.0).tolist() == [1.0, 0.0] and motion.velocity_at(1.5).tolist() == [1.0, 0.0]
    assert motion.velocity_at(3.0).tolist() == [0.0, 2.0]
    assert motion.velocity_at(4.0).tolist() == [0.0, 0.0]  # held after the last
    assert Motion.constant([1.0, 1.0], [0.3, -0.2]).velocity_at(7.0).tolist() == [0.3, -0.2]
    assert Motion.static([1.0, 1.0]).velocity_at(3.0).tolist() == [0.0, 0.0]
