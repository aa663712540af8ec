"""`deformbench validate` is `run` minus stepping: it refuses what run refuses (MuJoCo's compile
rules checked up front, any other compile error translated, the initial draw, the run budget by
the step-cost model), each as the same one line with exit status 2."""

from __future__ import annotations

import time

import mujoco
import pytest

from deformbench import cli, config, physics
from deformbench.bench import cost as bench_cost
from deformbench.config import cost
from tests.support import EXPERIMENTS, refused, write

ROD = EXPERIMENTS / "paper_fig2_rod.yaml"
SHEET = EXPERIMENTS / "sheet_square.yaml"
CLOTH = EXPERIMENTS / "cloth_lift.yaml"
CABLE = EXPERIMENTS / "cable_arc.yaml"
#: The cloth of the adversarial pass: 80 x 80 vertices, 10 to 18 s a step on a loaded machine.
BIG_CLOTH = ["object.vertices=80", "object.radius=0.002"]


def sets(*overrides: str) -> list[str]:
    return [a for s in overrides for a in ("--set", s)]


def refused_alike(capsys, tmp_path, path, overrides) -> str:
    """The one line validate and run both print for ``path`` with ``overrides``; run writes nothing."""
    checked = refused(capsys, "validate", path, *sets(*overrides))
    out = tmp_path / "run"
    assert refused(capsys, "run", path, "--out", out, *sets(*overrides)) == checked
    assert not out.exists()
    return checked


def test_a_rod_too_thick_for_its_vertex_spacing_is_refused_alike_by_validate_and_run(capsys, tmp_path):
    err = refused_alike(capsys, tmp_path, ROD, ["object.vertices=200", "object.radius=0.003", "object.start=null"])
    assert err == (f"deformbench: error: {ROD}: object.radius: 0.003 m is too thick for the vertex spacing "
                   "0.005025 m of 200 vertices: the spacing must exceed 2 * radius = 0.006 m (MuJoCo's flexcomp "
                   "rule): use object.radius < 0.002513 m, at most 167 object.vertices or a longer object "
                   "(set by --set object.radius=0.003)\n")


def test_a_sheet_thicker_than_its_grid_spacing_is_refused_alike_by_validate_and_run(capsys, tmp_path):
    err = refused_alike(capsys, tmp_path, SHEET, ["object.radius=0.03"])
    assert err == (f"deformbench: error: {SHEET}: object.radius: 0.03 m is too thick for the vertex spacing "
                   "0.05 m of 9 vertices per side: the spacing must exceed 2 * radius = 0.06 m (MuJoCo's "
                   "flexcomp rule): use object.radius < 0.025 m, at most 7 object.vertices per side or a longer "
                   "object (set by --set object.radius=0.03)\n")


def test_a_cloth_within_twice_its_radius_but_not_its_contact_margin_is_refused_alike(capsys, tmp_path):
    # 2 r = 0.04 m < spacing 0.05 m, but a 3D object's contacts have a margin of one radius:
    # MuJoCo wants 3 r = 0.06 m ("Spacing must be larger than geometry size" at compile time)
    err = refused_alike(capsys, tmp_path, CLOTH, ["object.radius=0.02"])
    assert err == (f"deformbench: error: {CLOTH}: object.radius: 0.02 m is too thick for the vertex spacing "
                   "0.05 m of 11 vertices per side: the spacing must exceed 2 * radius + the contact margin "
                   "0.02 m = 0.06 m (MuJoCo's flexcomp rule): use object.radius < 0.01667 m, at most 9 "
                   "object.vertices per side or a longer object (set by --set object.radius=0.02)\n")


def test_a_cable_thicker_than_a_third_of_its_spacing_is_refused_alike(capsys, tmp_path):
    err = refused_alike(capsys, tmp_path, CABLE, ["object.vertices=200", "object.radius=0.002"])
    assert "object.radius: 0.002 m is too thick for the vertex spacing 0.005025 m of 200 vertices: the spacing " \
           "must exceed 2 * radius + the contact margin 0.002 m = 0.006 m" in err


@pytest.mark.parametrize("path", [CLOTH, CABLE, SHEET, ROD], ids=["cloth", "cable", "sheet", "rod"])
def test_the_thickest_radius_the_check_accepts_compiles_in_mujoco(path):
    """The rule is MuJoCo's: 0.1 % inside the bound the message gives the model compiles, 0.1 %
    outside it is refused."""
    base = config.load(path, ["object.start=null"])
    spec = base.scene_spec()
    o = spec.object
    thickest = o.spacing / (2 + spec.contact_margin / o.radius)
    cfg = config.load(path, ["object.start=null", f"object.radius={thickest * 0.999!r}"])
    assert physics.build(cfg.scene_spec()).compile().nflex == 1
    with pytest.raises(config.ConfigError, match=r"object\.radius: .* is too thick for the vertex spacing"):
        config.load(path, ["object.start=null", f"object.radius={thickest * 1.001!r}"])


def test_an_unforeseen_mujoco_compile_error_is_one_line_naming_the_object_section(capsys, tmp_path, monkeypatch):
    def refuse(xml, assets=None):
        raise ValueError("XML Error: a rule deformbench does not know\nElement 'flexcomp', line 44\n")

    monkeypatch.setattr(mujoco.MjModel, "from_xml_string", staticmethod(refuse))
    monkeypatch.chdir(tmp_path)
    said = ("object: MuJoCo cannot compile the scene of this rod: \"XML Error: a rule deformbench does not "
            "know\" (Element 'flexcomp', line 44 of the generated model); change the object section "
            "(docs/physics.md lists MuJoCo's compile rules deformbench checks)\n")
    assert refused(capsys, "validate", ROD) == f"deformbench: error: {ROD}: {said}"
    assert list(tmp_path.iterdir()) == []  # validate writes nothing (no MUJOCO_LOG.TXT either)
    assert refused(capsys, "run", ROD, "--out", tmp_path / "run") == f"deformbench: error: {ROD}: {said}"
    assert list(tmp_path.iterdir()) == []  # run leaves no folder: it failed before it began


def test_an_80_by_80_cloth_is_refused_alike_with_its_estimate_and_the_budget_key(capsys, tmp_path):
    each = cost.step_seconds("cloth", 6400, True)
    hours = 8000 * each / 3600
    assert 2.0 < each < 40.0  # 1.75 s measured at 61 x 61; 10 to 18 s wall (a loaded machine) at 80 x 80
    err = refused_alike(capsys, tmp_path, CLOTH, BIG_CLOTH)
    assert err == (f"deformbench: error: {CLOTH}: duration: 16 s in steps of dt = 0.002 s is 8e+03 steps; at an "
                   f"estimated {each:.3g} s a step (a 6400-vertex cloth on a floor: docs/physics.md, the cost "
                   f"model) that is {hours:.3g} hours, more than budget_hours = 3: raise dt, shorten the run, use "
                   f"fewer object.vertices or raise budget_hours (to {cost.round_up(hours)} for this "
                   "one)\n")


def test_raising_budget_hours_accepts_the_80_by_80_cloth_at_validation(tmp_path):
    hours = 8000 * cost.step_seconds("cloth", 6400, True) / 3600
    budget = cost.round_up(hours)
    cfg = config.load(CLOTH, [*BIG_CLOTH, f"budget_hours={budget}"])  # validation only: never built or run
    assert (cfg.object.vertex_count, cfg.budget_hours, cfg.steps) == (6400, float(budget), 8000)


def test_the_cost_model_estimates_a_40_vertex_rod_step_within_a_factor_of_four():
    cfg = bench_cost.case("rod", 40, False)
    measured = bench_cost.measure(cfg, seconds=0.3, repeats=1)
    estimate = cost.step_seconds("rod", 40, False)
    # the table was measured on a loaded machine (305 us here, about 100 on a quiet one)
    assert 1 / 4 < estimate / measured < 4, (estimate, measured)


def test_a_random_start_that_never_meets_min_distance_is_refused_by_validate(capsys, tmp_path):
    path = write(tmp_path, "duration: 1\ndt: 0.01\nteam:\n  shape: {polygon: {sides: 5}}\n"
                           "  initial: {random: {spread: 0.1, min_distance: 1.0}}\n")
    started = time.perf_counter()
    assert refused(capsys, "validate", path) == (
        f"deformbench: error: {path}: team.initial.random: 10000 draws of 5 robots in a 0.1 m square all put "
        "two robots closer than min_distance 1 m: widen spread or lower min_distance\n")
    assert time.perf_counter() - started < 2.0
    assert cli.main(["validate", str(path), "--set", "team.initial.random.spread=20"]) == 0
    assert capsys.readouterr().out == f"ok: {path} (kinematic, 5 robots, 1 s, 1 phase, 101 samples)\n"


def test_the_fitted_cost_table_is_the_fit_of_the_measured_one():
    for key, rows in cost.MEASURED.items():
        a, b, p = bench_cost.fit(*zip(*rows))
        assert cost.FIT[key] == (round(a, 1), float(f"{b:.4g}"), p), key


def test_the_cost_fit_reproduces_every_measured_step_within_25_percent():
    for (kind, floor), rows in cost.MEASURED.items():
        for vertices, us in rows:
            assert abs(cost.step_seconds(kind, vertices, floor) * 1e6 / us - 1) < 0.25, (kind, floor, vertices)


def test_a_hanging_cable_is_costed_as_on_a_floor_and_says_so():
    assert cost.step_seconds("cable", 41, False) == cost.step_seconds("cable", 41, True)
    assert cost.describe("cable", 41, False) == "a 41-vertex cable, costed as on a floor"
    assert cost.describe("rod", 40, False) == "a 40-vertex rod"
