"""3D physics experiments from YAML: dimension checks, defaults, the recording and its size."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from deformbench import catalog, runner, testbed
from deformbench.config import ConfigError, load, validate
from deformbench.recorder import Recorder

SQUARE3 = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
CLOTH = {"simulator": "mujoco", "duration": 0.1, "dt": 0.002, "control_dt": 0.01,
         "team": {"shape": {"points": SQUARE3}, "max_speed": 0.2},
         "phases": [{"strategy": "fix_size", "size": 0.15, "centroid_velocity": [0, 0, 0.1]}],
         "object": {"kind": "cloth", "length": 0.3, "vertices": 5, "radius": 0.003, "young": 1e5},
         "record": {"every": 0.02}}
CABLE = CLOTH | {"team": {"shape": {"points": [[-1, 0, 0], [0, 0, 1], [1, 0, 0]]}},
                 "phases": [{"strategy": "spin", "rate_deg_s": 10, "axis": [0, 0, 1]}],
                 "object": {"kind": "cable", "length": 0.5, "vertices": 11, "start": {"arc_deg": -90}}}


def one_line_error(raw: dict) -> str:
    with pytest.raises(ConfigError) as info:
        validate(raw)
    text = str(info.value)
    assert text.count("\n") == 0, text
    return text


def test_3d_objects_need_a_3d_team_and_planar_objects_a_planar_one():
    flat = CLOTH | {"team": {"shape": {"points": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}},
                    "phases": [{"strategy": "fix_size", "size": 0.15}]}
    assert "a cloth is a 3D object: give team.shape.points with 3 coordinates" in one_line_error(flat)
    rod = CLOTH | {"object": {"kind": "rod"}}
    assert "a rod lies in the plane: give team.shape 2D points [x, y]" in one_line_error(rod)
    off = CLOTH | {"object": CLOTH["object"] | {"kind": "sheet"}, "floor": {"enabled": False},
                   "team": flat["team"], "phases": flat["phases"]}
    assert "floor.enabled: false is for 3D objects" in one_line_error(off)


def test_3d_defaults_gravity_floor_and_perspective_camera():
    cfg = validate(CLOTH)
    spec = cfg.scene_spec()
    assert cfg.spatial and spec.floor is not None and spec.effective_gravity == (0.0, 0.0, -9.81)
    assert spec.object.rest_height == 0.0 and cfg.render.chosen(cfg.spatial) == "perspective"
    hanging = validate(CABLE | {"floor": {"enabled": False, "gravity": 5.0}}).scene_spec()
    assert hanging.floor is None and hanging.effective_gravity == (0.0, 0.0, -5.0)
    cable = validate(CABLE).scene_spec().object
    start = cable.start_vertices()
    assert cable.rest_height == 0.3 and start.shape == (11, 3)
    assert np.ptp(start[:, 1]) == 0.0 and start[5, 2] > start[0, 2]  # an arch in x-z


@pytest.mark.parametrize("raw", [CLOTH, CABLE], ids=["cloth", "cable"])
def test_a_3d_run_records_3d_readouts_and_its_size_estimate_holds(raw):
    cfg = validate(raw)
    result = runner.execute(cfg)
    data, N, V = result.data, cfg.N, cfg.object.vertex_count
    T = cfg.samples
    shapes = {"q": (T, N, 3), "H": (T, 3, 3), "rotation": (T, 3), "grasp_force": (T, N, 3),
              "grasp_moment": (T, N, 3), "orientation": (T, N, 4), "object": (T, V, 3), "sag": (T,),
              "ghost": (T, N, 3)}
    assert {k: data[k].shape for k in shapes} == shapes
    assert ("bending_energy" in data) == (cfg.object.kind == "cable")
    np.testing.assert_allclose(np.linalg.norm(data["orientation"], axis=-1), 1.0, atol=1e-12)
    # the memory guard's estimate is what the recording allocates (within 20 %, as in 2D)
    from deformbench.env.build import environment

    cfg = validate(raw | {"duration": 2.0, "record": {"every": 0.01}})  # the rows, not the headers
    env = environment(cfg, reward=False)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        recorder = Recorder(cfg.samples, cfg.N, cfg.dim)
        kept = testbed.recording(env.plant, cfg.team.shape.geometry, recorder)  # its raw buffers live
        real = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert kept and abs(cfg.record_bytes - real) <= 0.2 * real, (cfg.record_bytes, real)


@pytest.mark.parametrize("name", ["cloth_lift", "cable_arc"])
def test_the_shipped_3d_experiments_are_3d_with_a_video(name):
    cfg = load(catalog.resolve(name))
    assert cfg.spatial and cfg.render.enabled and cfg.scene_spec().floor is not None
