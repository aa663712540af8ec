"""The run metrics on trajectories computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import metrics, shape


def two_robot_run():
    """Two robots: robot 0 walks 3-4-5 triangles, robot 1 stays; u recorded as given."""
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([[[0.0, 0.0], [10.0, 0.0]], [[3.0, 4.0], [10.0, 0.0]], [[6.0, 8.0], [10.0, 0.0]]])
    u = np.array([[[1.0, 0.0], [0.0, 0.0]], [[0.0, 2.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]])
    d = np.linalg.norm(q[:, :, None] - q[:, None, :], axis=-1)
    return {
        "t": t,
        "q": q,
        "u": u,
        "gamma": np.array([4.0, 1.0, 0.02]),
        "s_d": np.array([1.0, 1.5, 0.5]),
        "alpha_h": np.array([3.0, -3.0, -2.5]),  # crosses the pi cut: unwrapped change
        "centroid": q.mean(axis=1),
        "distance": d,
        "distance_lower": d - 1.0,
        "distance_upper": d + np.array([1.0, 1.0, -1.0])[:, None, None],  # last sample violated
        "grasp_force": np.array([[[3.0, 4.0], [0.0, 0.0]], [[0.0, 1.0], [6.0, 8.0]], [[0, 0], [0, 0]]]),
        "strain": np.array([[0.01, -0.03], [0.0, 0.02], [0.0, 0.0]]),
    }


def test_metrics_on_a_hand_computed_run():
    m = metrics.summarize(two_robot_run())
    assert m["gamma_ratio"] == pytest.approx(0.005)
    assert m["time_to_1pct"] == 2.0
    assert m["path_length"] == pytest.approx(10.0)
    # |u|^2 = 1, 4, 1: trapezoid = (1 + 4) / 2 + (4 + 1) / 2
    assert m["control_effort"] == pytest.approx(5.0)
    assert m["centroid_drift"] == pytest.approx(5.0)  # the centroid moves half of robot 0's 10 m
    assert m["alpha_change"] == pytest.approx(2 * math.pi - 5.5)
    assert m["size_change"] == pytest.approx(0.5)
    assert m["min_distance"] == pytest.approx(math.hypot(7, 4))
    assert m["max_distance"] == pytest.approx(10.0)
    assert m["bound_violations"] == 2  # both ordered pairs of the last sample
    assert m["peak_grasp_force"] == pytest.approx(10.0)
    assert m["mean_grasp_force"] == pytest.approx((5 + 0 + 1 + 10 + 0 + 0) / 6)
    assert m["peak_strain"] == pytest.approx(0.03)
    assert m["peak_bending_energy"] is None  # not recorded


def test_undefined_metrics_are_none():
    run = two_robot_run()
    run["gamma"] = np.array([0.0, 0.0, 0.0])
    m = metrics.summarize(run)
    assert m["gamma_ratio"] is None
    assert m["time_to_1pct"] == 0.0
    run["gamma"] = np.array([1.0, 0.5, 0.1])
    assert metrics.summarize(run)["time_to_1pct"] is None
    run["gamma"] = np.array([1e-28, 1e-20, 1e-29])  # a start in shape, up to rounding (spread: 50 m^2)
    assert metrics.summarize(run)["gamma_ratio"] is None
    assert metrics.summarize(run)["time_to_1pct"] == 0.0
    run["gamma"] = np.array([1e-9, 1e-20, 1e-29])  # a small deformation, far above rounding
    assert metrics.summarize(run)["gamma_ratio"] == pytest.approx(1e-20)
    short = {k: v[:1] for k, v in two_robot_run().items()}
    assert all(v is None for v in metrics.summarize(short).values())


def test_every_metric_is_documented_and_named_once():
    names = [m.name for m in metrics.METRICS]
    assert len(names) == len(set(names))
    assert all(m.description and m.better in ("lower", "higher", None) for m in metrics.METRICS)


def three_d_run():
    """Robot 0 walks 3-4-12 steps in 3D, robot 1 stays; H turns by 90 degrees about x, then y."""
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 20.0]], [[3.0, 4.0, 12.0], [0.0, 0.0, 20.0]],
                  [[6.0, 8.0, 24.0], [0.0, 0.0, 20.0]]])
    d = np.linalg.norm(q[:, :, None] - q[:, None, :], axis=-1)
    return {
        "t": t, "q": q, "u": np.zeros_like(q), "gamma": np.array([2.0, 1.0, 0.01]), "s_d": np.ones(3),
        "rotation": np.array([[math.pi / 2, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, math.pi / 2, 0.0]]),
        "centroid": q.mean(axis=1), "distance": d, "distance_lower": d - 1.0, "distance_upper": d + 1.0,
        "grasp_force": np.tile([[[2.0, 3.0, 6.0], [0.0, 0.0, 0.0]]], (3, 1, 1)),
    }


def test_metrics_on_a_hand_computed_3d_run():
    m = metrics.summarize(three_d_run())
    assert m["path_length"] == pytest.approx(26.0)
    assert m["centroid_drift"] == pytest.approx(13.0)
    assert m["min_distance"] == pytest.approx(math.sqrt(9 + 16 + 64))  # the middle sample
    assert m["bound_violations"] == 0
    assert m["peak_grasp_force"] == pytest.approx(7.0) and m["mean_grasp_force"] == pytest.approx(3.5)
    # a quarter turn about y after one about x: R_y R_x^T turns by 120 degrees
    assert m["alpha_change"] == pytest.approx(2 * math.pi / 3, abs=1e-12)
    assert m["time_to_1pct"] == 2.0 and m["gamma_ratio"] == pytest.approx(0.005)
    missing = {k: v for k, v in three_d_run().items() if k != "rotation"}
    assert metrics.summarize(missing)["alpha_change"] is None


@pytest.mark.parametrize("first, last, change", [
    ((0, 0, 1, 170), (0, 0, 1, -170), 20),  # across the half turn: the short way round
    ((1, 1, 0, 0), (1, 1, 0, 0), 0),  # no turn (a zero rotation vector)
    ((1, 2, 3, 40), (1, 2, 3, 100), 60),  # about one axis: the difference of the angles
])
def test_3d_alpha_change_is_the_angle_between_the_first_and_last_rotation(first, last, change):
    from deformbench.shape import rotation, rotation_vector

    c = shape.Shape(np.random.default_rng(0).normal(size=(5, 3)))
    ends = [c.c @ (2.0 * rotation(r[:3], math.radians(r[3]))).T + 1.0 for r in (first, last)]
    fits = c.fit_rows(np.array(ends))  # the recorder's fit of each row, Umeyama's rotation
    np.testing.assert_allclose(fits.rotation[0], rotation_vector(rotation(first[:3], math.radians(first[3]))),
                               atol=1e-12)
    ts = {"t": np.array([0.0, 1.0]), "rotation": fits.rotation}
    assert metrics.summarize(ts)["alpha_change"] == pytest.approx(math.radians(change), abs=1e-9)
