"""Sweep grids and backends: expansion, naming, and the same results on every backend."""

from __future__ import annotations

import pytest

from deformbench.config import grid
from deformbench.sweep import backends


def square(x):
    return x * x


def test_axes_parse_lists_ranges_and_yaml_values():
    assert grid.parse_axis("controller.gain=0.5,1,2") == ("controller.gain", [0.5, 1, 2])
    assert grid.parse_axis("seed=0:5") == ("seed", [0, 1, 2, 3, 4])
    assert grid.parse_axis("seed=2:10:4") == ("seed", [2, 6])
    assert grid.parse_axis("phases[0].centroid_velocity=[0.1, 0],[0, 0.1]") == (
        "phases[0].centroid_velocity", [[0.1, 0], [0, 0.1]])
    assert grid.parse_axis("controller.law=deformation,distance") == (
        "controller.law", ["deformation", "distance"])


@pytest.mark.parametrize(
    "expr, message",
    [
        ("gain", "must look like key.path=v1,v2"),
        ("=1,2", "must look like key.path=v1,v2"),
        ("a..b=1", "is not a key path"),
        ("seed=5:2", "needs start < stop"),
        ("gain=1,,2", "empty value"),
        ("gain=1,1", "repeats a value"),
        ("gain=[1,", "not a valid YAML value"),
    ],
)
def test_bad_axes(expr, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[")):
        grid.parse_axis(expr)


def test_expansion_is_a_product_with_stable_names():
    points = grid.expand([("controller.gain", [0.5, 1]), ("seed", [0, 1, 2])])
    assert len(points) == 6
    assert [p.name for p in points[:3]] == ["gain-0.5_seed-0", "gain-0.5_seed-1", "gain-0.5_seed-2"]
    assert points[4].params == {"controller.gain": 1, "seed": 1}
    assert points[4].overrides == ["controller.gain=1", "seed=1"]
    again = grid.expand([("controller.gain", [0.5, 1]), ("seed", [0, 1, 2])])
    assert [p.name for p in again] == [p.name for p in points]


def test_long_names_are_cut_with_a_hash_and_stay_unique():
    long = [[0.1 * i] * 20 for i in range(3)]
    points = grid.expand([("phases[0].centroid_velocity", long)])
    assert all(len(p.name) <= 80 for p in points)
    assert len({p.name for p in points}) == 3


def test_clashing_axes_are_refused():
    with pytest.raises(ValueError, match="given twice"):
        grid.expand([("seed", [0]), ("seed", [1])])
    with pytest.raises(ValueError, match="share the folder name"):
        grid.expand([("label", ["a b", "a_b"])])
    assert grid.expand([("a.gain", [1]), ("b.gain", [2])])[0].name == "a-gain-1_b-gain-2"


@pytest.mark.parametrize("make", [
    lambda: backends.LocalBackend(1),
    # worker processes: the slow step (fast: LocalBackend(1), the same map in the caller)
    pytest.param(lambda: backends.LocalBackend(2), marks=pytest.mark.slow),
    pytest.param(lambda: backends.DaskBackend(None, workers=2), marks=pytest.mark.slow),
])
def test_every_backend_gives_the_same_results(make):
    with make() as backend:
        out = dict(backend.map(square, list(range(7))))
    assert out == {i: i * i for i in range(7)}


def test_backend_choice_errors():
    with pytest.raises(ValueError, match="unknown backend 'ray'"):
        backends.make_backend("ray")
    with pytest.raises(ValueError, match="--address is for the dask backend"):
        backends.make_backend("local", address="tcp://127.0.0.1:8786")
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        backends.LocalBackend(0)
