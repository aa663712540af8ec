"""figure.png of a run in a world: the obstacles at the final time, the moving ones' paths and
the bounds on the team-shape panel and in the snapshot row, and no artist without a world."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, figures, runner
from tests.support import write

SQUARE = ("duration: 1.0\ndt: 0.01\nrecord: {every: 0.05}\nteam:\n"
          "  shape: {points: [[0, 0], [1, 0], [1, 1], [0, 1]]}\n"
          "  initial: {random: {spread: 2.0}}\n")
WORLD = ("world:\n  obstacles:\n"
         "    - {shape: circle, center: [0.2, 0.1], radius: 0.15}\n"
         "    - {shape: box, center: [-0.5, 0.5], size: [0.4, 0.2], angle_deg: 30, velocity: [0.3, -0.1]}\n"
         "    - {shape: circle, radius: 0.1, waypoints: [{t: 0, at: [0, -1]}, {t: 0.5, at: [1, -1]}]}\n"
         "  bounds: {min: [-1.5, -1.5], max: [1.5, 1.5]}\n")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(config, data) of the same run without and with the world, and the world's config."""
    folder = tmp_path_factory.mktemp("figworld")
    plain = config.load(write(folder, SQUARE, "plain.yaml"))
    world = config.load(write(folder, SQUARE + WORLD, "world.yaml"))
    return plain, world, runner.execute(world).data


def _shape_axes(fig):
    return next(a for a in fig.axes if a.get_title().startswith("team shape"))


def test_no_world_draws_no_world_line(runs):
    plain, _, data = runs
    ax = _shape_axes(figures.draw(data, plain))
    assert len(ax.lines) == plain.N + 3  # the paths, the initial and final outlines, the centroids
    assert not any(line.get_color() == figures.WORLD_COLOR for line in ax.lines)


def test_the_shape_panel_draws_the_obstacles_at_the_end_their_paths_and_the_bounds(runs):
    plain, world, data = runs
    ax = _shape_axes(figures.draw(data, world))
    assert len(ax.lines) == plain.N + 3 + 3  # obstacles, paths, bounds: one line each
    drawn = {line.get_label(): line for line in ax.lines}
    geometry, t = world.world_geometry, data["t"]
    outlines = drawn["obstacles"].get_xydata()
    parts = np.split(outlines, np.flatnonzero(np.isnan(outlines[:, 0])))
    for k, (obstacle, part) in enumerate(zip(geometry.obstacles, parts, strict=True)):
        np.testing.assert_array_equal(part[k > 0:], obstacle.outline(t[-1], figures.OUTLINE_POINTS))
    (paths,) = [line for line in ax.lines if line.get_alpha() == 0.3 and line.get_color() == figures.WORLD_COLOR]
    moving = paths.get_xydata()
    np.testing.assert_array_equal(moving[:len(t)], geometry.obstacles[1].motion.at(t))
    np.testing.assert_array_equal(moving[len(t) + 1:], geometry.obstacles[2].motion.at(t))
    corners = drawn["bounds"].get_xydata()
    assert drawn["bounds"].get_linestyle() == ":"
    assert np.array_equal(corners.min(0), [-1.5, -1.5]) and np.array_equal(corners.max(0), [1.5, 1.5])
    assert np.array_equal(corners[0], corners[-1])  # closed


def test_the_snapshot_row_draws_each_panels_world_at_its_time_inside_its_panel(runs):
    _, world, data = runs
    rng = np.random.default_rng(3)
    data = data | {"object": data["q"][:, :1] + rng.normal(size=(len(data["t"]), 9, 2)) * 0.2}
    fig = figures.draw(data, world)
    (row,) = [a for a in fig.axes if not a.axison]
    (line,) = [line for line in row.get_lines() if line.get_color() == figures.WORLD_COLOR]
    t = data["t"]
    picks = np.unique(np.linspace(0, len(t) - 1, figures.SNAPSHOTS).round().astype(int))
    xy = np.concatenate([data["object"][picks].reshape(-1, 2), data["q"][picks].reshape(-1, 2)])
    half = 0.55 * np.max(xy.max(0) - xy.min(0)) + 1e-3
    corner, side = (xy.min(0) + xy.max(0)) / 2 - half, 2 * half
    g = world.world_geometry
    want = []
    for n, k in enumerate(picks):
        for s in [*(o.outline(t[k], figures.OUTLINE_POINTS) for o in g.obstacles),
                  g.bounds.outline(figures.OUTLINE_POINTS)]:
            local = s - corner
            inside = np.all((local >= 0) & (local <= side), axis=1)
            want.append(np.where(inside[:, None], local + [n * (1 + figures.SNAPSHOT_GAP) * side, 0.0], np.nan))
            want.append(np.full((1, 2), np.nan))
    want = np.concatenate(want)[:-1]
    np.testing.assert_allclose(line.get_xydata(), want, rtol=0, atol=1e-12)
    assert row.texts[-1].get_text().endswith("; grey: world")


def test_an_empty_world_draws_no_world_line_in_either_row(runs, tmp_path):
    plain, _, data = runs
    empty = config.load(write(tmp_path, SQUARE + "world: {}\n"))
    assert empty.world_geometry.obstacles == () and empty.world_geometry.bounds is None
    data = data | {"object": data["q"][:, :1] + np.zeros((len(data["t"]), 9, 2))}
    fig = figures.draw(data, empty)
    assert len(_shape_axes(fig).lines) == plain.N + 3
    (row,) = [a for a in fig.axes if not a.axison]
    assert not any(line.get_color() == figures.WORLD_COLOR for a in fig.axes for line in a.lines)
    assert len(row.get_lines()) == 3  # the object, the robots and robot 0
