"""Hostile input (the issue "Installs anywhere, survives anything"): a user's mistake is one line
on stderr naming the file or the key, exit status 2, nothing written, and it comes back at once;
what is accepted finishes (bounded steps, sheet sizes and recordings)."""

from __future__ import annotations

import os
import sys
import time
import tracemalloc

import pytest

from deformbench import config, recorder, runner
from deformbench.config import ConfigError, grid, yamlio
from deformbench.config.errors import SHOWN, show
from deformbench.recorder import BLOCK_ROWS, Recorder
from tests.support import EXPERIMENTS, refused, team_file, write

BASE = team_file()
ROD = EXPERIMENTS / "paper_fig2_rod.yaml"
#: Options that make a command write: its folder is under tmp_path / "out".
WRITERS = {"validate": [], "run": ["--out"], "sweep": ["--grid", "seed=0,1", "--out"]}


def bomb(levels: int = 9) -> str:
    """A YAML flow list of nested anchors, each level nine aliases of the one before: 360
    characters that expand to 9**9 values."""
    names = "abcdefghijklmnop"
    items = ["&a [" + ", ".join(["x"] * 9) + "]"]
    items += [f"&{names[i]} [" + ", ".join([f"*{names[i - 1]}"] * 9) + "]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def command(name: str, path, tmp_path) -> list:
    """argv of ``name`` on the file ``path``, writing (if it writes) into tmp_path / "out"."""
    extra = WRITERS[name] + ([tmp_path / "out"] if WRITERS[name] else [])
    return [name, path, *extra]


# ----------------------------------------------------------------- 1. the alias bomb

BOMBS = {
    "description": BASE + f"description: {bomb()}\n",
    "name": BASE + f"name: {bomb()}\n",
    "simulator": BASE + f"simulator: {bomb()}\n",
    "sweep.grid.seed": BASE + f"sweep:\n  grid:\n    seed: {bomb()}\n",
}


@pytest.mark.parametrize("name", WRITERS)
@pytest.mark.parametrize("key", BOMBS)
def test_an_alias_bomb_is_refused_at_once(tmp_path, capsys, key, name):
    path = write(tmp_path, BOMBS[key])
    start = time.perf_counter()
    err = refused(capsys, *command(name, path, tmp_path),
                  fragments=[f"{path}: line ", f"{key}: the aliases (*name) expand the YAML to 4903290",
                             f"values, 490329036 of them repeats (at most {yamlio.MAX_REPEATS})"])
    assert time.perf_counter() - start < 1.0  # the failure mode is a hang at 2-4 GB
    assert len(err) < 300
    assert not (tmp_path / "out").exists()


def test_show_looks_only_at_what_it_shows():
    shared = ["x"] * 9
    for _ in range(12):  # 9**13 items, all one list object: repr() would never end
        shared = [shared] * 9
    deep = []
    for _ in range(3000):
        deep = [deep]
    cyclic = [1]
    cyclic.append(cyclic)
    values = [shared, deep, cyclic, "y" * 10**7, 10**5000, [10**5000], -(10**400)]
    start = time.perf_counter()
    texts = [show(v) for v in values]
    assert time.perf_counter() - start < 0.1
    assert all(len(t) <= SHOWN for t in texts)
    assert texts[0].startswith("[[[[[[[[[[[[['x', 'x', ") and texts[0].endswith("...")
    assert texts[4] == "an integer of 5001 digits" and texts[6] == "an integer of 401 digits"
    assert show(10**4000 - 1) == "an integer of 4000 digits"
    assert show([1, None, True, "a"]) == "[1, null, true, 'a']" and show({"a": 1}) == "a mapping"


# ----------------------------------------------------------------- 2. one line instead of a traceback

def test_complex_keys_are_refused(tmp_path, capsys):
    top = write(tmp_path, BASE + "? [1, 2]\n: 3\n", "top.yaml")
    refused(capsys, "validate", top,
            fragments=[f"{top}: line 6, column 3: invalid YAML: a mapping key must be a name or a number, got a list"])
    inside = write(tmp_path, BASE + "noise:\n  ? {a: 1}\n  : 3\n", "inside.yaml")
    refused(capsys, "validate", inside, fragments=[f"{inside}: line 7, column 5: ", "got a mapping"])
    refused(capsys, "validate", write(tmp_path, BASE), "--set", "name={[1]: 2}",
            fragments=["--set name={[1]: 2}: the value '{[1]: 2}' is not valid YAML (a mapping key must be"])


def test_deep_nesting_is_refused(tmp_path, capsys):
    path = write(tmp_path, BASE + "seed: " + "[" * 3000 + "]" * 3000 + "\n")
    refused(capsys, "validate", path, fragments=[
        f"{path}: line 6, column 56: lists and mappings nest more than {yamlio.MAX_DEPTH} deep"])
    chain = "".join(f"l{i}: &l{i} [{f'*l{i - 1}' if i else 0}]\n" for i in range(60))
    refused(capsys, "validate", write(tmp_path, BASE + chain), fragments=["aliases (*name) nest lists"])
    refused(capsys, "validate", write(tmp_path, BASE + "seed: &s [1, *s]\n"),
            fragments=["an alias (*name) refers to the list or mapping it is in"])


def test_integers_too_long_for_python(tmp_path, capsys):
    digits = sys.get_int_max_str_digits()
    path = write(tmp_path, BASE + "seed: " + "9" * 5000 + "\n")
    refused(capsys, "validate", path, fragments=[
        f"{path}: line 6, column 7: an integer of 5000 digits is longer than the {digits} Python reads"])
    refused(capsys, "validate", write(tmp_path, BASE), "--set", "seed=" + "9" * 5000,
            fragments=["the value is refused (an integer of 5000 digits"])
    long = write(tmp_path, BASE + "seed: " + "9" * 4000 + "\n")  # read, then out of range
    refused(capsys, "validate", long, fragments=["seed: must be <= 4.29497e+09, got an integer of 4000 digits"])


def test_huge_grids_are_counted_not_expanded(tmp_path, capsys):
    path = write(tmp_path, BASE)
    start = time.perf_counter()
    refused(capsys, "sweep", path, "--grid", "seed=0:4294967296", "--out", tmp_path / "out", fragments=[
        "grid axis 'seed=0:4294967296': the range 0:4294967296:1 has 4294967296 values, more than the "
        f"{grid.MAX_POINTS} points a sweep may have"])
    past_ssize = "9" * 20  # len(range()) overflows
    refused(capsys, "sweep", path, "--grid", f"seed=0:{past_ssize}",
            fragments=[f"the range 0:{past_ssize}:1 has {past_ssize} values"])
    refused(capsys, "sweep", path, "--grid", "seed=0:" + "9" * 5000,
            fragments=["seed: expected an integer, got '0:999"])
    in_file = write(tmp_path, BASE + "sweep:\n  grid:\n    seed: {start: 0, stop: 4294967296}\n", "grid.yaml")
    for name in ("run", "validate", "sweep"):
        refused(capsys, *[a for a in command(name, in_file, tmp_path) if a not in ("--grid", "seed=0,1")],
                fragments=[f"{in_file}: sweep.grid.seed: the range 0:4294967296:1 has 4294967296 values"])
    product = "".join(f"    a{i}: [0, 1]\n" for i in range(32))
    many = write(tmp_path, BASE + "sweep:\n  grid:\n" + product, "many.yaml")
    refused(capsys, "validate", many, fragments=[
        f"{many}: sweep.grid: the grid has 4294967296 points (2 x 2 x", f"more than the {grid.MAX_POINTS}"])
    assert time.perf_counter() - start < 2.0
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["validate", "run"])
def test_a_vertex_too_light_for_mujoco(tmp_path, capsys, name):
    refused(capsys, *command(name, ROD, tmp_path), "--set", "object.mass=1e-12", fragments=[
        f"{ROD}: object.mass: 1e-12 kg over 40 vertices is 2.5e-14 kg a vertex, lighter than the 1e-10 kg "
        "MuJoCo can simulate: use object.mass >= 4e-09 kg or fewer vertices (set by --set object.mass=1e-12)"])
    assert not (tmp_path / "out").exists()


def test_the_lightest_vertex_allowed_builds():
    from deformbench import physics

    cfg = config.load(ROD, ["object.mass=4e-9", "render.enabled=false"])
    physics.MujocoPlant(physics.build(cfg.scene_spec()))


@pytest.mark.parametrize("name", ["validate", "run"])
def test_files_that_are_not_regular_files(tmp_path, capsys, name):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path, problem in [("/dev/zero", "not a regular file"), (fifo, "not a regular file"),
                          (tmp_path, "is a folder, not an experiment file")]:
        start = time.perf_counter()
        refused(capsys, *command(name, path, tmp_path), fragments=[f"{path}: {problem}"])
        assert time.perf_counter() - start < 1.0
    refused(capsys, name, "x" * 5000, fragments=["cannot be read (File name too long)"])
    assert not (tmp_path / "out").exists()


def test_a_file_too_large(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    with open(path, "wb") as f:
        f.truncate(config.loader.MAX_FILE_BYTES + 1)
    refused(capsys, "validate", path, fragments=[f"{path}: 16 MiB is too large for an experiment file"])


# ----------------------------------------------------------------- 3. merge keys

#: An experiment with a phase merged from the one before and noise merged from two mappings.
MERGED = """\
duration: 2.0
dt: 0.01
team:
  shape: {polygon: {sides: 5}}
  initial: {random: {spread: 2.0}}
phases:
  - &fix {until: 1.0, strategy: fix_size, size: 0.5}
  - <<: *fix
    until: 2.0
    size: 0.8
noise:
  <<: [{measurement_std: 0.01}, {actuation_std: 0.02, measurement_std: 0.03}]
  actuation_std: 0.05
"""


def test_merge_keys(tmp_path):
    cfg = config.load(write(tmp_path, MERGED))
    assert [(p.until, p.size) for p in cfg.phases] == [(1.0, 0.5), (2.0, 0.8)]
    assert (cfg.noise.measurement_std, cfg.noise.actuation_std) == (0.01, 0.05)  # the first merge wins


def test_real_duplicates_are_still_refused(tmp_path):
    text = MERGED.replace("    size: 0.8\n", "    size: 0.8\n    size: 0.9\n")
    with pytest.raises(ConfigError, match=r"line 11, column 5: invalid YAML: key 'size' appears twice in "
                                          r"one mapping \(first on line 10\)$"):
        config.load(write(tmp_path, text))
    with pytest.raises(ConfigError, match="expected a mapping or list of mappings for merging"):
        config.load(write(tmp_path, BASE + "noise:\n  <<: 3\n"))


# ----------------------------------------------------------------- 4. accepted but never finishing

def test_a_sheet_too_large_to_build(tmp_path, capsys):
    sets = ["object.kind=sheet", "object.vertices=400", "object.length=20", "object.start=null",
            "team.shape.points=[[0, 0], [1, 0], [1, 1], [0, 1]]"]
    refused(capsys, "validate", ROD, *(a for s in sets for a in ("--set", s)), fragments=[
        f"{ROD}: object.vertices: a sheet of 400 x 400 vertices takes hours to build", "2 s at 80",
        "use at most 80 vertices per side (set by --set object.vertices=400)"])
    config.load(ROD, [*sets[:1], "object.vertices=80", *sets[2:]])  # the largest is accepted


@pytest.mark.parametrize("path, sets, fragments", [
    (EXPERIMENTS / "kinematic_rotate.yaml", ["duration=1e6", "dt=1e-9", "record.every=1e5"],
     ["duration: 1e+06 s in steps of dt = 1e-09 s is 1e+15 steps; at an estimated 7.4 us a step (point "
      "robots, the fastest measured) that is 2.06e+06 hours, more than budget_hours = 3: raise dt, shorten "
      "the run (budget_hours is at most 10000)"]),
    (ROD, ["duration=1e6", "dt=1e-5", "control_dt=1e-2", "record.every=1e5", "render.enabled=false"],
     ["duration: 1e+06 s in steps of dt = 1e-05 s is 1e+11 steps; at an estimated ",
      " a step (a 40-vertex rod: docs/physics.md, the cost model) that is ",
      " hours, more than budget_hours = 3: raise dt, shorten the run, use fewer object.vertices or raise "
      "budget_hours (to "]),
])
def test_too_many_steps(capsys, path, sets, fragments):
    sets += ["phases=[{strategy: standard}]"]
    refused(capsys, "validate", path, *(a for s in sets for a in ("--set", s)), fragments=fragments)


# ----------------------------------------------------------------- 5. the memory guard

@pytest.mark.parametrize("sets, fragment", [
    (["duration=10000"], "record.every: 500001 samples of 4 robots and a 40-vertex rod need 1.9 GiB: raise "
                         "record.every or shorten the run (duration 10000 s; a recording takes at most 1 GiB)"),
    (["duration=10000", "object.vertices=400", "object.length=5", "object.start=null"],
     "500001 samples of 4 robots and a 400-vertex rod need 9.9 GiB"),
])
def test_long_physics_recordings_are_refused(capsys, sets, fragment):
    refused(capsys, "validate", ROD, *(a for s in sets for a in ("--set", s)), fragments=[fragment])


PHYSICS_CASES = {
    "rod, mocap": [],
    "ring, servos, floor": ["object.kind=ring", "object.start=null", "grippers.actuation=position", "floor={}"],
    "rod, floor": ["floor={}"],
    "sheet": ["object.kind=sheet", "object.vertices=9", "object.length=0.4", "object.start=null",
              "team.shape.points=[[0, 0], [1, 0], [1, 1], [0, 1]]"],
}


def allocated(cfg) -> int:
    """Bytes the recording of a run of ``cfg`` allocates (tracemalloc): the recorder's arrays
    and, for physics, the testbed's (with the raw buffers)."""
    from deformbench import testbed
    from deformbench.env.build import environment

    env = environment(cfg, reward=False)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        recorder = Recorder(cfg.samples, cfg.N)
        kept = testbed.recording(env.plant, cfg.team.shape.geometry, recorder) if cfg.simulator == "mujoco" else None
        assert kept is not None or cfg.simulator == "kinematic"
        return tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()


KINEMATIC_50 = (EXPERIMENTS / "paper_fig3_pentagon.yaml",
                ["team.shape.polygon.sides=50", "team.initial={random: {spread: 2}}", "noise.bias=null",
                 "duration=20"])


@pytest.mark.parametrize("sets", PHYSICS_CASES.values(), ids=PHYSICS_CASES)
def test_the_estimate_is_what_a_physics_recording_allocates(sets):
    cfg = config.load(ROD, ["duration=2", "phases=[{strategy: standard}]", "render.enabled=false",
                            "record.every=0.01", *sets])
    real = allocated(cfg)
    assert abs(cfg.record_bytes - real) <= 0.2 * real, (cfg.record_bytes, real)


def test_the_estimate_is_what_a_kinematic_recording_allocates():
    cfg = config.load(*KINEMATIC_50)
    real = allocated(cfg)
    assert abs(cfg.record_bytes - real) <= 0.2 * real, (cfg.record_bytes, real)


@pytest.mark.parametrize("path, sets", [
    pytest.param(ROD, ["duration=10", "phases=[{strategy: standard}]", "render.enabled=false",
                       "record.every=0.002", "control_dt=0.002"], marks=pytest.mark.slow),
    # fast: test_a_recording_of_many_small_blocks_needs_little_beyond_itself (the same in 5 s, 64-row blocks)
    pytest.param(EXPERIMENTS / "kinematic_rotate.yaml", ["duration=100", "dt=0.005", "record.every=0.005",
                                                         "phases=[{strategy: standard}]"], marks=pytest.mark.slow),
], ids=["rod", "kinematic"])
def test_a_long_recording_needs_little_beyond_itself(path, sets):
    """The records are derived after the loop a block of rows at a time (recorder.BLOCK_ROWS), so
    what a run allocates once its recorder exists (derivations, then the summary's metrics) stays
    under the recording itself when the recording spans many blocks: a run peaks under twice its
    recording, whatever its length (measured here: 0.33 of it for the rod, 0.82 for N = 4 kinematic,
    whose metrics take (T, N, N) temporaries; 1.6 for a single block)."""
    cfg = config.load(path, sets)
    assert cfg.samples > 4 * BLOCK_ROWS
    extra = allocated_after_the_recorder(cfg)
    assert extra < cfg.record_bytes, (extra, cfg.record_bytes)


def test_a_recording_of_many_small_blocks_needs_little_beyond_itself(monkeypatch):
    """The kinematic case above in 5 s (1001 samples) with 64-row blocks: as many blocks, a
    twentieth of the steps (measured: 0.82 of the recording)."""
    monkeypatch.setattr(recorder, "BLOCK_ROWS", 64)
    cfg = config.load(EXPERIMENTS / "kinematic_rotate.yaml", ["duration=5", "dt=0.005", "record.every=0.005",
                                                              "phases=[{strategy: standard}]"])
    assert cfg.samples > 4 * recorder.BLOCK_ROWS
    extra = allocated_after_the_recorder(cfg)
    assert extra < cfg.record_bytes, (extra, cfg.record_bytes)


def allocated_after_the_recorder(cfg) -> int:
    """Bytes a run of ``cfg`` allocates at its peak beyond what it held once its recorder existed."""
    mark = {}

    def started():
        mark["at"] = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()

    tracemalloc.start()
    try:
        runner.execute(cfg, started=started)
        return tracemalloc.get_traced_memory()[1] - mark["at"]
    finally:
        tracemalloc.stop()

