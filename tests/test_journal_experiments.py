"""The journal's experiments (Secs. VI-B, VI-C, and the physics versions): each validates and runs
shortened with the measures it promises; compare's paired statistics (--paired) on synthetic
reports; the bar's recorded shape; the sheet's claim (slow)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from deformbench import cli, compare, config, metrics, runner
from deformbench.config import ConfigError, grid
from deformbench.sweep import engine
from tests.support import shortened, team_file, write

REPO = Path(__file__).resolve().parent.parent
T_975_2 = 4.3026527297  # Student t quantile 0.975 with 2 degrees of freedom (tables)


def fake_report(keys, rows) -> engine.Report:
    """A comparison's report of ``rows`` (point, params of ``keys``, metrics), no run folders."""
    points = tuple(grid.Point({k: r[k] for k in keys}, r["point"]) for r in rows)
    plan = engine.Plan("x.yaml", "fake", tuple(keys), points, {})
    full = [{"status": "completed", "message": "", **{m.name: None for m in metrics.COLUMNS}, **r} for r in rows]
    return engine.Report(Path("/nonexistent"), plan, full, len(rows), 0, None)


def arm_rows(arm, values, **extra):
    """Rows of one arm at seeds 0, 1, ...: gamma_obj_mean from ``values`` (None: a diverged run)."""
    return [{"point": f"{arm}{s}", "arm": arm, "seed": s, "gamma_obj_mean": v, "path_length": 1.0,
             **({"status": "diverged"} if v is None else {}), **extra} for s, v in enumerate(values)]


def test_paired_relative_differences_match_a_hand_computation():
    rows = arm_rows("base", [1.0, 2.0, 4.0, 5.0]) + arm_rows("x", [1.5, 3.0, 4.0, None])
    pairs, estimates = compare.paired(fake_report(("arm", "seed"), rows), "base")
    assert pairs == {"x": 3}  # seed 3 did not complete under x
    e = dict(estimates)[metrics.METRICS[[m.name for m in metrics.METRICS].index("gamma_obj_mean")]]["x"]
    # x / base - 1 = 0.5, 0.5, 0: mean 1/3, s = sqrt(1/12), half-width t s / sqrt(3) = t / 6
    assert e.n == 3 and math.isclose(e.mean, 1 / 3, rel_tol=1e-15)
    assert math.isclose(e.half_width, T_975_2 / 6, rel_tol=1e-10)
    table = compare.table(fake_report(("arm", "seed"), rows), paired_with="base")
    assert "## Paired against base\n" in table
    assert "| trials paired | | 3 |" in table
    assert "| `gamma_obj_mean` | lower | +33.3 % [-38.4 %, +105 %] |" in table
    assert "| `path_length` | lower | 0 % [0 %, 0 %] |" in table


def test_paired_leaves_out_a_zero_base_and_counts_it():
    rows = arm_rows("base", [0.0, 2.0]) + arm_rows("x", [1.0, 3.0])
    table = compare.table(fake_report(("arm", "seed"), rows), paired_with="base")
    assert "| `gamma_obj_mean` | lower | +50 % (1/2) |" in table  # 3 / 2 - 1; the x_base = 0 pair left out


def test_paired_matches_trials_by_seed_and_with_values():
    keys = ("arm", "team.max_speed", "seed")
    rows = [{"point": f"{a}-{v}-{s}", "arm": a, "team.max_speed": v, "seed": s, "gamma_obj_mean": g}
            for a, v, s, g in [("base", 0.1, 0, 1.0), ("base", 0.3, 0, 2.0), ("x", 0.1, 0, 1.1), ("x", 0.3, 0, 3.0)]]
    pairs, estimates = compare.paired(fake_report(keys, rows), "base")
    e = {m.name: per for m, per in estimates}["gamma_obj_mean"]["x"]
    assert pairs == {"x": 2}
    assert math.isclose(e.mean, (0.1 + 0.5) / 2, rel_tol=1e-12)  # 1.1 / 1 - 1 and 3 / 2 - 1, not across speeds


def test_paired_refuses_a_base_that_is_not_compared():
    report = fake_report(("arm", "seed"), arm_rows("U_f", [1.0]) + arm_rows("displacement", [2.0]))
    with pytest.raises(ConfigError) as err:
        compare.check_paired(report.plan, "U_F")
    assert str(err.value) == ("--paired: 'U_F' is not one of the compared arms (did you mean 'U_f'?); "
                              "give one of: U_f, displacement")
    alone = fake_report(("arm", "seed"), arm_rows("U_f", [1.0]))
    with pytest.raises(ConfigError) as err:
        compare.check_paired(alone.plan, "U_f")
    assert str(err.value) == ("--paired U_f: nothing to pair it with: compare it with at least one other of "
                              "the arms (--laws)")


@pytest.mark.slow  # a comparison end to end with its figures: several seconds on a loaded machine
def test_compare_paired_writes_and_prints_the_section(tmp_path, capsys):
    out = tmp_path / "cmp"
    path = write(tmp_path, team_file(duration=0.3, noise="{actuation_std: 0.01}", record=0.05))
    code = cli.main(["compare", str(path), "--laws", "deformation,displacement", "--seeds", "2", "--workers", "1",
                     "--paired", "deformation", "--out", str(out)])
    assert code == 0
    table = (out / "table.md").read_text()
    assert table in capsys.readouterr().out
    assert "--seeds 2 --paired deformation`" in table
    assert "## Paired against deformation\n" in table and "| metric | better | displacement |" in table
    assert "| trials paired | | 2 |" in table


@pytest.mark.parametrize("name, arms", [("journal_sheet", ["U_f", "displacement"]),
                                        ("journal_bar", None)])
def test_kinematic_journal_experiments_run_shortened_with_the_object_measures(name, arms):
    path = REPO / "experiments" / f"{name}.yaml"
    if arms is not None:  # every arm validates
        assert compare.chosen(compare.plan(path, None, range(1))) == arms
    result = runner.execute(shortened(name, 0.01, ["compare=null"]))
    assert result.status == "completed"
    for key in ("gamma_obj", "gamma_obj_rigid", "object_self_intersects"):
        assert result.data[key].shape == result.data["t"].shape
    assert result.summary["gamma_obj_max"] >= result.summary["gamma_obj_mean"] > 0.0


def test_journal_bar_ships_the_shape_its_recording_script_prints():
    spec = importlib.util.spec_from_file_location("journal_bar_record", REPO / "tools" / "journal_bar_record.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    q, values = tool.record(str(REPO / "experiments" / "journal_bar.yaml"), 120.0)
    shipped = config.load(REPO / "experiments" / "journal_bar.yaml").team.shape.points
    np.testing.assert_array_equal(np.round(q, 4), np.array(shipped))
    assert round(values["gamma_obj"], 4) == 0.1727


@pytest.mark.parametrize("name, arms", [("journal_hexagon_mujoco", ["U_f_alpha_g10", "displacement", "distance",
                                                                   "U_f_alpha_g0"]),
                                        ("journal_sheet_mujoco", ["U_f", "displacement"])])
def test_mujoco_journal_experiments_run_shortened_with_forces_strain_and_gamma_obj(name, arms):
    path = REPO / "experiments" / f"{name}.yaml"
    assert compare.chosen(compare.plan(path, None, range(1))) == arms
    result = runner.execute(shortened(name, 0.01, ["compare=null"]))
    assert result.status == "completed"
    for key in ("peak_grasp_force", "peak_strain", "gamma_obj_mean", "gamma_obj_max"):
        assert math.isfinite(result.summary[key])
    assert result.data["gamma_obj"].shape == result.data["t"].shape


@pytest.mark.slow  # two 8 s MSM runs
def test_journal_sheet_displacement_deforms_the_sheet_more_than_U_f_at_seed_0():
    """The journal's Sec. VI-B claim at one trial: gamma_obj's mean and max are higher under [23]."""
    path = REPO / "experiments" / "journal_sheet.yaml"
    plan = compare.plan(path, None, range(1))
    runs = {p.params["arm"]: runner.execute(config.validate(plan.configs[p.name], p.name)).summary
            for p in plan.points}
    for key in ("gamma_obj_mean", "gamma_obj_max"):
        assert runs["displacement"][key] > 1.1 * runs["U_f"][key]
