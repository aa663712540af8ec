"""A cable started on a given polyline (object.start.polyline): its vertices on it at equal arc
length, its rest shape straight, optionally a start velocity per point; errors name the key."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench.config.objects import ObjectSpec
from deformbench.physics import SceneSpec, build, plant
from deformbench.recordings.geometry import arc_lengths
from tests.support import arc_markers, invalid

L, V = 0.4, 11


def polyline() -> np.ndarray:
    """(41, 3) a dense polyline on a 0.4 m circle arc (radius 0.25 m) in the x-z plane."""
    a = np.linspace(0.0, L / 0.25, 41)
    return np.column_stack([0.25 * np.sin(a), np.zeros(41), 0.6 - 0.25 * np.cos(a)])


def cable(start: dict, **kw) -> ObjectSpec:
    length = kw.pop("length", float(arc_lengths(polyline()[None])[0, -1]))
    return ObjectSpec(kind="cable", length=length, vertices=V, mass=0.05, young=1e6, start=start, **kw)


def test_start_vertices_lie_on_the_polyline_at_equal_arc_length():
    """Every vertex is on one of the polyline's segments (1e-12 m) and the polyline's arc length
    between consecutive vertices is its length / (V - 1) (1e-12 m)."""
    p = polyline()
    x = cable({"polyline": p.tolist()}).start_vertices()
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    seg = np.clip(np.searchsorted(s, np.linspace(0, s[-1], V), side="right") - 1, 0, len(p) - 2)
    d = p[seg + 1] - p[seg]
    w = np.einsum("vi,vi->v", x - p[seg], d) / np.einsum("vi,vi->v", d, d)
    np.testing.assert_allclose(x, p[seg] + w[:, None] * d, rtol=0, atol=1e-12)
    along = s[seg] + w * np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(np.diff(along), s[-1] / (V - 1), rtol=0, atol=1e-12)


def test_rest_shape_stays_straight():
    """The scene's rest vertices are the straight rod of the object's length, and the bending
    energy is zero at rest and positive on the bent start shape."""
    obj = cable({"polyline": polyline().tolist()})
    p = plant(build(SceneSpec(object=obj, robots=2, ghosts=False)))
    rest = p.rest_vertices()
    np.testing.assert_allclose(rest[:, 0], np.linspace(-obj.length / 2, obj.length / 2, V), atol=1e-12)
    assert np.ptp(rest[:, 1]) == 0 and np.ptp(rest[:, 2]) == 0
    np.testing.assert_allclose(p.vertices(), obj.start_vertices(), atol=1e-12)
    assert p.bending_energy() > 1e-4
    straight = plant(build(SceneSpec(object=cable(None), robots=2, ghosts=False)))
    assert straight.bending_energy() == pytest.approx(0.0, abs=1e-15)


def test_start_velocity_is_interpolated_at_the_vertices():
    """A velocity linear in arc length along the polyline starts every vertex at that velocity
    (the plant's vertex velocities, 1e-12 m/s)."""
    p = polyline()
    s = np.linspace(0.0, 1.0, len(p))
    v = np.column_stack([0.1 * s, 0.05 * np.ones_like(s), -0.2 * s])
    obj = cable({"polyline": p.tolist(), "velocity": v.tolist()})
    u = np.linspace(0.0, 1.0, V)
    expected = np.column_stack([0.1 * u, 0.05 * np.ones(V), -0.2 * u])
    np.testing.assert_allclose(obj.start_velocities(), expected, atol=1e-12)
    sim = plant(build(SceneSpec(object=obj, robots=2, ghosts=False)))
    np.testing.assert_allclose(sim.vertex_velocities(), expected, atol=1e-12)


def test_polyline_file_gives_points_and_velocity(tmp_path):
    """An .npz polyline file gives the same start as the inline list; its path is kept absolute."""
    p = polyline()
    v = np.tile([0.0, 0.1, 0.0], (len(p), 1))
    np.savez(tmp_path / "start.npz", points=p, velocity=v)
    obj = cable({"polyline": str(tmp_path / "start.npz")})
    np.testing.assert_array_equal(obj.start_vertices(), cable({"polyline": p.tolist()}).start_vertices())
    np.testing.assert_allclose(obj.start_velocities(), np.tile([0.0, 0.1, 0.0], (V, 1)), atol=1e-15)
    assert obj.start.polyline == str(tmp_path / "start.npz")


def experiment(start: dict, length: float = L) -> dict:
    return {"name": "poly", "simulator": "mujoco", "duration": 0.1, "dt": 0.002,
            "team": {"shape": {"points": [[-1, 0, 0], [1, 0, 0]]}},
            "object": {"kind": "cable", "length": length, "vertices": V, "mass": 0.05, "start": start}}


def test_polyline_of_another_length_is_refused():
    message = invalid(experiment({"polyline": arc_markers(1)[0].tolist()}))
    assert "object.start.polyline" in message and "the polyline is 0.7486 m long, object.length is 0.4 m" in message


def test_velocity_count_must_match_the_points():
    message = invalid(experiment({"polyline": polyline().tolist(), "velocity": [[0, 0, 0]] * 3},
                                 length=float(arc_lengths(polyline()[None])[0, -1])))
    assert "object.start.velocity" in message and "3 velocities of 3 components for 41 points" in message


def test_polyline_file_with_other_arrays_is_refused(tmp_path):
    np.savez(tmp_path / "bad.npz", points=polyline(), speed=np.zeros(3))
    message = invalid(experiment({"polyline": str(tmp_path / "bad.npz")}))
    assert "object.start.polyline" in message and "bad.npz: a polyline file holds points" in message


def test_start_velocity_is_for_the_cable():
    with pytest.raises(ValueError, match="a start velocity is for the cable, not the rod"):
        ObjectSpec(kind="rod", vertices=V, length=1.0,
                   start={"polyline": [[-0.5, 0.0], [0.5, 0.0]], "velocity": [[0, 0, 0], [0, 0, 0]]})


def test_missing_polyline_file_names_it(tmp_path):
    message = invalid(experiment({"polyline": str(tmp_path / "none.npz")}))
    assert "object.start.polyline" in message and "none.npz: cannot read it as an .npz" in message
