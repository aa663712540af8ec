"""The MuJoCo testbed through experiment files: configs, runs, records, video, re-render."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from deformbench import config, rundir, runner
from deformbench.physics import render
from tests.support import EXPERIMENTS, ROD_SCENE, shortened

PHYSICS = ["paper_fig2_rod", "ring_pentagon", "sheet_square", "rod_transport"]

needs_gl = pytest.mark.skipif(not render.available().available, reason=render.available().reason)


def load_text(tmp_path, text, overrides=(), name="exp.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return config.load(path, overrides)


@pytest.mark.parametrize("name", PHYSICS)
def test_shipped_physics_experiments_validate(name):
    cfg = config.load(EXPERIMENTS / f"{name}.yaml")
    assert cfg.simulator == "mujoco" and cfg.render.enabled
    spec = cfg.scene_spec()
    assert spec.robots == cfg.N and spec.dt == cfg.dt


OBJECTS = pytest.mark.parametrize("kind, extra", [
    ("rod", {}),
    ("ring", {"object": {"kind": "ring", "length": 1.2, "vertices": 20}}),
    ("sheet", {"object": {"kind": "sheet", "length": 0.4, "vertices": 5, "young": 1.0e5},
               "team": {"shape": {"points": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}}}),  # its corners
])


def object_run(kind, extra, actuation):
    """ROD_SCENE's team for 0.3 s with the object ``extra`` describes and ``actuation`` grippers."""
    raw = yaml.safe_load(ROD_SCENE)
    raw.update(extra)
    raw["duration"] = 0.3
    raw["grippers"] = {"actuation": actuation}
    return config.validate(raw, kind)


@OBJECTS
@pytest.mark.parametrize("actuation", ["mocap", "position"])
def test_every_object_and_actuation_runs_and_records_physics(tmp_path, kind, extra, actuation, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo would drop MUJOCO_LOG.TXT here
    cfg = object_run(kind, extra, actuation)
    # figure.png of each object's physics run: test_every_object_draws_its_figure (slow)
    outcome = runner.run(cfg, tmp_path / "run", figure=False)
    assert outcome.status == "completed", outcome.message
    data = rundir.read_timeseries(tmp_path / "run")
    T, N = 16, 4
    V = cfg.scene_spec().object.vertex_count
    assert data["theta"].shape == (T, N) and data["grasp_force"].shape == (T, N, 2)
    assert data["grasp_moment"].shape == (T, N) and data["grasp_error"].shape == (T, N)
    assert data["object"].shape == (T, V, 3) and data["ghost"].shape == (T, N, 2)
    assert data["render_state"].shape[0] == T and data["overstretched"].shape == (T,)
    assert np.all(np.isfinite(data["grasp_force"])) and data["strain"].shape[0] == T
    assert ("bending_energy" in data) == (kind == "rod")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    for key in ("peak_grasp_force", "peak_strain", "peak_grasp_error", "overstretched_samples",
                "mujoco_warnings"):
        assert s[key] is not None
    assert s["peak_grasp_error"] < 5e-3
    from deformbench.physics import GRASP_ERROR_LIMIT, STRAIN_LIMIT
    flagged = (np.abs(data["strain"]).max(axis=1) > STRAIN_LIMIT[kind]) | \
        (data["grasp_error"].max(axis=1) > GRASP_ERROR_LIMIT)
    np.testing.assert_array_equal(data["overstretched"], flagged)
    assert s["overstretched_samples"] == flagged.sum()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert not (tmp_path / "run" / "run.log").exists()  # no warning, no log


@pytest.mark.slow  # the fast test above runs every object, without its figure
@OBJECTS
def test_every_object_draws_its_figure(tmp_path, kind, extra):
    runner.run(object_run(kind, extra, "mocap"), tmp_path / "run")
    assert (tmp_path / "run" / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ghosts_are_the_desired_shape_and_grippers_follow_eq31(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["record.every=0.01"])  # a sample at every control update
    runner.run(cfg, tmp_path / "run", figure=False)
    data = rundir.read_timeseries(tmp_path / "run")
    shape = cfg.team.shape.geometry
    for k in (0, 10, -1):
        np.testing.assert_allclose(data["ghost"][k], shape.fit(data["q"][k]).destination, atol=1e-12)
    # eq. 31, held for a control period: theta_{k+1} = theta_k + dt k_a wrap(theta^d(q_k) - theta_k)
    from deformbench.control import orientation_rates

    theta, q = data["theta"], data["q"]
    expected = np.array([orientation_rates(q[k], theta[k], 2.0) for k in range(len(q) - 1)]) * 0.01
    turned = np.angle(np.exp(1j * np.diff(theta, axis=0)))
    np.testing.assert_allclose(turned, expected, atol=1e-9)
    assert np.abs(turned).max() > 1e-3  # the grippers did turn


def test_standard_law_in_physics_keeps_centroid_and_H_and_lowers_gamma(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["duration=2.0", "object.young=1e5"])
    runner.run(cfg, tmp_path / "run", figure=False)
    data = rundir.read_timeseries(tmp_path / "run")
    assert np.abs(data["H"] - data["H"][0]).max() < 1e-9  # mocap grippers follow eq. 11 exactly
    assert np.abs(data["centroid"] - data["centroid"][0]).max() < 1e-9
    assert data["gamma"][-1] < 0.01 * data["gamma"][0]
    assert np.all(np.diff(data["gamma"]) <= 1e-15)


# fast: test_standard_law_in_physics_keeps_centroid_and_H_and_lowers_gamma (a physics run under the
# law) and tests/control/test_deformation.py's test_prop4/test_prop5 (S1 keeps alpha_h, S2 keeps s_h)
@pytest.mark.slow
def test_the_fig2_rod_behaves_as_the_paper_says(tmp_path):
    """paper_fig2_rod at 0.3 of its phase times: S1 keeps alpha_h, S2 keeps s_h, the rod is never
    over-stretched. The paper's rod is inextensible (Sec. VI); at its own pace the shipped
    material rod is not over-stretched either (docs/notes.md: the physics results of the shipped
    experiments)."""
    cfg = shortened("paper_fig2_rod", 0.3, ["render.enabled=false", "object.stretch=inextensible"])
    outcome = runner.run(cfg, tmp_path / "run", figure=False)
    data = rundir.read_timeseries(tmp_path / "run")
    phase, t = data["phase"], data["t"]
    s1 = (phase <= 1) & (t > 0.5)  # after the speed limit has let go
    assert np.ptp(np.unwrap(data["alpha_h"][s1])) < np.radians(0.5)
    s2 = phase == 2
    assert np.ptp(data["s_h"][s2]) < 0.01 * data["s_h"][s2].mean()
    assert outcome.summary["overstretched_samples"] == 0
    assert outcome.summary["bound_violations"] == 0
    assert outcome.summary["mujoco_warnings"] == 0
    # S1 drives s_d toward each target: closer at each phase's end than at its start
    for k, size in ((0, 0.18), (1, 0.14)):
        sd = data["s_d"][phase == k]
        assert abs(sd[-1] - size) < abs(sd[0] - size)


def test_physics_runs_are_deterministic(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["duration=0.4", "noise.measurement_std=0.001"])
    for name in ("a", "b"):
        runner.run(cfg, tmp_path / name, figure=False)  # the data is compared, not the figure
    a, b = rundir.read_timeseries(tmp_path / "a"), rundir.read_timeseries(tmp_path / "b")
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_unstable_physics_ends_the_run_as_diverged_with_its_data(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["controller.gain=250", "duration=3"])
    outcome = runner.run(cfg, tmp_path / "run", figure=False)
    assert outcome.status == "diverged"
    assert "MuJoCo found the simulation unstable" in outcome.message
    data = rundir.read_timeseries(tmp_path / "run")
    assert 0 < len(data["t"]) < 151
    assert outcome.summary["mujoco_warnings"] >= 1
    assert "MuJoCo" in (tmp_path / "run" / "run.log").read_text()


# fast: tests/physics/test_render.py (frames, video, re-render), test_warnings_render.py (render)
@pytest.mark.slow
@needs_gl
def test_video_frames_and_rerender_match(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["duration=0.4", "render.enabled=true", "render.fps=25",
                                    "render.width=160", "render.height=120", "render.forces=true"])
    outcome = runner.run(cfg, tmp_path / "run")
    assert outcome.summary["video"].startswith("11 frames at 25 fps")
    frames = render.read_video(tmp_path / "run" / "video.mp4")
    assert frames.shape == (11, 120, 160, 3)
    assert frames.std() > 5  # not blank: object, grippers and floor differ
    assert np.abs(frames[-1].astype(int) - frames[0]).max() > 50  # the scene moved
    proc = subprocess.run([sys.executable, "-m", "deformbench", "render", str(tmp_path / "run"),
                           "--output", str(tmp_path / "again.mp4")], capture_output=True, text=True,
                          env={**os.environ, "MUJOCO_GL": "egl"})
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_array_equal(render.read_video(tmp_path / "again.mp4"), frames)


@pytest.mark.parametrize("change, message", [
    ("object.radius=0.05", "object.radius: 0.05 m is too thick for the vertex spacing 0.06667 m of 16 vertices"),
    ("object.grasp=[0, 1, 2]", "object.grasp: 3 grasp vertices for a team of 4 robots"),
    ("object.grasp=[0, 1, 8, 15]", "object.grasp: (0, 1, 8, 15): each gripper clamps"),
    ("object.kind=ring", "object.start.arc_deg: an arc start shape is for the rod"),
    ("grippers.actuation=velocity", "grippers.actuation: must be 'mocap' or 'position'"),
    ("render={enabled: true, fps: 100}", "record.every: 0.02 s between samples is too coarse for 100 frames"),
    ("dt=0.02", "dt: must be <= 0.01"),
    ("render.samples=-1", "render.samples: must be >= 0"),
    ("render.samples=32", "render.samples: must be <= 16"),
    ("team.initial=random", "team.initial"),
    ("object.vertices=2", "object.vertices: must be >= 3"),
    ("object.start={points: [[0, 0], [1, 0], [2, 0]]}",
     "object.start.points: 3 start points for the 16 vertices of this rod"),
])
def test_bad_physics_configs_are_refused(tmp_path, change, message):
    with pytest.raises(config.ConfigError) as err:
        load_text(tmp_path, ROD_SCENE, [change])
    assert message in str(err.value)


def test_a_floor_with_gravity_carries_the_object(tmp_path):
    cfg = load_text(tmp_path, ROD_SCENE, ["duration=0.5", "floor={friction: 0.5, gravity: 9.81}",
                                    "object.start=null"])
    assert cfg.scene_spec().floor is not None
    outcome = runner.run(cfg, tmp_path / "run", figure=False)
    assert outcome.status == "completed", outcome.message
    data = rundir.read_timeseries(tmp_path / "run")
    assert data["floor_force"].shape == (26, 3) and np.all(np.isfinite(data["floor_force"]))
    # the floor pushes up, on the order of the rod's weight (contacts chatter sample to sample and
    # the grippers carry part of it; the exact balance is tested on the plant, test_physics_grasp)
    weight = cfg.object.mass * 9.81
    assert 0.2 * weight < data["floor_force"][5:, 2].mean() < 2.0 * weight
    # friction inside the (elliptic) cone at every sample: |f_xy| <= mu f_z summed over contacts
    f = data["floor_force"]
    assert np.all(np.linalg.norm(f[:, :2], axis=1) <= 0.5 * f[:, 2] * 1.05 + 1e-9)
