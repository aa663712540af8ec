"""Experiment files: loading, unit conversion at load, defaults, and every class of bad input."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from deformbench import config
from deformbench.config import ConfigError, overrides
from tests.support import team_file, write

REPO = Path(__file__).resolve().parents[2]
SHIPPED = sorted((REPO / "experiments").glob("*.yaml"))

BASE = team_file()




def more(text: str) -> str:
    """BASE with the (indented) lines of ``text`` appended."""
    return BASE + textwrap.dedent(text)


def error(tmp_path: Path, text: str, sets=(), seed=None) -> str:
    """The one-line message of loading ``text`` (with overrides), which must fail."""
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        config.load(path, sets, seed)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_every_shipped_experiment_validates():
    assert len(SHIPPED) >= 5
    for path in SHIPPED:
        cfg = config.load(path)
        assert cfg.name == path.stem
        assert cfg.description and cfg.simulator in config.SIMULATORS


def test_conversions_happen_once_at_load(tmp_path):
    cfg = config.load(write(tmp_path, more("""\
        phases:
          - {until: 0.5, strategy: fix_size, size: 0.8}
          - {until: 1.0, strategy: rotate, angle_deg: 90, k_r: -2}
          - {until: 1.5, strategy: track, size: 0.4, angle_deg: -30}
          - {strategy: spin, rate_deg_s: 180}
        """)))
    shape = cfg.team.shape.geometry
    fix, rotate, track, spin = cfg.phases
    # eq. 7: s_d = s_h sqrt(c_s / N); the unit pentagon has c_s / N = 1
    assert math.isclose(fix.s_1 * math.sqrt(shape.c_s / shape.N), 0.8, rel_tol=1e-12)
    assert math.isclose(track.s_1 * math.sqrt(shape.c_s / shape.N), 0.4, rel_tol=1e-12)
    assert rotate.angle == math.pi / 2 and rotate.k_r == -2.0
    assert math.isclose(track.angle, -math.pi / 6, rel_tol=1e-15)
    assert spin.rate == math.pi
    assert spin.until == 2.0  # the last phase runs to the end


def test_polygon_geometry_and_defaults(tmp_path):
    cfg = config.load(write(tmp_path, BASE))
    c = cfg.team.shape.c
    assert c.shape == (5, 2)
    np.testing.assert_allclose(c[0], [0.0, 1.0], atol=1e-15)  # vertex 0 on top (angle_deg 90)
    np.testing.assert_allclose(np.linalg.norm(c, axis=1), 1.0)
    assert cfg.name == "exp" and cfg.seed == 0 and cfg.controller.law == "deformation"
    assert cfg.control_dt == cfg.dt and cfg.record.every == cfg.dt
    assert [(p.strategy, p.until) for p in cfg.phases] == [("standard", 2.0)]
    assert (cfg.steps, cfg.control_every, cfg.record_every, cfg.samples) == (200, 1, 1, 201)


def test_resolved_dump_reloads_identically(tmp_path):
    for path in SHIPPED:
        cfg = config.load(path)
        text = config.dump(cfg.model_dump(mode="json", exclude_none=True))
        again = config.load(write(tmp_path, text, "again.yaml"))
        assert again.model_dump() == cfg.model_dump()


def test_periods_in_steps(tmp_path):
    cfg = config.load(write(tmp_path, BASE + "control_dt: 0.05\nrecord: {every: 0.1}\n"))
    assert (cfg.control_every, cfg.record_every, cfg.samples) == (5, 10, 21)


def test_exponent_floats_and_overrides(tmp_path):
    path = write(tmp_path, BASE.replace("dt: 0.01", "dt: 1e-2"))
    cfg = config.load(path, ["noise.measurement_std=1e-3", "team.initial.random.center=[1, -1]",
                             "phases=[{strategy: fix_size, size: 2}]", "phases[0].size=0.5"], seed=9)
    assert cfg.dt == 0.01 and cfg.noise.measurement_std == 0.001 and cfg.seed == 9
    assert cfg.team.initial.random.center == [1.0, -1.0]
    assert cfg.phases[0].size == 0.5


def test_per_robot_gains_and_bias(tmp_path):
    cfg = config.load(write(tmp_path, more("""\
        controller: {gain: [1, 2, 3, 4, 5]}
        noise: {bias: {robot: 4, velocity: [0.1, 0]}}
        """)))
    assert cfg.controller.gain == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert cfg.noise.bias.robot == 4


ERRORS = [
    # (what is wrong, the file body, fragments of the message)
    ("unknown top-level key", BASE + "duraton: 3\n",
     ["duraton: unknown key (did you mean 'duration'?)", "allowed here: name, description"]),
    ("unknown nested key", BASE + "phases: [{strategy: fix_size, sizee: 1}]\n",
     ["phases[0].sizee: unknown key (did you mean 'size'?)", "allowed here: strategy, until"]),
    ("unknown key deep in team", BASE.replace("sides: 5", "sides: 5, radus: 2"),
     ["team.shape.polygon.radus: unknown key (did you mean 'radius'?)"]),
    ("wrong type", BASE.replace("dt: 0.01", "dt: fast"), ["dt: expected a number, got 'fast'"]),
    ("quoted number", BASE.replace("dt: 0.01", "dt: '0.01'"), ["dt: expected a number, got '0.01'"]),
    ("integer expected", BASE.replace("sides: 5", "sides: 5.5"),
     ["team.shape.polygon.sides: expected an integer, got 5.5"]),
    ("section not a mapping", BASE + "noise: 0.1\n",
     ["noise: expected a mapping of keys (key: value), got 0.1"]),
    ("out of range", BASE + "phases: [{until: 1, strategy: standard}, {strategy: fix_size, size: -0.5}]\n",
     ["phases[1].size: must be > 0, got -0.5"]),
    ("out of range above", BASE.replace("dt: 0.01", "dt: 5"), ["dt: must be <= 1, got 5"]),
    ("k_r sign", BASE + "phases: [{strategy: rotate, angle_deg: 10, k_r: 1}]\n",
     ["phases[0].k_r: must be < 0, got 1"]),
    ("non-finite", BASE.replace("duration: 2.0", "duration: .inf"),
     ["duration: must be a finite number, got inf"]),
    ("missing key", BASE.replace("duration: 2.0\n", ""), ["duration: missing: this key is required"]),
    ("unknown law", BASE + "controller: {law: deformaton}\n",
     ["controller.law: unknown law 'deformaton' (did you mean 'deformation'?); available: deformation"]),
    ("unknown strategy", BASE + "phases: [{strategy: fixsize, size: 1}]\n",
     ["phases[0].strategy: unknown strategy 'fixsize' (did you mean 'fix_size'?)",
      "allowed: standard, fix_size, rotate, track, spin"]),
    ("missing strategy", BASE + "phases: [{size: 1}]\n",
     ["phases[0].strategy: missing: every phase needs a strategy"]),
    ("until not increasing", BASE + "phases: [{until: 1.0, strategy: standard}, {until: 1.0, strategy: standard}]\n",
     ["phases[1].until: 1 s does not come after the previous phase's end (1 s)"]),
    ("until after the end", BASE + "phases: [{until: 3.0, strategy: standard}]\n",
     ["phases[0].until: 3 s is after the end of the run (duration 2 s)"]),
    ("until missing before the last", BASE + "phases: [{strategy: standard}, {strategy: standard}]\n",
     ["phases[0].until: missing: every phase but the last needs an end time"]),
    ("shape of the wrong count", BASE.replace("{polygon: {sides: 5}}", "{points: [[0, 0], [1, 0], [1, 1]]}")
     .replace("{random: {spread: 2.0}}", "{points: [[0, 0], [1, 0], [1, 1], [0, 1]]}"),
     ["team.shape.points: the desired shape has 3 points but team.initial.points places 4 robots"]),
    ("polygon of the wrong count", BASE.replace("{random: {spread: 2.0}}", "{points: [[0, 0], [1, 0], [1, 1]]}"),
     ["team.shape.polygon.sides: the desired shape has 5 points but team.initial.points places 3"]),
    ("coinciding points", BASE.replace("{polygon: {sides: 5}}", "{points: [[0, 0], [1, 0], [0, 0]]}"),
     ["team.shape.points: desired points 0 and 2 coincide at [0.0, 0.0]"]),
    ("all points at one place", BASE.replace("{polygon: {sides: 5}}", "{points: [[1, 1], [1, 1]]}"),
     ["team.shape.points: desired points 0 and 1 coincide"]),
    ("both shapes", BASE.replace("{polygon: {sides: 5}}", "{polygon: {sides: 3}, points: [[0, 0], [1, 0], [0, 1]]}"),
     ["team.shape: give exactly one of 'polygon' or 'points'"]),
    ("no point", BASE.replace("{polygon: {sides: 5}}", "{points: []}"),
     ["team.shape.points: needs at least 1 item, got 0"]),
    ("mixed 2D and 3D points", BASE.replace("{polygon: {sides: 5}}", "{points: [[0, 0], [1, 0, 2]]}"),
     ["team.shape.points[1]: desired point 1 has 3 coordinates but desired point 0 has 2: give every "
      "point [x, y] (a planar team) or every one [x, y, z] (a 3D team)"]),
    ("point of four numbers", BASE.replace("{polygon: {sides: 5}}", "{points: [[0, 0, 0, 1], [1, 0, 2, 0]]}"),
     ["team.shape.points[0]: takes at most 3 items, got 4"]),
    ("control_dt not a multiple", BASE + "control_dt: 0.015\n",
     ["control_dt: 0.015 s is not an integer multiple of dt = 0.01 s (ratio 1.5)"]),
    ("duration not a multiple", BASE.replace("duration: 2.0", "duration: 2.005"),
     ["duration: 2.005 s is not an integer multiple of dt = 0.01 s"]),
    ("record not a multiple", BASE + "control_dt: 0.02\nrecord: {every: 0.03}\n",
     ["record.every: 0.03 s is not an integer multiple of control_dt = 0.02 s"]),
    ("gains of the wrong count", BASE + "controller: {gain: [1, 2]}\n",
     ["controller.gain: 2 gains for a team of 5 robots"]),
    ("negative gain in a list", BASE + "controller: {gain: [1, 1, 1, 1, 0]}\n",
     ["controller.gain[4]: must be > 0, got 0"]),
    ("bias robot out of the team", BASE + "noise: {bias: {robot: 7, velocity: [0, 0]}}\n",
     ["noise.bias.robot: robot 7 does not exist: the team has robots 0..4"]),
    ("misspelt simulator", BASE + "simulator: kinematc\n",
     ["simulator: unknown simulator 'kinematc' (did you mean 'kinematic'?); allowed: kinematic, mujoco"]),
    ("bad name", BASE + "name: my run\n", ["name: must be letters, digits"]),
    ("recording too large", BASE.replace("duration: 2.0", "duration: 10000.0").replace("sides: 5", "sides: 200"),
     ["record.every: 1000001 samples of 200 robots need 900.1 GiB: raise record.every or shorten the run"]),
    ("empty file", "", ["the file is empty"]),
    ("comments only", "# nothing\n", ["the file is empty"]),
    ("not a mapping", "- 1\n- 2\n", ["the file must hold a mapping of keys", "got list"]),
    ("YAML syntax", "duration: 2\ndt: [0.1\nteam: 3\n", ["line 3, column 5: invalid YAML"]),
    ("YAML tab indentation", "duration: 2\nteam:\n\tshape: 1\n", ["invalid YAML"]),
    ("duplicate key", BASE + "dt: 0.02\n", ["line 6, column 1: invalid YAML: key 'dt' appears twice",
                                            "first on line 2"]),
]


@pytest.mark.parametrize("body, fragments", [e[1:] for e in ERRORS], ids=[e[0] for e in ERRORS])
def test_bad_file_errors(tmp_path, body, fragments):
    message = error(tmp_path, body)
    assert message.startswith(str(tmp_path / "exp.yaml") + ": ")
    for fragment in fragments:
        assert fragment in message


def test_several_problems_are_counted(tmp_path):
    message = error(tmp_path, BASE.replace("dt: 0.01", "dt: -1") + "seed: -3\n")
    assert message.endswith("seed: must be >= 0, got -3 [and 1 more: dt]")


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(ConfigError, match=r"nope\.yaml: no such file$"):
        config.load(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="is a folder, not an experiment file"):
        config.load(tmp_path)


SET_ERRORS = [
    ("dt", "--set dt: missing '=': write --set key.path=value"),
    ("=3", "--set =3: '' is not a key path"),
    ("phases[x]=1", "--set phases[x]=1: 'phases[x]' is not a key path"),
    ("dt=[1,", "--set dt=[1,: the value '[1,' is not valid YAML"),
    ("phases[1].size=3", "--set phases[1].size=3: phases[1] does not exist in"),
    ("dt.x=3", "--set dt.x=3: dt is the value 0.01, not a mapping, so it has no key 'x'"),
    ("team[0]=3", "--set team[0]=3: team is a mapping, not a list, so it has no item [0]"),
]


@pytest.mark.parametrize("expr, fragment", SET_ERRORS, ids=[e[0] for e in SET_ERRORS])
def test_bad_set_expressions(tmp_path, expr, fragment):
    assert fragment in error(tmp_path, BASE, [expr])


def test_set_value_errors_name_the_option(tmp_path):
    message = error(tmp_path, BASE, ["phases=[{strategy: fix_size, size: 1}]", "phases[0].size=-1"])
    assert message.endswith("phases[0].size: must be > 0, got -1 (set by --set phases[0].size=-1)")
    assert error(tmp_path, BASE, ["noise.sttd=1"]).startswith(
        f"{tmp_path / 'exp.yaml'}: noise.sttd: unknown key")
    assert error(tmp_path, BASE, seed=-1).endswith("seed: must be >= 0, got -1 (set by --seed -1)")


def test_overrides_create_missing_mappings_and_copy():
    raw = {"duration": 1.0}
    out = overrides.apply(raw, [overrides.parse("noise.bias.robot=2"), overrides.parse("description=")])
    assert out == {"duration": 1.0, "noise": {"bias": {"robot": 2}}, "description": None}
    assert raw == {"duration": 1.0}
    assert overrides.parse("phases[0].centroid_velocity=[0.1, 0]").path == ("phases", 0, "centroid_velocity")


def test_schema_reference_is_up_to_date():
    expected = config.schema_markdown()
    assert (REPO / "docs" / "schema.md").read_text() == expected, \
        "docs/schema.md is stale: regenerate it with `deformbench schema > docs/schema.md`"


def test_schema_reference_documents_every_key():
    text = config.schema_markdown()
    for strategy in config.STRATEGIES:
        assert f"#### `strategy: {strategy}`" in text
    for section in ("team", "team.shape", "team.shape.polygon", "team.initial", "team.initial.random",
                    "controller", "phases[i]", "noise", "noise.bias", "record"):
        assert f"### `{section}`" in text
    for key in ("duration", "control_dt", "max_speed", "gain", "centroid_velocity", "rate_deg_s",
                "measurement_std", "spread", "angle_deg", "k_r", "every"):
        assert f"| `{key}` |" in text
    assert "| `dt` | number | **required** | (0, 1] |" in text
    assert "| `k_r` | number | `-1` | [-1000, 0) |" in text


def test_readme_example_file_validates(tmp_path):
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Experiments from YAML"):]
    example = section[section.index("```yaml\n") + 8:section.index("```\n", section.index("```yaml\n"))]
    cfg = config.load(write(tmp_path, example, "readme.yaml"))
    assert [p.strategy for p in cfg.phases] == ["fix_size", "rotate"] and cfg.N == 4
