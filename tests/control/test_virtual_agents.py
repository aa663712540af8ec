"""Virtual agents (Herguedas et al. 2022 eq. 30) in both safety filters: points on the team
polygon's edges kept off the obstacles by rows linear in their two robots' commands (the braking-
distance barriers of deformbench.control.barrier on accelerations, the obstacle constraints of
deformbench.control.safety on velocities), so an obstacle cannot pass between two robots; none:
nothing changes."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import world
from deformbench.control.barrier import BarrierFilter
from deformbench.control.safety import SafetyFilter, SafetyStatus
from deformbench.dynamics import double_integrator_step
from tests.support import barrier_rates

BOX = world.Obstacle(world.Motion.constant([3.0, 2.0], [-0.4, 0.3]), half=np.array([0.5, 0.3]), angle=0.4)
CIRCLE = world.Obstacle(world.Motion.waypoints([0.0, 2.0], [[-1.0, 1.0], [0.0, 3.0]]), radius=0.6)
WORLD = world.World((CIRCLE, BOX), world.Bounds(np.array([-6.0, -5.0]), np.array([7.0, 6.0])))
ALPHA = [5.0, 3.0, 4.0, 6.0]


def _filter(n: int = 4, **kw) -> BarrierFilter:
    args = dict(period=0.01, max_accel=ALPHA[:n], min_distance=0.5, max_distance=4.0, world=WORLD, clearance=0.2,
                gain=2.0, stretch_gain=2.0, virtual_agents=3) | kw
    return BarrierFilter(n, **args)


def test_virtual_agents_sit_evenly_on_the_closed_polygons_edges():
    f = _filter()
    q = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 8.0], [0.0, 8.0]])
    assert f.virtual_positions(q).tolist() == [[1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [4.0, 2.0], [4.0, 4.0],
                                               [4.0, 6.0], [3.0, 8.0], [2.0, 8.0], [1.0, 8.0], [0.0, 6.0],
                                               [0.0, 4.0], [0.0, 2.0]]
    assert _filter(2).virtual_positions(q[:2]).tolist() == [[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]  # one edge


def test_each_virtual_agent_has_a_row_per_obstacle_braking_at_its_robots_blend():
    """After the pairs (6 + 6), obstacles (2 x 4) and sides (4 x 4): 3 agents x 4 edges x 2 obstacles,
    robots (i, i + 1 mod 4), a = (1 - nu) alpha_i + nu alpha_j (eq. 38), weights (1 - nu, nu)."""
    f = _filter()
    i, j, a, D, gain, sign, wi, wj = (x[36:] for x in f._rows)
    edge_i, edge_j = np.repeat([0, 1, 2, 3], 3), np.repeat([1, 2, 3, 0], 3)
    nu = np.tile([0.25, 0.5, 0.75], 4)
    assert len(f._rows[0]) == 36 + 24
    assert i.tolist() == 2 * edge_i.tolist() and j.tolist() == 2 * edge_j.tolist()
    assert wj.tolist() == 2 * nu.tolist() and wi.tolist() == 2 * (1.0 - nu).tolist()
    alpha = np.array(ALPHA)
    np.testing.assert_array_equal(a, np.tile(np.abs(1.0 - nu) * alpha[edge_i] + nu * alpha[edge_j], 2))
    assert D.tolist() == [0.2] * 24 and gain.tolist() == [2.0] * 24 and sign.tolist() == [1.0] * 24


@pytest.mark.parametrize("seed", range(20))
def test_a_virtual_agents_row_is_its_barriers_exact_rate(seed):
    """Along random accelerations U of the robots, dh/dt of every virtual agent's barrier (a central
    difference of h along the exact motion, obstacles moving) is b - gamma h - 2 rho_c n . U_v,
    U_v = (1 - nu) U_i + nu U_j."""
    rng = np.random.default_rng(seed)
    f = _filter(virtual_agents=int(rng.integers(1, 5)))
    q, v, u, t = rng.uniform(-4, 4, (4, 2)), rng.uniform(-3, 3, (4, 2)), rng.uniform(-6, 6, (4, 2)), rng.uniform(0, 1.5)
    rate, difference = barrier_rates(f, q, v, u, t)
    virtual = slice(36, None)
    np.testing.assert_allclose(rate[virtual], difference[virtual], rtol=1e-5, atol=1e-4)
    uv = f.virtual_positions(u)  # the rows' acceleration is U_v, obstacle by obstacle
    bars = f.evaluate(q, v, t)
    np.testing.assert_allclose(bars.lhs(u)[virtual], np.einsum("kc,kc->k", bars.coef[virtual], np.tile(uv, (2, 1))),
                               rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_without_virtual_agents_every_row_and_output_is_the_robots_alone(seed):
    """virtual_agents = 0: the rows are bit for bit the first rows of a filter with them, the
    program's matrix is the robots' (coef for U_i, -coef for U_j of a pair), and without obstacles
    virtual agents add nothing: the same rows and the same command, bit for bit."""
    rng = np.random.default_rng(seed)
    q, v, u = rng.uniform(-4, 4, (4, 2)), rng.uniform(-3, 3, (4, 2)), rng.uniform(-6, 6, (4, 2))
    plain, virtual = _filter(virtual_agents=0), _filter(virtual_agents=2)
    a, b = plain.evaluate(q, v, 0.7), virtual.evaluate(q, v, 0.7)
    assert len(a.h) == 36 and len(b.h) == 36 + 16
    for name in ("h", "i", "j", "coef", "b"):
        assert np.array_equal(getattr(a, name), getattr(b, name)[:36])
    A = plain._program(a)[0].toarray()
    expected = np.zeros((36, 8))
    for k in range(36):
        expected[k, 2 * a.i[k]:2 * a.i[k] + 2] += a.coef[k]
        if a.j[k] >= 0:
            expected[k, 2 * a.j[k]:2 * a.j[k] + 2] -= a.coef[k]
    assert np.array_equal(A[:36], expected)
    empty = world.World((), WORLD.bounds)
    walls, walls_virtual = _filter(world=empty, virtual_agents=0), _filter(world=empty, virtual_agents=4)
    assert np.array_equal(walls(q, u, velocity=v), walls_virtual(q, u, velocity=v))
    assert walls.last == walls_virtual.last


def _edge_distance(q: np.ndarray, centre: np.ndarray) -> float:
    """The least distance, m, from ``centre`` (2,) to the segment q[0] q[1], (2, 2)."""
    e = q[1] - q[0]
    s = np.clip((centre - q[0]) @ e / (e @ e), 0.0, 1.0)
    return float(np.linalg.norm(q[0] + s * e - centre))


def _sweep(virtual_agents: int, velocity: bool = False):
    """Two robots 2.4 m apart (at most 3 m) pass either side of a circle (radius 0.4 m at (3, 0),
    clearance 0.2 m) under a PD law to goals beyond it, 4 s at 100 Hz: (the least distance from
    the circle's centre to the edge between them, the least signed distance of a virtual agent
    from the circle, the longest edge, the statuses seen). ``velocity``: single integrators under
    the velocity filter, u_nom = 2 (goal - q)."""
    circle = world.Obstacle(world.Motion.constant([3.0, 0.0], [0.0, 0.0]), radius=0.4)
    scene = dict(period=0.01, min_distance=1.0, max_distance=3.0, world=world.World((circle,), None), clearance=0.2,
                 virtual_agents=virtual_agents)
    f = SafetyFilter(2, 2, **scene) if velocity else BarrierFilter(2, max_accel=5.0, **scene)
    q, v = np.array([[0.0, 1.2], [0.0, -1.2]]), np.zeros((2, 2))
    goal = q + [6.0, 0.0]
    edge, agent, longest, statuses = np.inf, np.inf, 0.0, set()
    for _ in range(400):
        if velocity:
            q = q + 0.01 * f(q, 2.0 * (goal - q))
        else:
            double_integrator_step(q, v, f(q, 4.0 * (goal - q) - 3.0 * v, velocity=v), 0.01)
        statuses.add(f.last.status)
        edge = min(edge, _edge_distance(q, np.array([3.0, 0.0])))
        longest = max(longest, float(np.linalg.norm(q[1] - q[0])))
        agents = q[:1] * (1.0 - _fractions(virtual_agents))[:, None] + q[1:] * _fractions(virtual_agents)[:, None]
        agent = min(agent, float(np.min(circle.signed_distance(agents, 0.0), initial=np.inf)))
    return edge, agent, longest, statuses


def _fractions(per_edge: int) -> np.ndarray:
    """(K,) the fractions k / (K + 1) of the agents on an edge."""
    return np.arange(1, per_edge + 1) / (per_edge + 1.0)


@pytest.mark.parametrize("velocity", [False, True], ids=["barriers", "velocity_filter"])
def test_without_virtual_agents_the_edge_between_two_robots_sweeps_across_a_circle(velocity):
    edge, _, _, statuses = _sweep(0, velocity)
    assert edge < 0.4 and statuses <= {SafetyStatus.OK, SafetyStatus.ACTIVE}  # the circle is inside the team


@pytest.mark.parametrize("velocity", [False, True], ids=["barriers", "velocity_filter"])
@pytest.mark.parametrize("per_edge", [3, pytest.param(5, marks=pytest.mark.slow)])  # fast: 3 (the same rows)
def test_virtual_agents_keep_every_point_of_the_edge_off_the_circle(per_edge, velocity):
    """K agents on the edge (spacing s = L / (K + 1), L <= 3 m) each stay D = 0.2 m off the circle
    (r = 0.4 m): every edge point between two of them is at least sqrt((r + D)^2 - (s / 2)^2) from
    its centre (docs/safety.md), above r while s < 2 sqrt(D (2 r + D)) = 0.8 m."""
    edge, agent, longest, statuses = _sweep(per_edge, velocity)
    spacing = longest / (per_edge + 1)
    assert agent >= 0.2 - 1e-9 and longest <= 3.0
    assert edge >= np.sqrt(0.6**2 - (spacing / 2) ** 2) - 1e-9 > 0.4
    assert SafetyStatus.ACTIVE in statuses and statuses <= {SafetyStatus.OK, SafetyStatus.ACTIVE}


def test_virtual_agents_must_be_a_whole_number():
    for bad in (-1, 2.0, True):
        with pytest.raises(ValueError, match=r"virtual_agents must be a whole number >= 0 \(per edge\), got "):
            _filter(virtual_agents=bad)


@pytest.mark.parametrize("seed", range(10))
def test_the_velocity_filters_virtual_rows_are_the_obstacle_constraint_on_the_blended_command(seed):
    """Each obstacle's rows after its robots': -n_v . u_v <= (rate / T) (d_v - D) - n_v . v_o for
    the agent p_v = (1 - nu) q_i + nu q_j, u_v = (1 - nu) u_i + nu u_j, in the program's matrix."""
    rng = np.random.default_rng(seed)
    q, u, t = rng.uniform(-4, 4, (4, 2)), rng.uniform(-3, 3, (4, 2)), rng.uniform(0, 1.5)
    f = SafetyFilter(4, 2, period=0.01, min_distance=0.5, world=WORLD, clearance=0.2, virtual_agents=2)
    A, b, _, soft = f._program(q, t)
    i, j, nu = np.repeat([0, 1, 2, 3], 2), np.repeat([1, 2, 3, 0], 2), np.tile([1 / 3, 2 / 3], 4)
    pv, uv = q[i] * (1 - nu)[:, None] + q[j] * nu[:, None], u[i] * (1 - nu)[:, None] + u[j] * nu[:, None]
    start = 6  # the pairs' rows, then each obstacle's 4 robots and 8 agents, then the sides
    for k, o in enumerate(WORLD.obstacles):
        d, n, _ = o.normal(pv, t)
        rows = slice(start + 12 * k + 4, start + 12 * (k + 1))
        np.testing.assert_allclose(A[rows] @ u.reshape(-1), -np.einsum("kc,kc->k", n, uv), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(b[rows], 0.5 / 0.01 * (d - 0.2) - n @ o.motion.velocity_at(t), rtol=1e-12)
    assert A.shape[0] == 6 + 2 * 12 + 16 and len(soft) == A.shape[0]


@pytest.mark.parametrize("seed", range(5))
def test_the_velocity_filter_without_virtual_agents_is_the_robots_alone(seed):
    """virtual_agents = 0 or a world without obstacles: the same program and command, bit for bit."""
    rng = np.random.default_rng(seed)
    q, u = rng.uniform(-4, 4, (4, 2)), rng.uniform(-3, 3, (4, 2))
    args = dict(period=0.01, min_distance=0.5, max_distance=4.0, world=WORLD, clearance=0.2)
    plain, virtual = SafetyFilter(4, 2, **args), SafetyFilter(4, 2, **args, virtual_agents=2)
    A, A_v = plain._program(q, 0.7)[0], virtual._program(q, 0.7)[0]
    assert np.array_equal(A[:6 + 4], A_v[:6 + 4]) and A_v.shape[0] == A.shape[0] + 2 * 8
    walls = args | {"world": world.World((), WORLD.bounds)}
    a, b = SafetyFilter(4, 2, **walls), SafetyFilter(4, 2, **walls, virtual_agents=3)
    assert np.array_equal(a(q, u), b(q, u)) and a.last == b.last
    assert np.array_equal(a._program(q, 0.7)[0], b._program(q, 0.7)[0])
