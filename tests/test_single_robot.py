"""A team of one robot (issue 24): the shape code's meaning for N = 1 (a single point is similar
to any single point), the config's refusals of what one robot cannot run, and a kinematic run
that moves by centroid_velocity alone."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, runner, shape
from tests.support import write

ONE_ROBOT = """\
simulator: kinematic
duration: 1.0
dt: 0.01
team:
  shape: {points: [[0.5, -1.0]]}
  initial: {points: [[1.0, 2.0]]}
phases:
  - {until: 0.5, strategy: standard, centroid_velocity: [0.2, -0.1]}
  - {strategy: standard}
"""


@pytest.mark.parametrize("dim", [2, 3])
def test_a_single_point_fits_any_position_by_the_identity_with_gamma_and_sizes_zero(dim):
    geometry = shape.Shape(np.full((1, dim), 0.5))
    q = np.arange(1.0, dim + 1.0)[None]  # (1, d)
    rows = np.array([q, q + 3.0, q - 7.5])  # (3, 1, d)
    with np.errstate(all="raise"):
        f = geometry.fit(q)
        batch = geometry.fit_rows(rows)
        lower, upper = shape.distance_bounds(batch)
    assert geometry.c_s == 0.0 and geometry.unit_size == 0.0
    assert (f.gamma, f.s_h, f.s_d, f.s_q, f.c_s) == (0.0, 1.0, 0.0, 0.0, 0.0)
    np.testing.assert_array_equal(f.H, np.eye(dim))
    np.testing.assert_array_equal(f.d, np.zeros((1, dim)))
    np.testing.assert_array_equal(f.destination, q)
    if dim == 2:
        assert f.alpha_h == 0.0 and f.rotation is None
        np.testing.assert_array_equal(batch.alpha_h, np.zeros(3))
    else:
        assert f.alpha_h is None
        np.testing.assert_array_equal(f.rotation, np.zeros(3))
        np.testing.assert_array_equal(batch.rotation, np.zeros((3, 3)))
    np.testing.assert_array_equal(batch.H, np.broadcast_to(np.eye(dim), (3, dim, dim)))
    for key, value in (("gamma", 0.0), ("s_h", 1.0), ("s_d", 0.0), ("s_q", 0.0)):
        np.testing.assert_array_equal(getattr(batch, key), np.full(3, value))
    np.testing.assert_array_equal(batch.q_o, rows[:, 0])
    np.testing.assert_array_equal(batch.destination, rows)
    for a in (shape.distances(rows), lower, upper):
        np.testing.assert_array_equal(a, np.zeros((3, 1, 1)))


def test_a_single_point_has_no_target_size():
    with pytest.raises(ValueError) as err:
        shape.Shape([[0.0, 0.0]]).scale_of(0.3)
    assert str(err.value) == "a single robot has team size 0 at every scale: it has no target size"


def test_no_point_at_all_is_refused():
    with pytest.raises(ValueError) as err:
        shape.Shape(np.zeros((0, 2)))
    assert str(err.value) == "desired shape c needs at least N = 1 point, got N = 0"


def test_one_kinematic_robot_moves_by_centroid_velocity_times_t_and_records_no_pairs(tmp_path):
    result = runner.execute(config.load(write(tmp_path, ONE_ROBOT)))
    t, q = result.data["t"], result.data["q"]
    moving = np.minimum(t, 0.5)[:, None]  # the first phase moves it, the second holds it
    expected = np.array([1.0, 2.0]) + moving * np.array([0.2, -0.1])
    np.testing.assert_allclose(q[:, 0], expected, rtol=0, atol=1e-14)
    assert result.status == "completed" and len(t) == 101
    np.testing.assert_array_equal(result.data["gamma"], np.zeros(101))
    np.testing.assert_array_equal(result.data["distance"], np.zeros((101, 1, 1)))
    s = result.summary
    assert (s["robots"], s["gamma_final"], s["s_d_final"], s["min_distance"], s["max_distance"]) == \
        (1, 0.0, 0.0, None, None)
    assert s["centroid_drift"] == pytest.approx(0.5 * np.hypot(0.2, 0.1), abs=1e-14)


@pytest.mark.parametrize("replace, add, at", [
    (None, "controller: {law: distance}\n", "controller.law: a single robot has no shape to steer"),
    (None, "controller: {law: decoupled}\n", "controller.law: a single robot has no shape to steer"),
    ("{until: 0.5, strategy: standard, centroid_velocity: [0.2, -0.1]}", "{until: 0.5, strategy: fix_size, size: 1}",
     "phases[0].strategy: a single robot has no shape to steer (gamma = 0, team size 0, H = I wherever it is), "
     "so strategy fix_size has nothing to do: use strategy: standard and move the robot with centroid_velocity"),
    ("{strategy: standard}", "{strategy: rotate, angle_deg: 30}", "phases[1].strategy: a single robot"),
    ("{strategy: standard}", "{strategy: track, size: 1}", "phases[1].strategy: a single robot"),
    ("{strategy: standard}", "{strategy: spin, rate_deg_s: 5}", "phases[1].strategy: a single robot"),
    ("{strategy: standard}", "{strategy: decoupled}", "phases[1].strategy: a single robot"),
    (None, "safety: {max_speed: 1.0}\n",
     "safety: the safety filter keeps pairs of robots apart and a single robot has none: remove safety "
     "(team.max_speed limits its speed)"),
    (None, "force_feedback: {limit: 1.0}\n", "force_feedback: force feedback yields the team's scale"),
])
def test_what_one_robot_cannot_run_is_refused_at_its_key(tmp_path, replace, add, at):
    text = ONE_ROBOT.replace(replace, add) if replace else ONE_ROBOT + add
    path = write(tmp_path, text)
    with pytest.raises(config.ConfigError) as err:
        config.load(path)
    assert str(err.value).startswith(f"{path}: {at}")
