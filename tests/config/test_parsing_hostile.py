"""Parsing: YAML quoting in grid values, and each error naming the flag the user typed."""

from __future__ import annotations

import pytest

from deformbench.config import grid
from tests.support import EXPERIMENTS, refused

COMPARE = EXPERIMENTS / "compare_kinematic.yaml"


@pytest.mark.parametrize("expr, values", [
    ('description="a, b",c', ["a, b", "c"]),
    ("description='a, b',c", ["a, b", "c"]),
    ("description='it''s, here',y", ["it's, here", "y"]),
    ('description="say \\", then",z', ['say ", then', "z"]),
    ('x=[1, "a,b"],{k: "v, w"}', [[1, "a,b"], {"k": "v, w"}]),
])
def test_a_yaml_quoted_comma_does_not_split_a_grid_value(expr, values):
    assert grid.parse_axis(expr)[1] == values


def test_a_quote_inside_a_plain_value_is_a_character_not_an_opening():
    assert grid.parse_axis("description=it's,b")[1] == ["it's", "b"]


def test_with_keeps_a_quoted_comma_in_one_value_of_the_planned_comparison(tmp_path):
    from deformbench import compare

    plan = compare.plan(COMPARE, ["deformation"], [0], variants=[grid.parse_axis('description="a, b",c')])
    assert sorted({p.params["description"] for p in plan.points}) == ["a, b", "c"]


def test_a_repeated_with_is_blamed_on_with_not_on_laws(capsys, tmp_path):
    err = refused(capsys, "compare", COMPARE, "--seeds", "1", "--with", "safety=null",
                     "--with", "safety={min_distance: 0.1}", "--out", tmp_path / "out")
    assert "--with safety: given twice: merge its values into one --with safety=V1,V2" in err
    assert "--laws" not in err and "--grid" not in err
    assert not (tmp_path / "out").exists()


def test_a_repeated_grid_axis_is_blamed_on_grid(capsys, tmp_path):
    err = refused(capsys, "sweep", COMPARE, "--grid", "seed=0,1", "--grid", "seed=2,3",
                     "--out", tmp_path / "out")
    assert "--grid seed: given twice: merge its values into one --grid seed=V1,V2" in err


def test_a_malformed_grid_axis_names_grid(capsys, tmp_path):
    err = refused(capsys, "sweep", COMPARE, "--grid", "seed", "--out", tmp_path / "out")
    assert err.startswith("deformbench: error: --grid: grid axis 'seed' must look like key.path=v1,v2")


def test_a_malformed_with_names_with(capsys, tmp_path):
    err = refused(capsys, "compare", COMPARE, "--with", 'description="a', "--out", tmp_path / "out")
    assert err.startswith("deformbench: error: --with: grid axis")
