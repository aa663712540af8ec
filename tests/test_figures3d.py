"""figure.png of a 3D team: two 3D views with the fitted desired shape, the planar time series."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from deformbench import config, figures, rundir, runner
from tests.support import write

SPIN_3D = ("duration: 1.0\ndt: 0.01\nrecord: {every: 0.05}\nteam:\n"
           "  shape: {points: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]}\n"
           "  initial: {random: {spread: 2.0, center: [0, 0, 1]}}\n"
           "phases:\n  - {until: 0.4, strategy: standard}\n"
           "  - {strategy: rotate, angle_deg: 60, axis: [1, 1, 0], k_r: -3}\n")


@pytest.fixture(scope="module")
def run3d(tmp_path_factory):
    cfg = config.load(write(tmp_path_factory.mktemp("fig3d"), SPIN_3D))
    return cfg, runner.execute(cfg).data


def axes_titled(fig, start):
    return [a for a in fig.axes if a.get_title().startswith(start)]


@pytest.mark.slow  # a whole 3D figure; fast: test_a_3d_physics_recording_draws_its_object_and_force_row
def test_the_3d_figure_draws_the_recorded_data(run3d):
    cfg, data = run3d
    rundir.check_arrays(data, figures.shapes(cfg), "timeseries.npz")  # what `deformbench plot` checks
    fig = figures.draw(data, cfg)
    views = [a for a in fig.axes if a.name == "3d"]
    assert [a.get_title().split(" (")[0] for a in views] == ["initial team", "final team"]
    (gamma,) = axes_titled(fig, "deformation gamma")
    np.testing.assert_array_equal(gamma.get_lines()[0].get_ydata(), data["gamma"])
    (twin,) = [a for a in fig.axes if a.get_ylabel() == "|rotation| of R_h (deg)"]  # the sizes' twin
    lines = {line.get_label(): line for line in twin.get_lines()}
    np.testing.assert_allclose(lines["angle of R_h"].get_ydata(), np.degrees(np.linalg.norm(data["rotation"], axis=1)))
    target = lines["target angle"].get_ydata()
    rotating = data["phase"] == 1
    assert np.isnan(target[~rotating]).all() and np.allclose(target[rotating], 60.0)
    # each view overlays H c_io + q_o of its sample: the closed outline through the fitted points
    c = cfg.team.shape.c
    for view, k in zip(views, (0, -1)):
        (fitted,) = [line for line in view.get_lines() if line.get_label() == "H c_io + q_o"]
        x, y, z = fitted.get_data_3d()
        expected = (c - c.mean(0)) @ data["H"][k].T + data["centroid"][k]
        np.testing.assert_allclose(np.column_stack([x, y, z]), np.vstack([expected, expected[:1]]), atol=1e-12)
        limits = np.array([view.get_xlim(), view.get_ylim(), view.get_zlim()])
        assert np.allclose(np.diff(limits, axis=1), np.diff(limits[0]))  # a cube: equal aspect
    png = figures.png(data, cfg)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 30_000
    assert struct.unpack(">II", png[16:24]) == (1600, 950)  # the planar figure's size


def test_a_3d_physics_recording_draws_its_object_and_force_row(run3d):
    """The keys a 3D physics run adds (object, grasp_force (T, N, 3), strain, sag), synthesised."""
    cfg, data = run3d
    T, rng = len(data["t"]), np.random.default_rng(0)
    data = data | {"object": data["q"][:, :1] + rng.normal(size=(T, 12, 3)) * 0.1,
                   "grasp_force": rng.normal(size=(T, 5, 3)), "strain": rng.normal(size=(T, 7)) * 1e-3,
                   "sag": np.linspace(0.0, 0.02, T)}
    fig = figures.draw(data, cfg)
    assert sum(a.name == "3d" for a in fig.axes) == 2
    (force,) = axes_titled(fig, "grasp force")
    np.testing.assert_allclose(force.get_lines()[2].get_ydata(), np.linalg.norm(data["grasp_force"][:, 2], axis=1))
    (sag,) = axes_titled(fig, "sag of the object")
    np.testing.assert_allclose(sag.get_lines()[0].get_ydata(), 1e3 * data["sag"])
    final = [a for a in fig.axes if a.name == "3d"][1]
    x, y, z = final.get_lines()[0].get_data_3d()  # the rod, drawn first
    np.testing.assert_allclose(np.column_stack([x, y, z]), data["object"][-1])


def test_a_3d_run_without_samples_still_draws(run3d):
    cfg, data = run3d
    empty = {k: v[:0] for k, v in data.items()}
    fig = figures.draw(empty, cfg, status="diverged")
    assert sum(a.name == "3d" for a in fig.axes) == 2
    assert "[diverged: no samples]" in fig._suptitle.get_text()
