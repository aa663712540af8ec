"""The documentation: its links resolve, and its generated parts (deformbench.docs) are current,
regenerate to themselves, and a stale one is found and rewritten."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from deformbench import catalog, docs
from deformbench.bench.report import Row, to_json

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def copy_tree(tmp_path: Path) -> Path:
    """README.md and docs/ copied under tmp_path, the root the generator rewrites."""
    shutil.copy(REPO / "README.md", tmp_path / "README.md")
    shutil.copytree(REPO / "docs", tmp_path / "docs")
    return tmp_path


def block(text: str, name: str) -> str:
    """The text between <!-- name:begin --> and <!-- name:end -->."""
    return text.split(f"<!-- {name}:begin -->")[1].split(f"<!-- {name}:end -->")[0]


def test_every_relative_link_in_readme_and_docs_points_at_an_existing_file():
    broken = []
    for page in PAGES:
        for target in LINK.findall(page.read_text()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            if not (page.parent / target.split("#")[0]).exists():
                broken.append(f"{page.relative_to(REPO)}: {target}")
    assert broken == []


def test_the_readme_is_at_most_300_lines():
    assert len((REPO / "README.md").read_text().splitlines()) <= 300


def test_the_committed_generated_docs_are_current():
    assert [p.relative_to(REPO).as_posix() for p in docs.stale(REPO)] == []


@pytest.mark.slow  # every generated page twice; fast: test_the_committed_generated_docs_are_current
def test_regenerating_is_idempotent(tmp_path):
    root = copy_tree(tmp_path)
    docs.regenerate(root)
    before = {p: p.read_text() for p in docs.marked(root)}
    assert docs.regenerate(root) == []
    assert {p: p.read_text() for p in docs.marked(root)} == before


@pytest.mark.slow  # every generated page; fast: test_a_stale_schema_reference_is_found
def test_a_stale_block_is_found_and_rewritten(tmp_path):
    root = copy_tree(tmp_path)
    readme = root / "README.md"
    current = readme.read_text()
    readme.write_text(current.replace(block(current, "experiments"), "\n| `gone` | an old list |\n"))

    assert docs.stale(root) == [readme]
    assert docs.regenerate(root) == [readme]
    assert readme.read_text() == current
    assert docs.stale(root) == []


def test_a_stale_schema_reference_is_found(tmp_path):
    root = copy_tree(tmp_path)
    (root / "docs" / "schema.md").write_text("# Experiment file reference\n")
    assert docs.stale(root) == [root / "docs" / "schema.md"]


def test_the_experiments_block_lists_every_shipped_experiment_with_its_description():
    text = block((REPO / "README.md").read_text(), "experiments")
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert [row.split("`")[1] for row in rows] == list(catalog.shipped())
    assert ("| `paper_fig3_pentagon` | kinematic | 5 | 30 s | Fig. 3: five robots, regular pentagon, "
            "S1 to size 1 m under noise and a velocity bias |") in rows


def test_the_check_physics_count_is_the_committed_json_rows():
    rows = len(json.loads((REPO / "docs" / "check-physics.json").read_text())["results"])
    text = "in <!-- check-physics-count:begin -->52<!-- check-physics-count:end --> rows"
    assert docs.fill(text, REPO) == (f"in <!-- check-physics-count:begin -->{rows}"
                                     "<!-- check-physics-count:end --> rows")


def test_the_check_physics_block_renders_every_committed_row():
    doc = json.loads((REPO / "docs" / "check-physics.json").read_text())
    text = docs.fill("<!-- check-physics:begin -->\n<!-- check-physics:end -->", REPO)
    assert text.count("\n| ") == len(doc["results"]) + 1  # the header and one row per result
    assert f"measured by deformbench {doc['version']}" in text


def test_an_unknown_block_is_an_error_naming_the_file_and_the_known_blocks():
    with pytest.raises(ValueError) as err:
        docs.fill("<!-- nope:begin -->\n<!-- nope:end -->", REPO, "docs/x.md")
    assert str(err.value) == ("docs/x.md: unknown generated block <!-- nope:begin -->; known: "
                              "experiments, check-physics, check-physics-count, bench, bench-summary, "
                              "timeseries")


def test_a_table_between_markers_on_one_line_is_an_error():
    with pytest.raises(ValueError) as err:
        docs.fill("<!-- experiments:begin --><!-- experiments:end -->", REPO, "README.md")
    assert str(err.value) == "README.md: block experiments is a table: put its markers on lines of their own"


def test_the_timeseries_block_is_left_to_its_module():
    text = "<!-- timeseries:begin -->\nkept\n<!-- timeseries:end -->"
    assert docs.fill(text, REPO) == text


def test_the_bench_table_names_the_machine_versions_and_commit_of_its_json(tmp_path):
    root = copy_tree(tmp_path)
    meta = {"quick": False, "repeat": 5, "budget": 0.0,
            "machine": {"cpu": "Some CPU", "cores": 2, "os": "Linux 6", "load_start": 0.25, "load_end": 0.5},
            "versions": {"deformbench": "9", "mujoco": "4", "numpy": "2", "python": "3.11"},
            "commit": {"sha": "0123456789abcdef" * 2 + "01234567", "dirty": False}}
    (root / "docs" / "bench.json").write_text(to_json([Row("1 s", "c", "us/step", ((2.0, 1.0),))], meta))
    assert docs.BLOCKS["bench"](root).splitlines()[0] == (
        "`deformbench bench` (at least 5 rounds a row, budget 0 s), deformbench 9, mujoco 4, numpy 2, python 3.11, "
        "commit 0123456789ab, on: Some CPU, 2 cores, Linux 6, load average 0.25 at the start and 0.5 at the end "
        "(`make docs-bench` remeasures; this table renders docs/bench.json):")
    (root / "docs" / "bench.json").write_text(to_json([], meta | {"commit": None}))
    assert ", not a git checkout, on: Some CPU" in docs.BLOCKS["bench"](root)
    timed = meta | {"machine": meta["machine"] | {"yardstick_start": 0.21, "yardstick_end": 0.3}}
    (root / "docs" / "bench.json").write_text(to_json([], timed))
    assert ("load average 0.25 at the start and 0.5 at the end, yardstick (a fixed pure-Python loop, "
            "`bench.machine.yardstick`) 0.21 s at the start and 0.3 s at the end (`make docs-bench`"
            in docs.BLOCKS["bench"](root))


def test_a_missing_committed_json_names_the_make_target_that_writes_it(tmp_path):
    root = copy_tree(tmp_path)
    (root / "docs" / "bench.json").unlink()
    with pytest.raises(ValueError) as err:
        docs.render(root)
    assert str(err.value) == "docs/bench.json is missing: write it with `make docs-bench`"


def test_a_bench_json_of_an_older_version_names_the_make_target_that_rewrites_it(tmp_path):
    root = copy_tree(tmp_path)
    (root / "docs" / "bench.json").write_text(json.dumps({"version": "0", "quick": True, "cpus": 2, "rows": []}))
    with pytest.raises(ValueError) as err:
        docs.render(root)
    assert str(err.value) == ("docs/bench.json has no repeat, budget, machine, versions, commit (an older deformbench "
                              "bench wrote it): rewrite it with `make docs-bench`")
