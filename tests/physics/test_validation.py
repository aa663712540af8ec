"""``deformbench check-physics``: every textbook case within tolerance, and a wrong theory fails.

The cases are deterministic (no random draws), so the command and the module API measure the
same numbers. Before the physics change (ObjectSpec ``contact`` and ``stretch``) is merged
several cases are known to be off (edge stiffness from constraint softness, a resolution-
dependent grasp, no contact): then the all-pass assertions are expected failures; afterwards
they must hold.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from deformbench import cli
from deformbench.physics import validation


def expect_all_within(results) -> None:
    off = [r for r in results if not r.ok]
    assert not off, "\n" + validation.format_table(off)


@pytest.mark.slow
def test_the_command_and_the_api_pass_every_case_with_the_same_numbers(tmp_path, capsys):
    out = tmp_path / "physics.json"
    status = cli.main(["check-physics", "--json", str(out)])
    table = capsys.readouterr().out.splitlines()
    doc = json.loads(out.read_text())
    assert list(doc["cases"]) == list(validation.CASES)
    for case in doc["cases"].values():
        assert case["formula"] and case["why"] and case["tolerance"] > 0
    assert table[0] == "| case | measured | theory | measured/theory | tolerance | ok | MuJoCo warnings |"
    assert len(table) == 3 + len(doc["results"])  # header, rule, rows, the count line
    assert doc["ok"] is (status == 0) and status in (0, 1)

    off = [row for row in doc["results"] if not (math.isfinite(row["measured"]) and row["ok"])]
    assert not off and status == 0, "\n" + "\n".join(line for line in table if "| no |" in line)

    # the API gives the same numbers (on the cheaper cases: the command ran them all)
    subset = ["balance", "cantilever", "guided_beam", "ring_path_force"]
    api = validation.run(subset)
    rows = [row for row in doc["results"] if row["case"] in subset]
    assert [(r.case, r.label) for r in api] == [(row["case"], row["label"]) for row in rows]
    for r, row in zip(api, rows):
        assert r.measured == row["measured"] and r.ok is row["ok"], r
    expect_all_within(api)


@pytest.mark.slow  # check-physics rows, as the tests below
def test_a_tolerance_nothing_meets_exits_1(monkeypatch, capsys):
    assert cli.main(["check-physics", "--case", "balance"]) == 0
    strict = dataclasses.replace(validation.CASES["balance"], tolerance=1e-15)
    monkeypatch.setitem(validation.CASES, "balance", strict)
    assert cli.main(["check-physics", "--case", "balance"]) == 1
    assert capsys.readouterr().out.splitlines()[-1].endswith("within tolerance; off: balance")


@pytest.mark.slow  # check-physics rows; fast: test_bad_input_is_one_line_and_exits_2
def test_a_tolerance_nothing_meets_is_named_in_the_count_line(monkeypatch, capsys):
    strict = dataclasses.replace(validation.CASES["bending_moment"], tolerance=1e-15)
    monkeypatch.setitem(validation.CASES, "bending_moment", strict)
    assert cli.main(["check-physics", "--case", "bending_moment"]) == 1
    rows = len(validation.BEND_VERTICES)
    assert capsys.readouterr().out.splitlines()[-1] == f"0 of {rows} within tolerance; off: bending_moment"


@pytest.mark.slow  # check-physics rows
def test_a_wrong_second_moment_in_the_theory_exits_1(monkeypatch, tmp_path):
    out = tmp_path / "bent.json"
    monkeypatch.setattr(validation, "second_moment", lambda r: math.pi * r**4 / 2)  # 2 I
    assert cli.main(["check-physics", "--case", "bending_moment", "--json", str(out)]) == 1
    ratios = [r["ratio"] for r in json.loads(out.read_text())["results"]]
    assert len(ratios) == len(validation.BEND_VERTICES)
    assert all(0.4 < q < 0.55 for q in ratios), ratios  # the measured E I kappa is half of it


def test_bad_input_is_one_line_and_exits_2(tmp_path, capsys):
    assert cli.main(["check-physics", "--case", "balance", "--case", "cantilevr"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown physics check 'cantilevr'" in err
    assert "valid names: " + ", ".join(validation.CASES) in err
    assert cli.main(["check-physics", "--json", str(tmp_path / "no" / "such.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "its folder does not exist" in err
