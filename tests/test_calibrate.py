"""deformbench calibrate: a recording made by the simulator with known E and damping is
calibrated back to them from a start off by 2x; the folder's object.yaml, history.csv,
objective.png and eval/ agree with replays of the fitted object; user mistakes are one line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from deformbench import calibrate, cli, config, replay
from deformbench.sweep import backends
from tests.support import refused, synthetic_recording

V, L = 13, 0.48
#: The replay's options that make its cable and step the generating run's.
SAME = ("--set", f"object.vertices={V}", "--set", "dt=0.002")
BUDGET = 3


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """A 0.1 s synthetic recording calibrated for young and damping (BUDGET evaluations, one
    worker) with itself as the eval recording, by the CLI: its folder and the recording."""
    folder = tmp_path_factory.mktemp("calibrate")
    _, rec = synthetic_recording(folder, V, L, 0.1)
    out = folder / "fit"
    assert cli.main(["calibrate", rec.source, "--params", "young,damping", "--out", str(out), "--budget",
                     str(BUDGET), "--eval", rec.source, "--workers", "1", "--quiet", *SAME]) == 0
    return out, rec


def history(out) -> list[dict]:
    with open(out / calibrate.HISTORY, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_calibration_recovers_young_within_10_and_damping_within_20_percent(tmp_path):
    """Markers of a 1 s run with E = 1 MPa and damping 0.05 s, fitted from E = 2 MPa and 0.1 s
    in 40 evaluations (measured: E 0.03 % off, damping 2 %)."""
    _, rec = synthetic_recording(tmp_path, V, L, 1.0, {"young": 1e6, "damping": 0.05})
    with backends.make_backend("local", 1, None) as backend:
        fit = calibrate.calibrate([rec], ["young", "damping"], tmp_path / "fit", backend,
                                  obj={"young": 2e6, "damping": 0.1}, overrides=SAME[1::2], budget=40,
                                  log=lambda line: None, progress=False)
    assert abs(fit.best["young"] / 1e6 - 1.0) < 0.10, fit.best
    assert abs(fit.best["damping"] / 0.05 - 1.0) < 0.20, fit.best
    assert len(fit.history) == 40


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_history_has_one_row_per_evaluation_with_parameters_objective_and_time(calibrated):
    out, _ = calibrated
    rows = history(out)
    assert [int(r["evaluation"]) for r in rows] == list(range(1, BUDGET + 1))
    assert list(rows[0]) == ["evaluation", "young", "damping", "error_mean_mm", "seconds"]
    assert float(rows[0]["young"]) == 1e6 and float(rows[0]["damping"]) == 0.01  # the object defaults
    assert all(float(r["seconds"]) > 0 for r in rows)


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_object_yaml_holds_the_best_evaluation_and_the_fixed_keys(calibrated):
    out, _ = calibrated
    best = min(history(out), key=lambda r: float(r["error_mean_mm"]))
    section = replay.object_section(out / calibrate.OBJECT)
    assert section == {"young": float(best["young"]), "damping": float(best["damping"]), "vertices": V}


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_eval_replay_of_the_train_recording_scores_the_best_objective(calibrated):
    """The eval folder replays the train recording with object.yaml: the same error as the best
    evaluation (the same replay), to round-off."""
    out, rec = calibrated
    best = min(float(r["error_mean_mm"]) for r in history(out))
    summary = json.loads((out / calibrate.EVAL / "synthetic" / "summary.json").read_text())
    assert summary["error_mean_mm"] == pytest.approx(best, rel=1e-12)
    assert (out / calibrate.EVAL / replay.TABLE).read_text().count(f"| {rec.source} |") == 1


# fast: test_eval_replay_of_the_train_recording_scores_the_best_objective (the fitted object
# replayed) and test_object_yaml_header_set_lines_are_accepted_by_run; this replays it once more by the CLI
@pytest.mark.slow
def test_object_yaml_replays_with_replay_object(calibrated, tmp_path):
    out, rec = calibrated
    again = tmp_path / "again"
    assert cli.main(["replay", rec.source, "--object", str(out / calibrate.OBJECT), "--out", str(again),
                     "--workers", "1", "--quiet", "--set", "dt=0.002"]) == 0
    first = json.loads((out / calibrate.EVAL / "synthetic" / "summary.json").read_text())
    assert json.loads((again / "synthetic" / "summary.json").read_text())["error_mean_mm"] == first["error_mean_mm"]


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_object_yaml_header_set_lines_are_accepted_by_run(calibrated):
    """The header's --set expressions give a run's cable the fitted young and damping."""
    out, _ = calibrated
    text = (out / calibrate.OBJECT).read_text()
    sets = [s.split()[0] for s in text.split("--set ")[1:]]
    assert [s.split("=")[0] for s in sets] == ["object.young", "object.damping"]
    raw = {"simulator": "mujoco", "duration": 0.1, "dt": 0.002, "team": {"shape": {"points": [[-1, 0, 0], [1, 0, 0]]}},
           "controller": {"law": "deformation", "gain": 1.0}, "object": {"kind": "cable", "vertices": V}}
    cfg = config.validate(raw, "exp", config.loader.parse_overrides(sets))
    section = replay.object_section(out / calibrate.OBJECT)
    assert (cfg.object.young, cfg.object.damping) == (section["young"], section["damping"])


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_objective_figure_is_a_png(calibrated):
    out, _ = calibrated
    assert (out / calibrate.FIGURE).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_the_time_estimate_is_printed_before_the_search(tmp_path, capsys, calibrated):
    _, rec = calibrated
    assert cli.main(["calibrate", rec.source, "--params", "drag", "--out", str(tmp_path / "fit"), "--budget", "1",
                     "--workers", "1", *SAME]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("calibrate: 1 recordings x 1 evaluations; one evaluation took ")
    assert lines[0].endswith(" min in all")
    assert lines[1].startswith("evaluation 1: drag=0.1 1/s: error_mean_mm ")  # drag 0 is off its log scale


def test_unknown_params_name_is_one_line_listing_the_allowed_names(tmp_path, capsys):
    refused(capsys, "calibrate", tmp_path / "x.npz", "--params", "young,stiffness", "--out", tmp_path / "fit",
            fragments=("--params: unknown parameter 'stiffness'; allowed: young, damping, drag, mass, poisson",))


def test_a_parameter_named_twice_is_one_line(tmp_path, capsys):
    refused(capsys, "calibrate", tmp_path / "x.npz", "--params", "young,young", "--out", tmp_path / "fit",
            fragments=("--params: give each parameter once",))


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_existing_folder_needs_force(calibrated, capsys):
    out, rec = calibrated
    refused(capsys, "calibrate", rec.source, "--params", "young", "--out", out,
            fragments=(f"{out} exists and is not empty: pass --force",))


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_eval_recording_held_elsewhere_is_refused_before_calibrating(calibrated, tmp_path, capsys):
    _, rec = calibrated
    held = tmp_path / "held.npz"
    calibrate.recordings.write(calibrate.recordings.Recording(t=rec.t, markers=rec.markers, held=((0, 1), (5, 6)),
                                                              rate=rec.rate, source=str(held)), held)
    refused(capsys, "calibrate", rec.source, "--params", "young", "--out", tmp_path / "fit", "--eval", held, *SAME,
            fragments=(f"{held}: the replay holds the rope by its two ends",))
    assert not (tmp_path / "fit").exists()


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_subsample_takes_every_kth_recording_cut_to_its_first_frames(calibrated):
    _, rec = calibrated
    other = calibrate.recordings.Recording(t=rec.t, markers=rec.markers + 0.01, held=rec.held, rate=rec.rate,
                                           source="other")
    picked = calibrate.subsample([rec, other, rec], every=2, frames=5)
    assert [r.source for r in picked] == [rec.source, rec.source]
    assert picked[0].frames == 5 and np.array_equal(picked[0].markers, rec.markers[:5])
    assert calibrate.subsample([rec], frames=10_000)[0] is rec


@pytest.mark.parametrize("name", list(calibrate.PARAMETERS))
def test_parameter_scale_round_trips_and_spans_its_bounds(name):
    p = calibrate.PARAMETERS[name]
    assert (p.from_unit(0.0), p.from_unit(1.0)) == pytest.approx((p.lo, p.hi), rel=1e-12)
    assert p.from_unit(p.to_unit(p.start)) == pytest.approx(p.start, rel=1e-12)


@pytest.mark.slow  # the module's calibration: a whole calibrate command
def test_skip_unreplayable_fits_on_the_train_recordings_that_replay(calibrated, tmp_path, capsys):
    """--skip-unreplayable: a train recording held elsewhere than its ends is one stderr line and
    the fit's one evaluation is the same recording's alone (its objective as the calibration's first)."""
    from deformbench import recordings
    from tests.support import arc_markers

    out, rec = calibrated
    middle = tmp_path / "middle.npz"
    recordings.write(recordings.Recording(t=np.arange(4) / 100, markers=arc_markers(), held=((0, 1), (6, 5)),
                                          rate=100.0, source="x"), middle)
    assert cli.main(["calibrate", str(middle), rec.source, "--params", "young,damping", "--out", str(tmp_path / "f"),
                     "--budget", "1", "--workers", "1", "--quiet", "--skip-unreplayable", *SAME]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"skipped: {middle}: the replay holds the rope by its two ends")
    assert err[-1] == "1 of 2 recordings skipped (--skip-unreplayable)"
    assert history(tmp_path / "f")[0]["error_mean_mm"] == history(out)[0]["error_mean_mm"]
