"""The geometry of recorded markers: lengths along the spline against exact curves, arc-length
positions, the held ends' frames, velocities."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench.recordings import arc_lengths, curve, end_poses, jumps, lengths, normalised, tangent_frames, velocities
from tests.support import arc_markers


def helix(count: int, turns: float = 2.0, radius: float = 0.1, pitch: float = 0.05) -> tuple[np.ndarray, float]:
    """(1, count, 3) markers evenly spaced in angle on a helix, and its exact length."""
    u = np.linspace(0.0, 2 * np.pi * turns, count)
    points = np.stack([radius * np.cos(u), radius * np.sin(u), pitch * u], axis=1)
    return points[None], 2 * np.pi * turns * np.hypot(radius, pitch)


def relative_error_on_the_arc(count: int) -> float:
    return abs(lengths(arc_markers(frames=1, count=count))[0] / (0.3 * 2.5) - 1)


def relative_error_on_the_helix(count: int) -> float:
    markers, exact = helix(count)
    return abs(lengths(markers)[0] / exact - 1)


def test_markers_on_a_straight_line_give_its_exact_length():
    markers = np.linspace([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], 7)[None]
    uneven = markers[:, [0, 1, 3, 6]]
    assert lengths(markers) == pytest.approx([np.sqrt(14)], rel=1e-14)
    assert lengths(uneven) == pytest.approx([np.sqrt(14)], rel=1e-14)


def test_thirteen_markers_on_a_circle_arc_give_its_length_within_3e_5():
    """Markers 0.0625 rad apart (DEFORM's ~0.1 m spacing on a 0.3 m bend radius, 143 degrees):
    fourth-order length error (the next test) of 2.5e-5 of the length."""
    assert relative_error_on_the_arc(13) < 3e-5
    assert np.all(np.abs(lengths(arc_markers(frames=4, count=13)) / 0.75 - 1) < 3e-5)


def test_twenty_five_markers_on_a_helix_give_its_length_within_1e_3():
    """Two turns, 0.52 rad apart: 7.0e-4 of the length, fourth order as on the arc."""
    assert relative_error_on_the_helix(25) < 1e-3


@pytest.mark.parametrize("error", [relative_error_on_the_arc, relative_error_on_the_helix])
def test_the_length_error_falls_as_the_fourth_power_of_the_marker_spacing(error):
    """Twice as dense markers (count 2n - 1 halves the spacing): the error 12-17x smaller, twice
    (an order between 3.6 and 4.1; a third-order error would fall 8x)."""
    ratios = [error(n) / error(2 * n - 1) for n in (13, 25)]
    assert all(12 < r < 17 for r in ratios), ratios


def test_arc_lengths_start_at_zero_increase_strictly_and_normalise_to_one_on_random_curves():
    rng = np.random.default_rng(0)
    markers = np.cumsum(rng.normal(scale=0.1, size=(200, 13, 3)), axis=1)
    s = arc_lengths(markers)
    assert s.shape == (200, 13)
    assert np.all(s[:, 0] == 0) and np.all(np.diff(s, axis=1) > 0)
    assert np.array_equal(s[:, -1], lengths(markers))
    chords = np.linalg.norm(np.diff(markers, axis=1), axis=2)
    assert np.all(np.diff(s, axis=1) >= chords * (1 - 1e-12))  # no piece is shorter than its chord
    u = normalised(s)
    assert np.all(u[:, 0] == 0) and np.all(u[:, -1] == 1)


def test_end_pose_rotations_are_proper_and_point_into_the_object_on_random_curves():
    rng = np.random.default_rng(1)
    markers = np.cumsum(rng.normal(scale=0.1, size=(500, 13, 3)), axis=1)
    positions, rotations = end_poses(markers, ((0, 1), (12, 11)))
    assert positions.shape == (2, 500, 3) and rotations.shape == (2, 500, 3, 3)
    eye = np.broadcast_to(np.eye(3), rotations.shape)
    assert np.abs(rotations.swapaxes(-1, -2) @ rotations - eye).max() < 1e-14
    assert np.abs(np.linalg.det(rotations) - 1).max() < 1e-14
    into = np.stack([markers[:, 1] - markers[:, 0], markers[:, 11] - markers[:, 12]])
    assert np.abs(rotations[..., 0] - into / np.linalg.norm(into, axis=-1, keepdims=True)).max() < 1e-15
    assert np.array_equal(positions, np.stack([markers[:, 0] + markers[:, 1], markers[:, 12] + markers[:, 11]]) / 2)


def test_a_horizontal_tangent_keeps_the_frame_up_along_world_z():
    assert np.array_equal(tangent_frames(np.array([2.0, 0.0, 0.0])), np.eye(3))
    frame = tangent_frames(np.array([0.0, 1.0, 1.0]))
    assert frame[:, 2] == pytest.approx([0.0, -np.sqrt(0.5), np.sqrt(0.5)], abs=1e-15)


@pytest.mark.parametrize("z, second", [(1.0, [0.0, -1.0, 0.0]), (-1.0, [0.0, 1.0, 0.0])])
def test_a_vertical_tangent_completes_its_frame_with_world_x(z, second):
    frame = tangent_frames(np.array([0.0, 0.0, z]))
    assert np.array_equal(frame, np.column_stack([[0.0, 0.0, z], second, [1.0, 0.0, 0.0]]))
    assert np.linalg.det(frame) == 1.0


def test_velocities_are_exact_for_motion_linear_in_time_and_quadratic_inside():
    t = np.array([0.0, 0.01, 0.03, 0.04, 0.07])
    start = arc_markers(frames=1)
    v = np.array([0.2, -0.1, 0.3])
    linear = start + t[:, None, None] * v
    assert np.abs(velocities(t, linear) - v).max() < 1e-12
    a = np.array([1.0, 0.0, -2.0])
    quadratic = start + 0.5 * t[:, None, None] ** 2 * a
    assert np.abs(velocities(t, quadratic)[1:-1] - t[1:-1, None, None] * a).max() < 1e-12


def test_curve_passes_through_the_markers_and_hugs_the_arc():
    """The spline's points: every 16th is a marker (exactly), all within 2e-5 m of the 0.3 m
    circle the 13 markers lie on (measured 1.7e-5), and the polyline's length is the spline's
    within 1e-5 of it."""
    markers = arc_markers(2)
    points = curve(markers, 16)
    assert points.shape == (2, 12 * 16 + 1, 3)
    np.testing.assert_array_equal(points[:, ::16], markers)
    assert np.abs(np.linalg.norm(points[0] - [0.0, 0.0, 0.5], axis=1) - 0.3).max() < 2e-5  # frame 1 is moved
    polyline = np.linalg.norm(np.diff(points, axis=1), axis=2).sum(axis=1)
    np.testing.assert_allclose(polyline, lengths(markers), rtol=1e-5)


def swinging(frames: int = 60) -> np.ndarray:
    """(frames, 13, 3) the arc of tests.support.arc_markers swinging about x (0.4 rad at 1.3 Hz,
    100 Hz frames) while carried along x at 0.5 m/s: every marker moves a different way each step."""
    t = np.arange(frames) / 100.0
    arc = arc_markers(frames=1)[0]
    angle = 0.4 * np.sin(2 * np.pi * 1.3 * t)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    y, z = arc[:, 1] - 0.0, arc[:, 2] - 0.5
    return np.stack([arc[:, 0] + 0.5 * t[:, None], c * y - s * z, 0.5 + s * y + c * z], axis=-1)


def test_a_dropped_frame_is_the_one_jump_its_ratio_two_and_two_dropped_three():
    markers = swinging()
    assert jumps(markers) == []  # smooth motion: no step is a jump
    dropped = np.delete(markers, 30, axis=0)  # frame 30 lost, the times left even: step 29 -> 30 spans two
    (k, ratio), = jumps(dropped)
    assert k == 29 and 1.9 < ratio < 2.1
    two = np.delete(markers, [30, 31], axis=0)  # two frames lost: about 3x
    (k, ratio), = jumps(two)
    assert k == 29 and 2.8 < ratio < 3.2
    assert jumps(dropped, factor=2.5) == []


def test_one_marker_jumping_alone_is_motion_not_a_dropped_frame():
    markers = swinging()
    markers[31:, 5] += [0.05, 0.0, 0.0]  # marker 5 alone steps 5 cm between frames 30 and 31
    assert jumps(markers) == [] and jumps(markers[:3]) == [] and jumps(np.zeros((10, 13, 3))) == []
