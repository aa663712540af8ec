"""The velocity safety filter on a world: linear barriers on each robot's signed distance from
every obstacle (static or moving) and from each side of the bounds keep the robots the clearance
away over every control period, exactly."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import world
from deformbench.control.safety import SafetyFilter, SafetyStatus

T = 0.05


def _drive(f: SafetyFilter, w: world.World, q, goal, seconds: float):
    """Single integrators steered to ``goal`` at up to 2 m/s through the filter, held T each;
    (final q, the least margin over obstacles and sides at every tenth of a period, statuses)."""
    q, lowest, seen = np.array(q, dtype=float), np.inf, []
    for k in range(int(round(seconds / T))):
        t = k * T
        u = f(q, np.clip(3.0 * (goal - q), -2.0, 2.0), t=t)
        seen.append(f.last.status)
        for tau in np.linspace(0.0, T, 11)[1:]:  # inside the period, not only at its end
            p = q + tau * u
            margins = [world.signed_distances(w, p, t + tau).min(initial=np.inf)]
            if w.bounds is not None:
                margins.append(min((p - w.bounds.lo).min(), (w.bounds.hi - p).min()))
            lowest = min(lowest, *margins)
        q = q + T * u
    return q, lowest, seen


def test_a_robot_stops_the_clearance_off_a_static_box():
    w = world.World((world.Obstacle(world.Motion.static([2.0, 0.0]), half=np.array([0.5, 0.5]), angle=0.3),))
    f = SafetyFilter(1, 2, period=T, world=w, clearance=0.2)
    end, lowest, seen = _drive(f, w, [[0.0, 0.0]], np.array([[4.0, 0.0]]), 4.0)
    assert lowest >= 0.2 - 1e-12 and SafetyStatus.ACTIVE in seen and SafetyStatus.FALLBACK not in seen
    assert w.obstacles[0].signed_distance(end, 4.0)[0] == pytest.approx(0.2, abs=1e-3)  # pressed against it


def test_a_robot_stays_the_clearance_inside_the_bounds():
    w = world.World((), world.Bounds(np.array([-1.0, -1.0]), np.array([1.0, 1.0])))
    f = SafetyFilter(2, 2, period=T, world=w, clearance=0.1, min_distance=0.3)
    end, lowest, _ = _drive(f, w, [[0.0, 0.0], [0.5, 0.0]], np.array([[-3.0, 3.0], [3.0, -3.0]]), 3.0)
    assert lowest >= 0.1 - 1e-12
    np.testing.assert_allclose(np.abs(end), 0.9, rtol=0, atol=1e-3)  # in opposite corners


def test_a_robot_at_rest_steps_out_of_a_moving_obstacles_way():
    moving = world.Obstacle(world.Motion.constant([3.0, 0.1], [-1.0, 0.0]), radius=0.4)
    w = world.World((moving,))
    f = SafetyFilter(1, 2, period=T, world=w, clearance=0.1)
    end, lowest, seen = _drive(f, w, [[0.0, 0.0]], np.array([[0.0, 0.0]]), 6.0)
    assert lowest >= 0.1 - 1e-9 and SafetyStatus.FALLBACK not in seen and SafetyStatus.RELAXED not in seen
    # the obstacle's path covers the start: the robot moved aside, and came back once it had passed
    assert SafetyStatus.ACTIVE in seen and np.linalg.norm(end) < 1e-3


def test_a_robot_inside_the_clearance_is_relaxed_and_moves_out():
    w = world.World((world.Obstacle(world.Motion.static([0.0, 0.0]), radius=0.5),))
    f = SafetyFilter(1, 2, period=T, world=w, clearance=0.2, rate=0.5)
    q = np.array([[0.6, 0.0]])  # 0.1 m off the surface, inside the clearance
    u = f(q, np.zeros((1, 2)), t=0.0)
    assert f.last.status is SafetyStatus.RELAXED and f.last.slack < 1e-9  # no bound is violated by the command
    assert u[0, 0] == pytest.approx(0.5 / T * 0.1, rel=1e-6)  # out at the barrier's rate: (rate / T) 0.1 m


def test_a_command_that_keeps_off_every_obstacle_passes_unchanged_bit_for_bit():
    w = world.World((world.Obstacle(world.Motion.static([2.0, 0.0]), radius=0.5),),
                    world.Bounds(np.array([-5.0, -5.0]), np.array([5.0, 5.0])))
    f = SafetyFilter(1, 2, period=T, world=w, clearance=0.2)
    u = np.array([[-1.0, 0.3]])
    assert f(np.zeros((1, 2)), u, t=0.0) is u and f.last.status is SafetyStatus.OK


def test_a_world_needs_a_planar_team_and_a_clearance():
    w = world.World((world.Obstacle(world.Motion.static([2.0, 0.0]), radius=0.5),))
    with pytest.raises(ValueError, match=r"a world is planar and needs a clearance >= 0, m: got dim 3, clearance 0.0"):
        SafetyFilter(2, 3, period=T, world=w, min_distance=0.1)


#: unicycle_pentagon with robot 1's circle of obstacle_pentagon on its path (hit from t = 4.35 s).
UNICYCLES = ["team.radius=0.05", "world={obstacles: [{shape: circle, center: [-1.1, -0.25], radius: 0.12}]}",
             "duration=9"]


# fast: the single-integrator tests above (the same filter on the offset points' velocities)
@pytest.mark.slow
def test_unicycles_are_kept_off_an_obstacle_through_their_offset_points():
    """The filter acts on the offset points' velocities (a unicycle's offset point is a single
    integrator up to its turn-rate limit, docs/dynamics.md): with it no offset point's disc
    touches the circle that robot 1 runs through without it; the turn-rate limit makes the
    offset points lag the filtered command, reported as relaxed commands, never silent."""
    from deformbench import runner
    from tests.support import shortened

    free = runner.execute(shortened("unicycle_pentagon", 1.0, UNICYCLES))
    kept = runner.execute(shortened("unicycle_pentagon", 1.0,
                                    [*UNICYCLES, "safety={min_distance: 0.1, clearance: 0.08}"]))
    assert free.summary["violations"]["robot_obstacle"] > 0 == kept.summary["violations"]["robot_obstacle"]
    assert kept.summary["safety_status_counts"]["fallback"] == 0
    circle = kept.config.world_geometry.obstacles[0]
    gap = circle.signed_distance(kept.data["q"], kept.data["t"])  # (T, N)
    assert gap.shape == kept.data["q"].shape[:2] and gap.min() > 0.05
