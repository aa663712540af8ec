"""Shortening a run is one flag: `--set duration=T` runs the phases up to T and says so."""

from __future__ import annotations

from deformbench import cli, config
from tests.support import EXPERIMENTS

K3D = EXPERIMENTS / "kinematic_3d.yaml"  # phases end at 4, 14 and 24 s (the duration)


def test_a_shorter_duration_cuts_the_phase_it_ends_in_and_drops_the_later_ones():
    cfg = config.load(K3D, ["duration=10"])
    assert [(p.strategy, p.until) for p in cfg.phases] == [("standard", 4.0), ("fix_size", 10.0)]
    assert cfg.notes == ("--set duration=10: the run ends at 10 s: phases[1] (fix_size) cut at 10 s (was "
                         "until 14 s); phases[2] (rotate), from 14 s, dropped",)


def test_a_duration_inside_the_first_phase_keeps_only_it():
    cfg = config.load(K3D, ["duration=0.5"])
    assert [(p.strategy, p.until) for p in cfg.phases] == [("standard", 0.5)]
    assert cfg.steps == 50 and len(cfg.notes) == 1
    assert "phases[1] (fix_size), from 4 s, dropped; phases[2] (rotate), from 14 s, dropped" in cfg.notes[0]


def test_a_duration_at_a_phase_boundary_drops_the_phase_that_would_start_there():
    cfg = config.load(K3D, ["duration=4"])
    assert [(p.strategy, p.until) for p in cfg.phases] == [("standard", 4.0)]
    assert "phases[1] (fix_size), from 4 s, dropped" in cfg.notes[0] and "cut" not in cfg.notes[0]


def test_a_longer_or_equal_duration_changes_no_phase_and_says_nothing():
    assert config.load(K3D, ["duration=24"]).notes == ()
    assert config.load(K3D).notes == ()


def test_a_file_whose_phases_pass_its_own_duration_is_still_refused(tmp_path):
    text = K3D.read_text().replace("duration: 24.0", "duration: 10.0")
    path = tmp_path / "late.yaml"
    path.write_text(text)
    try:
        config.load(path)
    except config.ConfigError as exc:
        assert "phases[1].until: 14 s is after the end of the run (duration 10 s)" in str(exc)
    else:
        raise AssertionError("a file whose own phases end after its duration was accepted")


def test_the_shortened_run_records_the_cut_phases_and_prints_one_line(capsys, tmp_path):
    status = cli.main(["run", str(K3D), "--set", "duration=5", "--out", str(tmp_path / "r"), "--quiet",
                       "--no-figure"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert captured.err.splitlines() == ["deformbench: --set duration=5: the run ends at 5 s: phases[1] (fix_size) "
                                         "cut at 5 s (was until 14 s); phases[2] (rotate), from 14 s, dropped"]
    rerun = config.load(tmp_path / "r" / "config.yaml")
    assert [(p.strategy, p.until) for p in rerun.phases] == [("standard", 4.0), ("fix_size", 5.0)]
    assert rerun.notes == ()


def test_a_grid_over_duration_fits_each_points_phases(tmp_path):
    from deformbench.config import grid
    from deformbench.sweep import engine

    plan = engine.plan(K3D, [grid.parse_axis("duration=2,30")])
    ends = {p.params["duration"]: [ph["until"] for ph in plan.configs[p.name]["phases"]] for p in plan.points}
    assert ends == {2: [2.0], 30: [4.0, 14.0, 30.0]}


def test_a_shorter_duration_drops_the_compare_snapshots_after_it():
    """journal_sheet draws snapshots at 0, 1, 4, 5 and 8 s; its runs shortened to 2 s keep 0 and 1
    s, say so, and still validate once dumped (as a comparison's workers do)."""
    cfg = config.load(EXPERIMENTS / "journal_sheet.yaml", ["duration=2"])
    assert cfg.compare.snapshots == [0.0, 1.0]
    assert cfg.notes[0].endswith("; compare.snapshots at 4, 5, 8 s dropped")
    assert config.validate(cfg.model_dump(), "dumped").compare.snapshots == [0.0, 1.0]


def test_a_run_shorter_than_every_snapshot_falls_back_to_the_default_times():
    cfg = config.load(EXPERIMENTS / "journal_hexagon.yaml", ["compare.snapshots=[1, 2]", "duration=0.5"])
    assert cfg.compare.snapshots is None
    assert cfg.notes[0].endswith("compare.snapshots at 1, 2 s dropped")


def test_scale_times_scales_the_compare_snapshots_and_the_arms_phases():
    raw = config.read(EXPERIMENTS / "journal_sheet.yaml")
    half = config.scale_times(raw, 0.5)
    assert half["compare"]["snapshots"] == [0.0, 0.5, 2.0, 2.5, 4.0]
    assert [p.get("until") for p in half["compare"]["arms"]["displacement"]["phases"]] == [2.0, None]
    assert raw["compare"]["snapshots"] == [0.0, 1.0, 4.0, 5.0, 8.0]  # the original is left as it was
    config.validate(half, "half")
