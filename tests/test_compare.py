"""`deformbench compare`: end to end on a tiny case, the table's statistics by hand, config refusals."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from deformbench import cli, compare, config, metrics, rundir, runner
from deformbench.config import grid
from deformbench.sweep import engine
from deformbench.sweep.stats import mean_ci
from tests.support import team_file, write

REPO = Path(__file__).resolve().parent.parent

TINY = team_file(duration=1.0, noise="{actuation_std: 0.01}", record=0.05)




def _compare_tiny(tmp_path) -> Path:
    """The comparison folder of TINY, two laws x two seeds, by the CLI."""
    out = tmp_path / "cmp"
    code = cli.main(["compare", str(write(tmp_path, TINY)), "--laws", "deformation,displacement",
                     "--seeds", "2", "--workers", "1", "--out", str(out)])
    assert code == 0
    return out


@pytest.mark.slow  # a whole comparison; fast: test_with_adds_a_column_per_law_and_variant
def test_compare_end_to_end_on_a_tiny_case(tmp_path, capsys, monkeypatch):
    """The table, results and runs of a whole comparison, and its two figures as built (their
    rasterising, most of this test's time, is test_compare_writes_both_figures_as_png's)."""
    built = {}

    def build_only(build, report):
        built[build.__name__] = (build(report), report)
        return b"\x89PNG\r\n\x1a\n"

    monkeypatch.setattr(compare, "_png", build_only)
    out = _compare_tiny(tmp_path)
    fig, report = built["_figure"]
    boxes = [m.name for m, _ in compare.boxed(report)]
    assert boxes and len(fig.axes) == 1 + len(boxes)  # gamma over time, then one box plot a metric
    assert [ax.get_title().split(" (")[0] for ax in fig.axes[1:]] == boxes
    assert [line.get_label() for line in fig.axes[0].get_lines()] == ["deformation (2 runs)", "displacement (2 runs)"]
    fig, _ = built["_snapshots"]
    assert len(fig.axes) == 2 * len(compare.SNAPSHOT_FRACTIONS)  # a row a law, a panel a snapshot time
    printed = capsys.readouterr().out
    table = (out / "table.md").read_text()
    assert table in printed and "4 completed; comparison folder:" in printed
    assert table.startswith("# exp: 2 laws x 2 seeds\n")
    assert "Produced by `deformbench compare" in table and "--laws deformation,displacement --seeds 2`" in table
    assert "| metric | better | deformation | displacement |" in table
    assert "| runs completed | | 2/2 | 2/2 |" in table
    assert "**" in table and "`peak_grasp_force`" not in table  # no physics metric in a kinematic run
    assert "| `team_self_intersecting` | lower |" in table and "`gamma_obj_mean`" not in table  # no object
    with open(out / "results.csv", newline="") as f:
        results = list(csv.DictReader(f))
    assert [(r["controller.law"], r["seed"]) for r in results] == [
        ("deformation", "0"), ("deformation", "1"), ("displacement", "0"), ("displacement", "1")]
    # the same starts for every law at one seed, other starts at another seed
    q0 = {(r["controller.law"], r["seed"]): rundir.read_timeseries(out / "runs" / r["point"], ["q"])["q"][0]
          for r in results}
    np.testing.assert_array_equal(q0["deformation", "0"], q0["displacement", "0"])
    assert not np.array_equal(q0["deformation", "0"], q0["deformation", "1"])
    # the deformation law keeps the centroid (up to the actuation noise) and H (Prop. 2)
    deformation = [r for r in results if r["controller.law"] == "deformation"]
    assert all(float(r["alpha_change"]) < 0.05 for r in deformation)


@pytest.mark.slow
def test_compare_writes_both_figures_as_png(tmp_path):
    out = _compare_tiny(tmp_path)
    for image in ("compare.png", "snapshots.png"):
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / image).stat().st_size > 10_000


def test_mean_and_confidence_interval_by_hand():
    e = mean_ci([1.0, 2.0, None, 3.0, 4.0, float("nan")])
    # mean 2.5, s^2 = (2.25 + 0.25 + 0.25 + 2.25) / 3, t_{0.975, 3} = 3.182446305 (tables)
    assert e.n == 4 and e.mean == 2.5
    assert math.isclose(e.half_width, 3.182446305284263 * math.sqrt(5.0 / 3.0) / 2.0, rel_tol=1e-12)
    assert e.format() == "2.5 ± 2.05"
    assert mean_ci([7.0]).format() == "7" and mean_ci([None]).format() == "–"
    # two values: t_{0.975, 1} = 12.706204736
    assert math.isclose(mean_ci([0.0, 2.0]).half_width, 12.706204736174707 * math.sqrt(2.0) / math.sqrt(2.0))


def fake_report(rows) -> engine.Report:
    points = tuple(grid.Point({"controller.law": r["controller.law"], "seed": r["seed"]}, r["point"]) for r in rows)
    plan = engine.Plan("x.yaml", "fake", ("controller.law", "seed"), points, {})
    full = [{"status": "completed", "message": "", **{m.name: None for m in metrics.COLUMNS}, **r} for r in rows]
    return engine.Report(Path("/nonexistent"), plan, full, len(rows), 0, None)


def test_compare_png_boxes_only_the_metrics_that_differ_between_runs():
    rows = [
        {"point": "a0", "controller.law": "a", "seed": 0, "path_length": 1.0, "min_distance": 0.5, "at_limit": 0},
        {"point": "a1", "controller.law": "a", "seed": 1, "path_length": 2.0, "min_distance": 0.5, "at_limit": 0},
        {"point": "b0", "controller.law": "b", "seed": 0, "path_length": 1.0, "min_distance": None, "at_limit": 0},
        {"point": "b1", "controller.law": "b", "seed": 1, "path_length": 4.0, "min_distance": 0.7, "at_limit": 0,
         "status": "diverged"},
    ]
    boxes = compare.boxed(fake_report(rows))
    # at_limit is 0 everywhere and min_distance 0.5 in every completed run that defines it: no panel
    assert [(m.name, values) for m, values in boxes] == [("path_length", [[1.0, 2.0], [1.0]])]


def test_table_statistics_match_a_hand_computation():
    rows = [
        {"point": "a0", "controller.law": "a", "seed": 0, "path_length": 1.0, "min_distance": 0.1},
        {"point": "a1", "controller.law": "a", "seed": 1, "path_length": 2.0, "min_distance": 0.3},
        {"point": "a2", "controller.law": "a", "seed": 2, "path_length": 3.0, "min_distance": None},
        {"point": "b0", "controller.law": "b", "seed": 0, "path_length": 5.0, "min_distance": 0.5},
        {"point": "b1", "controller.law": "b", "seed": 1, "path_length": 7.0, "min_distance": 0.7},
        {"point": "b2", "controller.law": "b", "seed": 2, "status": "diverged", "message": "diverged: at step 9",
         "path_length": 1e9},
    ]
    table = compare.table(fake_report(rows))
    # law a: path 1, 2, 3 -> mean 2, s = 1, t_{0.975,2} = 4.302652730 -> half-width 2.48
    # law b: the diverged run is left out -> 5, 7: mean 6, s = sqrt(2), 12.7062 -> 12.7
    assert "| `path_length` | lower | **2 ± 2.48** | 6 ± 12.7 |" in table
    # min_distance is better higher: b (0.6) wins; a has it for 2 of its 3 runs: (2/3)
    assert "| `min_distance` | higher | 0.2 ± 1.27 (2/3) | **0.6 ± 1.27** |" in table
    assert "| runs completed | | 3/3 | 2/3 |" in table
    assert "- b2: diverged: diverged: at step 9" in table
    assert "`gamma_ratio`" not in table  # no run defines it
    tie = compare.table(fake_report([{"point": "a", "controller.law": "a", "seed": 0, "path_length": 1.0},
                                     {"point": "b", "controller.law": "b", "seed": 0, "path_length": 1.0}]))
    assert "| `path_length` | lower | 1 | 1 |" in tie  # equal means: no winner in bold


def test_baselines_refuse_the_deformation_only_strategies(tmp_path):
    path = write(tmp_path, TINY + "phases:\n  - {until: 0.5, strategy: fix_size, size: 0.5}\n"
                                  "  - {strategy: rotate, angle_deg: 30}\n")
    assert config.load(path).controller.law == "deformation"
    with pytest.raises(config.ConfigError) as info:
        config.load(path, ["controller.law=distance"])
    message = str(info.value)
    assert message.startswith(f"{path}: phases[1].strategy: strategy 'rotate' is not available with "
                              "controller.law 'distance' (laws that have it: deformation); "
                              "distance supports: standard, fix_size")
    with pytest.raises(config.ConfigError, match=r"phases\[1\]\.strategy: strategy 'rotate'"):
        compare.plan(path, ["deformation", "anchored"], range(2))
    for strategy in ("track, size: 0.5", "spin, rate_deg_s: 10"):
        with pytest.raises(config.ConfigError, match="is not available with controller.law 'anchored'"):
            config.load(write(tmp_path, TINY + f"phases: [{{strategy: {strategy}}}]\n"), ["controller.law=anchored"])


def test_baseline_scales_edges_and_what_the_laws_refuse(tmp_path):
    path = write(tmp_path, TINY + "phases:\n  - {until: 0.5, strategy: standard}\n"
                                  "  - {strategy: fix_size, size: 0.5}\n")
    cfg = config.load(path, ["controller.law=distance", "controller.edges=[[0, 1], [1, 2], [2, 3], [3, 4]]"])
    standard, fix = runner.build_controller(cfg).controllers
    assert standard.scale is None and math.isclose(fix.scale, cfg.phases[1].s_1)  # s = s_1: one target size
    assert standard.A.sum() == 8  # the path graph, both directions
    for sets, fragment in [
        (["controller.edges=[[0, 1]]"], "controller.edges: the deformation law fits every robot at once"),
        (["controller.law=distance", "controller.edges=[[0, 1], [2, 3]]"],
         "controller.edges: the sensing graph is disconnected"),
        (["controller.law=distance", "controller.edges=[[0, 7]]"], "controller.edges: edge [0, 7] names a robot"),
        (["controller.law=affine", "controller.edges=[[0, 1], [1, 2], [2, 3], [3, 4]]"],
         "controller.law: the affine law supports only the complete sensing graph"),
        (["controller.law=affine", "team.shape.polygon.sides=3"], "controller.law: the affine law needs N >= 4"),
        (["controller.law=displacment"], "unknown law 'displacment' (did you mean 'displacement'?)"),
    ]:
        with pytest.raises(config.ConfigError) as info:
            config.load(path, sets)
        assert fragment in str(info.value), str(info.value)
    with pytest.raises(config.ConfigError, match="--laws: unknown law 'nope'"):
        compare.plan(path, ["deformation", "nope"], range(2))


def test_shipped_comparison_validates_for_every_law():
    path = REPO / "experiments" / "compare_kinematic.yaml"
    plan = compare.plan(path, compare.laws.comparable(), range(2))
    assert len(plan.points) == 2 * len(compare.laws.comparable()) == 14


TINY_3D = ("duration: 1.0\ndt: 0.01\nrecord: {every: 0.05}\nnoise: {actuation_std: 0.01}\nteam:\n"
           "  shape: {points: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]}\n"
           "  initial: {random: {spread: 2.0, center: [0, 0, 1]}}\n"
           "phases:\n  - {until: 0.5, strategy: standard}\n  - {strategy: fix_size, size: 0.5}\n")


def test_compare_on_a_3d_team(tmp_path, monkeypatch):
    # compare.png, most of this test's time, is checked by test_compare_writes_both_figures_as_png (slow)
    monkeypatch.setattr(compare, "figure", lambda report: b"")
    out = tmp_path / "cmp3"
    names = ["deformation", "coordinate_free", "affine"]
    code = cli.main(["compare", str(write(tmp_path, TINY_3D)), "--laws", ",".join(names), "--seeds", "2",
                     "--workers", "1", "--out", str(out)])
    assert code == 0
    table = (out / "table.md").read_text()
    assert "| runs completed | | 2/2 | 2/2 | 2/2 |" in table
    assert "`alpha_change`" in table and "`peak_grasp_force`" not in table
    with open(out / "results.csv", newline="") as f:
        results = list(csv.DictReader(f))
    q0 = {}
    for r in results:
        ts = rundir.read_timeseries(out / "runs" / r["point"], ["q", "rotation"])
        assert ts["q"].shape[1:] == (5, 3) and ts["rotation"].shape[1:] == (3,)
        q0[r["controller.law"], r["seed"]] = ts["q"][0]
        # none of these laws turns H (affine keeps it exactly: Omega q is orthogonal to c_io)
        assert float(r["alpha_change"]) < 0.05, (r["point"], r["alpha_change"])
    for law in names:  # one start per seed, whatever the law
        np.testing.assert_array_equal(q0[law, "0"], q0["deformation", "0"])
    assert not np.array_equal(q0["deformation", "0"], q0["deformation", "1"])
    # the baselines' fix_size phase holds s_1, the scale of the deformation law's target size
    cfg = config.load(write(tmp_path, TINY_3D), ["controller.law=coordinate_free"])
    standard, fix = runner.build_controller(cfg).controllers
    assert standard.scale is None and math.isclose(fix.scale, cfg.phases[1].s_1)


def test_3d_baselines_refuse_what_they_cannot_run(tmp_path):
    path = write(tmp_path, TINY_3D)
    rotate = TINY_3D.replace("{strategy: fix_size, size: 0.5}", "{strategy: rotate, angle_deg: 30, axis: [0, 0, 1]}")
    with pytest.raises(config.ConfigError, match=r"phases\[1\]\.strategy: strategy 'rotate' is not available"):
        compare.plan(write(tmp_path, rotate, "rotate.yaml"), ["deformation", "coordinate_free"], range(2))
    four = TINY_3D.replace(", [1, 1, 1]]", "]")  # a tetrahedron: no stress on 4 non-coplanar points
    with pytest.raises(config.ConfigError, match="the affine law needs N >= 5 robots"):
        compare.plan(write(tmp_path, four, "four.yaml"), ["affine"], range(1))
    plan = compare.plan(path, compare.laws.comparable(), range(2))
    assert len(plan.points) == 2 * len(compare.laws.comparable())


def test_with_adds_a_column_per_law_and_variant(tmp_path):
    """--with 'safety=null,{...}': every law without and with the filter, a column each; the
    filtered columns define the safety metrics, the others do not."""
    path = write(tmp_path, TINY)
    plan = compare.plan(path, ["deformation", "anchored"], range(2),
                        variants=[grid.parse_axis("safety=null,{min_distance: 0.05}")])
    assert len(plan.points) == 8
    with pytest.raises(config.ConfigError, match="--with seed: the laws and seeds are --laws and --seeds"):
        compare.plan(path, ["deformation"], range(2), variants=[grid.parse_axis("seed=1,2")])
    from deformbench.sweep import backends

    report = engine.execute(plan, tmp_path / "cmp", lambda n: backends.LocalBackend(1))
    table = compare.table(report)
    assert "| metric | better | deformation | deformation +safety | anchored | anchored +safety |" in table
    assert "| runs completed | | 2/2 | 2/2 | 2/2 | 2/2 |" in table
    row = next(line for line in table.splitlines() if line.startswith("| `safety_share`"))
    assert row.count("(0/2)") == 2


def test_the_default_laws_are_those_that_output_velocities(tmp_path):
    assert compare.laws.comparable() == [n for n in compare.laws.available() if n != "herguedas"]
    plan = compare.plan(REPO / "experiments" / "compare_kinematic.yaml", None, range(1))
    assert compare.chosen(plan) == compare.laws.comparable()
    herguedas = ("duration: 0.2\ndt: 0.01\nteam:\n  shape: {points: [[1, 0], [0, 1], [-1, 0], [0, -1]]}\n"
                 "  initial: {points: [[0, 0], [2, 0], [2, 2], [0, 2]]}\n  dynamics: {model: double_integrator}\n"
                 "controller: {law: herguedas}\nphases:\n  - {strategy: herguedas, size: 1.0}\n")
    path = tmp_path / "herguedas.yaml"
    path.write_text(herguedas)
    assert compare.chosen(compare.plan(path, ["herguedas"], range(2))) == ["herguedas"]
