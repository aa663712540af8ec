"""`deformbench compare` of named arms (compare.arms): validation, planning, a run end to end,
snapshots.png's panels and the journal's hexagon (Sec. VI-A)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from deformbench import catalog, cli, compare, config, rundir, runner
from deformbench.config import grid
from deformbench.sweep import engine
from tests.support import team_file, write

ARMS = """compare:
  arms:
    shape: {}
    held: {controller.law: displacement, phases: [{strategy: fix_size, size: 0.8}]}
"""
TINY = team_file(duration=0.5, sides=4, record=0.05) + ARMS


def test_an_arm_the_law_refuses_is_named(tmp_path):
    """Every arm is validated when the comparison is planned; the error names the arm."""
    bad = TINY + "    turned: {controller.law: distance, phases: [{strategy: rotate, angle_deg: 30}]}\n"
    path = write(tmp_path, bad)
    with pytest.raises(config.ConfigError) as err:
        compare.plan(path, None, range(2))
    assert str(err.value) == (
        f"{path}: compare.arms.turned: phases[0].strategy: strategy 'rotate' is not available with "
        "controller.law 'distance' (laws that have it: deformation); distance supports: standard, fix_size "
        "(set by compare.arms.turned phases=[{angle_deg: 30, strategy: rotate}])")
    typo = write(tmp_path, TINY + "    typo: {controler.law: distance}\n", "typo.yaml")
    with pytest.raises(config.ConfigError, match=r"^\S+typo.yaml: compare.arms.typo: controler: unknown key "
                                                 r"\(did you mean 'controller'\?\)"):
        compare.plan(typo, None, range(1))


def test_an_arm_cannot_set_the_seed_or_a_non_key_path(tmp_path):
    seeded = write(tmp_path, TINY + "    seeded: {seed: 3}\n")
    with pytest.raises(config.ConfigError, match=r"compare.arms.seeded.seed: an arm cannot set seed: every arm "
                                                 r"runs the seeds of --seeds"):
        config.load(seeded)
    odd = write(tmp_path, TINY + "    odd: {'phases[0]..size': 1}\n", "odd.yaml")
    with pytest.raises(config.ConfigError, match=r"compare.arms.odd.phases\[0\]..size: 'phases\[0\]..size' is not "
                                                 "a key path"):
        config.load(odd)


def test_run_ignores_the_compare_section(tmp_path):
    with_arms = runner.execute(config.load(write(tmp_path, TINY)))
    without = runner.execute(config.load(write(tmp_path, team_file(duration=0.5, sides=4, record=0.05), "b.yaml")))
    np.testing.assert_array_equal(with_arms.data["q"], without.data["q"])
    assert with_arms.config.controller.law == "deformation"


def test_arms_times_seeds_are_planned_in_file_order(tmp_path):
    path = write(tmp_path, TINY)
    plan = compare.plan(path, None, range(3), ["duration=0.2"])
    assert plan.keys == ("arm", "seed")
    assert [p.name for p in plan.points] == [f"arm-{a}_seed-{s}" for a in ("shape", "held") for s in range(3)]
    laws = [plan.configs[p.name]["controller"]["law"] for p in plan.points]
    assert laws == ["deformation"] * 3 + ["displacement"] * 3
    assert {plan.configs[p.name]["duration"] for p in plan.points} == {0.2}  # --set applies to every arm
    assert compare.chosen(plan) == ["shape", "held"]
    picked = compare.plan(path, ["held", "shape"], range(1))
    assert [p.name for p in picked.points] == ["arm-held_seed-0", "arm-shape_seed-0"]


def test_laws_picks_arms_by_name_and_refuses_others(tmp_path):
    path = write(tmp_path, TINY)
    hint = (f"its arms: shape, held (compare.arms; --set compare=null compares the laws "
            f"{', '.join(compare.laws.comparable())} instead)")
    with pytest.raises(config.ConfigError) as err:
        compare.plan(path, ["deformation"], range(1))
    assert str(err.value) == f"--laws: {path} has no arm 'deformation'; {hint}"
    with pytest.raises(config.ConfigError) as err:
        compare.plan(path, ["held", "held"], range(1))
    assert str(err.value) == f"--laws: give each arm once, got held,held; {hint}"
    with pytest.raises(config.ConfigError, match="^--with arm: the arms and seeds are --laws and --seeds$"):
        compare.plan(path, None, range(1), variants=[grid.parse_axis("arm=shape,held")])
    laws_again = compare.plan(path, ["deformation", "anchored"], range(1), ["compare=null"])
    assert laws_again.keys == ("controller.law", "seed") and compare.chosen(laws_again) == ["deformation", "anchored"]


def test_a_two_arm_comparison_has_a_column_and_runs_per_arm(tmp_path):
    from deformbench.sweep import backends

    plan = compare.plan(write(tmp_path, TINY), None, range(2))
    report = engine.execute(plan, tmp_path / "cmp", lambda n: backends.LocalBackend(1))
    table = compare.table(report, "deformbench compare exp.yaml --laws shape,held --seeds 2")
    assert table.startswith("# exp: 2 arms x 2 seeds\n")
    assert "| metric | better | shape | held |" in table and "| runs completed | | 2/2 | 2/2 |" in table
    assert "| `team_self_intersecting` | lower |" in table
    with open(report.folder / "results.csv", newline="") as f:
        results = list(csv.DictReader(f))
    assert [(r["arm"], r["seed"], r["status"]) for r in results] == [
        ("shape", "0", "completed"), ("shape", "1", "completed"),
        ("held", "0", "completed"), ("held", "1", "completed")]
    held = config.read(report.folder / "runs" / "arm-held_seed-0" / "config.yaml")
    assert held["controller"]["law"] == "displacement" and held["phases"][0]["size"] == 0.8
    # the same start for every arm at one seed
    q0 = [rundir.read_timeseries(report.folder / "runs" / f"arm-{a}_seed-0", ["q"])["q"][0] for a in ("shape", "held")]
    np.testing.assert_array_equal(*q0)


@pytest.mark.slow  # compare.png alone takes 4 s to draw
def test_compare_cli_runs_every_arm_and_draws_the_snapshots(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = cli.main(["compare", str(write(tmp_path, TINY)), "--seeds", "1", "--workers", "1", "--out", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    table = (out / "table.md").read_text()
    assert table in printed and "--laws shape,held --seeds 1`" in table
    assert "2 completed; comparison folder:" in printed
    assert "(table.md, compare.png, snapshots.png, results.csv, runs/)" in printed
    for image in ("compare.png", "snapshots.png"):
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_snapshot_panels_are_the_nearest_samples_then_the_first_self_intersection():
    data = {"t": np.arange(11) * 0.1, "team_self_intersects": np.array([0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0], np.int8)}
    assert compare._panels(data, [0.0, 0.52, 1.0, 2.0]) == [(0, False), (5, False), (10, False), (3, True)]
    assert compare._panels(data, [0.0, 0.3]) == [(0, False), (3, True)]
    data["team_self_intersects"][:] = 0
    assert compare._panels(data, [0.0, 0.5]) == [(0, False), (5, False)]


def test_the_journal_hexagon_seed0_counts_its_claim():
    """Sec. VI-A: from the shipped start, U_f with alpha_G = 10 alpha_H never self-intersects,
    where the displacement law [23] and U_f with alpha_G = 0 do (samples every 0.05 s)."""
    plan = compare.plan(catalog.resolve("journal_hexagon"), None, [0])
    counts = {}
    for point in plan.points:
        result = engine.run_point(engine.Task(point.name, plan.configs[point.name]))
        counts[point.params["arm"]] = result.run.summary["team_self_intersecting"]
    assert counts == {"U_f_alpha_g10": 0, "displacement": 2, "distance": 0, "U_f_alpha_g0": 11}
