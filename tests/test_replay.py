"""deformbench replay: a recording made by the simulator itself replays to the generating run,
the run folder's summary and arrays agree, the baselines are recordings.baselines', and user
mistakes are one line naming the file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from deformbench import cli, config, recordings, replay, timeseries
from deformbench.errors import ConfigError
from deformbench.physics import render
from deformbench.recordings import baselines
from tests.support import arc_markers, refused, synthetic_recording, write

V, L, DURATION = 13, 0.48, 0.2
H = L / (V - 1)
#: The replay's options that make its cable and step the generating run's.
SAME = ("--set", f"object.vertices={V}", "--set", "dt=0.002")


def generating_run(folder):
    """The 13-vertex cable's run and its recording (:func:`tests.support.synthetic_recording`)."""
    return synthetic_recording(folder, V, L, DURATION)


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    """The generating run, its recording, and the replay's folder (by the CLI, one worker)."""
    folder = tmp_path_factory.mktemp("replay")
    data, rec = generating_run(folder)
    out = folder / "out"
    assert cli.main(["replay", str(folder / "synthetic.npz"), "--out", str(out), *SAME, "--workers", "1",
                     "--quiet"]) == 0
    run = out / "synthetic"
    return data, rec, out, run, json.loads((run / "summary.json").read_text()), dict(np.load(run / "replay.npz"))


def test_replay_of_the_generating_run_reproduces_its_cable(replayed):
    """Same cable, same step, same start, same end poses: the replay's vertices are the generating run's
    at every frame to 1e-12 m (measured 2e-16)."""
    data, _, _, run, _, _ = replayed
    np.testing.assert_allclose(np.load(run / "timeseries.npz")["object"], data["object"], rtol=0, atol=1e-12)


def test_replay_of_the_generating_run_scores_below_a_tenth_of_a_millimetre_mean(replayed):
    """The free markers' error is what the marker interpolation leaves: the simulated cable is
    read at the markers' frame-0 normalised arc lengths, the recorded markers are vertices, and
    the edges stretch unevenly (up to 0.4 % inside, more on the grasped edges), which moves the
    vertices off those arc lengths by a fraction of a millimetre (measured 0.1 mm mean, 0.7 mm
    max): below 0.2 mm mean and 1 mm max, and a two-hundredth of the baselines."""
    _, _, _, _, summary, _ = replayed
    assert summary["status"] == "completed" and summary["frames_compared"] == 21
    assert summary["error_mean_mm"] < 0.2 and summary["error_max_mm"] < 1.0
    assert summary["error_mean_mm"] < min(summary["baseline_straight_mm"], summary["baseline_rigid_mm"]) / 200


def test_summary_keys_are_the_replay_arrays_recomputed(replayed):
    """summary.json's scores recomputed from replay.npz's markers: free mean and max (mm), L1 (m),
    the baselines' free means (mm)."""
    _, rec, _, _, summary, arrays = replayed
    real, sim = arrays["real_markers"], arrays["sim_markers"]
    free = list(rec.free)
    distance = np.linalg.norm(sim - real, axis=2)
    assert free == list(range(2, V - 2))
    assert summary["error_mean_mm"] == pytest.approx(1e3 * distance[:, free].mean(), rel=1e-12)
    assert summary["error_max_mm"] == pytest.approx(1e3 * distance[:, free].max(), rel=1e-12)
    assert summary["l1_m"] == pytest.approx(np.abs(sim - real).mean(), rel=1e-12)
    assert summary["baseline_straight_mm"] == pytest.approx(1e3 * arrays["baseline_straight"].mean(), rel=1e-12)
    assert summary["baseline_rigid_mm"] == pytest.approx(1e3 * arrays["baseline_rigid"].mean(), rel=1e-12)
    np.testing.assert_allclose(arrays["marker_error"], distance, rtol=0, atol=1e-15)
    np.testing.assert_allclose(arrays["free_error"], distance[:, free].mean(axis=1), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(real, rec.markers)


def test_baselines_are_recordings_baselines_on_the_same_markers(replayed):
    _, rec, _, _, summary, arrays = replayed
    straight = baselines.straight(rec.markers, rec.held)
    rigid = baselines.rigid(rec.markers, rec.held)
    np.testing.assert_array_equal(arrays["baseline_straight"], baselines.free_error(straight, rec.markers, rec.free))
    np.testing.assert_array_equal(arrays["baseline_rigid"], baselines.free_error(rigid, rec.markers, rec.free))
    assert summary["baseline_straight_l1_m"] == baselines.l1(straight, rec.markers)
    assert summary["baseline_rigid_l1_m"] == baselines.l1(rigid, rec.markers)


def test_replay_arrays_are_declared_in_the_timeseries_schema(replayed):
    """replay.npz holds exactly timeseries.REPLAY's keys, in their declared shapes and dtypes."""
    _, _, _, _, _, arrays = replayed
    sizes = {"T": 21, "M": V}
    assert {k: a.shape for k, a in arrays.items()} == {
        k: tuple(sizes.get(n, n) for n in key.shape) for k, key in timeseries.REPLAY.items()}
    assert all(a.dtype == np.dtype(timeseries.REPLAY[k].dtype) for k, a in arrays.items())


def test_run_folder_holds_the_run_files_trajectory_and_table(replayed):
    """A normal run folder (config.yaml reruns it: its trajectory is the folder's), figure.png,
    and table.md's row and mean."""
    _, rec, out, run, summary, _ = replayed
    assert {p.name for p in run.iterdir()} == {"config.yaml", "timeseries.npz", "summary.json", "figure.png",
                                               "trajectory.npz", "replay.npz"}
    cfg = config.load(run / "config.yaml")
    assert cfg.team.trajectory == str(run / "trajectory.npz") and cfg.object.vertices == V
    assert (run / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = (out / "table.md").read_text().splitlines()
    assert len(lines) == 4 and lines[2].startswith(f"| {rec.source} | completed | {summary['error_mean_mm']:.4g} |")
    assert lines[3].startswith("| mean | 1 of 1 |")


def test_gripper_trajectory_is_the_ends_outer_markers_and_tangents():
    """Gripper 0 sits on marker 0 looking along marker 0 -> 1; the last sits on marker M-1 and
    its rest axis -x (towards the cable) looks along marker M-1 -> M-2."""
    rec = recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=recordings.ends(13), rate=100.0,
                               source="arc")
    track = replay.gripper_trajectory(rec, "arc")
    np.testing.assert_array_equal(track.position, rec.markers[:, [0, 12]])
    inward = [rec.markers[:, 1] - rec.markers[:, 0], rec.markers[:, 11] - rec.markers[:, 12]]
    for i, sign in ((0, 1.0), (1, -1.0)):
        np.testing.assert_allclose(sign * track.rotation[:, i, :, 0],
                                   inward[i] / np.linalg.norm(inward[i], axis=1, keepdims=True), atol=1e-15)


def test_velocity_start_is_the_markers_frame_0_velocity():
    """--velocity: the start polyline's velocity at each marker is the markers' frame-0 velocity
    (recordings.velocities), linear in between."""
    rec = recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=recordings.ends(13), rate=100.0,
                               source="arc")
    start = replay.experiment(rec, None, velocity=True)["object"]["start"]
    v = np.array(start["velocity"])
    np.testing.assert_allclose(v[::replay.CURVE_PER], recordings.velocities(rec.t, rec.markers)[0], atol=1e-15)
    assert len(v) == len(start["polyline"]) == 12 * replay.CURVE_PER + 1


def test_missing_recording_is_one_line_naming_it(tmp_path, capsys):
    refused(capsys, "replay", tmp_path / "none.npz", "--out", tmp_path / "out",
            fragments=[f"{tmp_path / 'none.npz'}: cannot read it"])
    assert not (tmp_path / "out").exists()


def test_recording_held_elsewhere_than_its_ends_is_one_line_naming_it(tmp_path, capsys):
    rec = recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=((0, 1), (6, 5)), rate=100.0,
                               source="x")
    recordings.write(rec, tmp_path / "middle.npz")
    refused(capsys, "replay", tmp_path / "middle.npz", "--out", tmp_path / "out",
            fragments=[f"{tmp_path / 'middle.npz'}: the replay holds the rope by its two ends", "(0, 1), (6, 5)"])
    assert not (tmp_path / "out").exists()


def test_object_file_that_sets_the_length_is_one_line_naming_it(tmp_path, capsys):
    recordings.write(recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=recordings.ends(13),
                                          rate=100.0, source="x"), tmp_path / "arc.npz")
    rope = write(tmp_path, "object: {length: 2.0, young: 1.0e7}\n", "rope.yaml")
    refused(capsys, "replay", tmp_path / "arc.npz", "--out", tmp_path / "out", "--object", rope,
            fragments=[f"{rope}: object.length: the replay sets it from the recording"])


def test_existing_run_folder_needs_force(replayed, capsys):
    _, rec, out, _, _, _ = replayed
    refused(capsys, "replay", rec.source, "--out", out, *SAME,
            fragments=[f"{out / 'synthetic'} exists and is not empty: pass --force"])


# fast: tests/physics/test_render3d.py::test_ghost_spheres_are_drawn_where_given_and_only_there (the
# markers' spheres) and the replay's run-folder tests above; this renders and encodes a whole replay
@pytest.mark.slow
@pytest.mark.skipif(not render.available().available, reason="no OpenGL here")
def test_video_has_a_frame_every_25th_of_a_second_with_the_markers(replayed, tmp_path):
    """--video: video.mp4 of 0.2 s at 25 fps (6 frames), said in summary.json."""
    _, rec, _, _, _, _ = replayed
    out = tmp_path / "video"
    assert cli.main(["replay", rec.source, "--out", str(out), *SAME, "--workers", "1", "--video", "--quiet"]) == 0
    frames = render.read_video(out / "synthetic" / "video.mp4")
    assert frames.shape == (6, replay.HEIGHT, replay.WIDTH, 3)
    assert json.loads((out / "synthetic" / "summary.json").read_text())["video"].startswith("6 frames at 25 fps")


@pytest.mark.slow
def test_several_recordings_run_in_parallel_into_one_folder_each_and_a_table(replayed, tmp_path, capsys):
    """Two recordings on two local workers: a folder each with the same scores as one at a time,
    and table.md's two rows and mean."""
    _, rec, _, _, summary, _ = replayed
    second = tmp_path / "again.npz"
    recordings.write(recordings.read(rec.source), second)
    out = tmp_path / "two"
    assert cli.main(["replay", rec.source, str(second), "--out", str(out), *SAME, "--workers", "2", "--quiet"]) == 0
    for name in ("synthetic", "again"):
        got = json.loads((out / name / "summary.json").read_text())
        assert got["error_mean_mm"] == summary["error_mean_mm"] and got["l1_m"] == summary["l1_m"]
    lines = (out / "table.md").read_text().splitlines()
    assert len(lines) == 5 and lines[4].startswith("| mean | 2 of 2 |")


@pytest.mark.slow  # fast: test_skip_unreplayable_with_nothing_left_is_one_line
def test_skip_unreplayable_leaves_out_each_refused_recording_with_its_reason(replayed, tmp_path, capsys):
    """--skip-unreplayable: a recording with NaN markers (unreadable) and one held elsewhere than its
    ends (its experiment refused) are each one stderr line, the generating run's recording replays
    as alone, and the count is said; without the flag the first refused file is the error."""
    _, rec, _, _, summary, _ = replayed
    bad = tmp_path / "nan.npz"
    markers = arc_markers()
    markers[2, 4] = np.nan
    np.savez(bad, t=np.arange(4) / 100, markers=markers)
    middle = tmp_path / "middle.npz"
    recordings.write(recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=((0, 1), (6, 5)),
                                          rate=100.0, source="x"), middle)
    out = tmp_path / "skip"
    refused(capsys, "replay", bad, rec.source, "--out", out, *SAME, fragments=[f"{bad}:"])
    capsys.readouterr()
    assert cli.main(["replay", str(bad), rec.source, str(middle), "--out", str(out), *SAME, "--workers", "1",
                     "--quiet", "--skip-unreplayable"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and err[0].startswith(f"skipped: {bad}:") and err[1].startswith(f"skipped: {middle}:")
    assert err[2] == "2 of 3 recordings skipped (--skip-unreplayable)"
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["synthetic"]
    assert json.loads((out / "synthetic" / "summary.json").read_text())["error_mean_mm"] == summary["error_mean_mm"]


def test_skip_unreplayable_with_nothing_left_is_one_line(tmp_path, capsys):
    middle = tmp_path / "middle.npz"
    recordings.write(recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=((0, 1), (6, 5)),
                                          rate=100.0, source="x"), middle)
    assert cli.main(["replay", str(middle), "--out", str(tmp_path / "out"), "--skip-unreplayable"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"skipped: {middle}: the replay holds the rope by its two ends")
    assert err[1:] == ["deformbench: error: none of the 1 recordings can be replayed (each skipped above)"]
    assert not (tmp_path / "out").exists()


def test_a_frame_0_that_folds_back_is_refused_saying_how_to_leave_it_out(tmp_path, capsys):
    """A hairpin at frame 0: the cable, resampled on it at equal arc length, would start with an
    edge shorter than its rest length; the error is at object.start and names the flag."""
    s = np.linspace(0.0, 1.0, 13)
    hairpin = np.stack([0.3 * np.sin(np.pi * s), np.zeros(13), 0.5 + 0.004 * np.cos(np.pi * s)], axis=1)
    path = tmp_path / "hairpin.npz"
    recordings.write(recordings.Recording(t=np.arange(4) / 100, markers=np.repeat(hairpin[None], 4, axis=0),
                                          held=((0, 1), (12, 11)), rate=100.0, source="x"), path)
    with pytest.raises(ConfigError) as info:
        replay.plan([path], tmp_path / "out")
    exc = info.value
    assert (exc.source, exc.at) == (str(path), ("object", "start"))
    assert exc.reason.startswith("edge ") and exc.reason.endswith(
        "; this recording's frame 0 cannot start the cable: pass --skip-unreplayable to leave it out")
    assert str(exc) == f"{path}: object.start: {exc.reason}"
