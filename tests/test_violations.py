"""The violation counters of every run (summary.json's ``violations``, docs/world.md): equal to a
brute-force recount from the recorded arrays, zero obstacle counts without a world, the CLI line
only when a counter is non-zero, and the counters as columns of `deformbench compare`."""

from __future__ import annotations

import copy
import csv
import json

import numpy as np
import pytest

from deformbench import cli, compare, config, runner
from deformbench.sweep.stats import mean_ci
from tests.support import shortened, team_file, write

BASE = {"name": "v", "duration": 0.6, "dt": 0.01, "simulator": "kinematic",
        "team": {"shape": {"polygon": {"sides": 5}}, "initial": {"random": {"spread": 2.0}}},
        "noise": {"actuation_std": 0.2}, "record": {"every": 0.02}}


def _random_world(rng) -> dict:
    """Two circles (one static, one moving), a turned box on waypoints, and bounds, near the team."""
    return {"obstacles": [
        {"shape": "circle", "center": rng.uniform(-0.8, 0.8, 2).tolist(), "radius": float(rng.uniform(0.2, 0.6))},
        {"shape": "circle", "center": rng.uniform(-0.8, 0.8, 2).tolist(), "radius": float(rng.uniform(0.1, 0.4)),
         "velocity": rng.uniform(-1, 1, 2).tolist()},
        {"shape": "box", "size": rng.uniform(0.2, 0.8, 2).tolist(), "angle_deg": float(rng.uniform(-90, 90)),
         "waypoints": [{"t": 0.0, "at": rng.uniform(-1, 1, 2).tolist()},
                       {"t": 0.3, "at": rng.uniform(-1, 1, 2).tolist()}]}],
        "bounds": {"min": [-0.9, -0.9], "max": [0.9, 0.9]}}


def _centre(obstacle: dict, t: float) -> np.ndarray:
    """An obstacle's centre at time t, from its YAML keys."""
    if "waypoints" in obstacle:
        (t0, a), (t1, b) = ((w["t"], np.array(w["at"])) for w in obstacle["waypoints"])
        return a + (b - a) * min(max((t - t0) / (t1 - t0), 0.0), 1.0)
    return np.array(obstacle["center"]) + t * np.array(obstacle.get("velocity", [0.0, 0.0]))


def _inside_by(obstacle: dict, p: np.ndarray, t: float, margin: float) -> bool:
    """Whether p is closer than ``margin`` to the obstacle (or inside it), by closed forms."""
    rel = p[:2] - _centre(obstacle, t)
    if obstacle["shape"] == "circle":
        return float(np.hypot(*rel)) - obstacle["radius"] < margin
    a = np.radians(obstacle["angle_deg"])
    local = np.array([np.cos(a) * rel[0] + np.sin(a) * rel[1], -np.sin(a) * rel[0] + np.cos(a) * rel[1]])
    e = np.abs(local) - 0.5 * np.array(obstacle["size"])
    return float(np.hypot(*np.maximum(e, 0.0)) + min(max(e), 0.0)) < margin


def _recount(data: dict, raw: dict) -> dict[str, int]:
    """The counters, sample by sample, robot by robot, from the recorded t and q."""
    r, w = raw["team"].get("radius", 0.0), raw.get("world", {"obstacles": []})
    out = dict.fromkeys(("robot_collisions", "robot_obstacle", "object_obstacle", "boundary_exits", "at_limit"), 0)
    for t, q in zip(data["t"], data["q"]):
        pairs = [np.linalg.norm(q[i] - q[j]) for i in range(len(q)) for j in range(i + 1, len(q))]
        out["robot_collisions"] += any(d < 2 * r or d == 0 for d in pairs)
        out["robot_obstacle"] += any(_inside_by(o, p, t, r) for o in w["obstacles"] for p in q)
        if "bounds" in w:
            lo, hi = w["bounds"]["min"], w["bounds"]["max"]
            out["boundary_exits"] += any(not (lo[0] <= p[0] <= hi[0] and lo[1] <= p[1] <= hi[1]) for p in q)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_counters_equal_a_brute_force_recount_of_the_recorded_arrays(seed):
    rng = np.random.default_rng(seed)
    raw = copy.deepcopy(BASE) | {"seed": seed, "world": _random_world(rng)}
    raw["team"]["radius"] = [0.0, 0.1, 0.3][seed % 3]
    result = runner.execute(config.validate(raw))
    counts = result.summary["violations"]
    assert counts == _recount(result.data, raw)
    assert counts["robot_obstacle"] > 0  # the obstacles sit in the team's way
    assert all(type(n) is int for n in counts.values())


def test_a_run_without_a_world_counts_no_obstacle_or_boundary_violation():
    result = runner.execute(config.validate(copy.deepcopy(BASE)))
    assert result.summary["violations"] == {"robot_collisions": 0, "robot_obstacle": 0, "object_obstacle": 0,
                                            "boundary_exits": 0, "at_limit": 0}


def test_at_limit_counts_the_samples_of_the_recorded_flag():
    raw = copy.deepcopy(BASE)
    raw["team"]["dynamics"] = {"model": "unicycle", "offset": 0.05, "max_turn_rate": 1.0}
    result = runner.execute(config.validate(raw))
    assert result.summary["violations"]["at_limit"] == int(np.count_nonzero(result.data["at_limit"])) > 0


def _run_text(tmp_path, capsys, world: str) -> tuple[str, dict]:
    path = write(tmp_path, team_file(duration=0.5, record=0.05) + world)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figure", "--force"]) == 0
    return capsys.readouterr().out, json.loads((tmp_path / "run" / "summary.json").read_text())


def test_the_cli_prints_the_violations_line_only_when_a_counter_is_non_zero(tmp_path, capsys):
    quiet, summary = _run_text(tmp_path, capsys, "")
    assert "  violations:" not in quiet and not any(summary["violations"].values())
    loud, summary = _run_text(tmp_path, capsys, "world: {bounds: {min: [-0.1, -0.1], max: [0.1, 0.1]}}\n")
    exits = summary["violations"]["boundary_exits"]
    assert exits == summary["samples"] == 11  # five robots never all fit in 0.2 m x 0.2 m
    assert f"  violations: boundary_exits {exits} (samples of 11; docs/world.md)\n" in loud


def test_compare_has_the_counters_as_columns(tmp_path, capsys, monkeypatch):
    # compare.png and snapshots.png, most of this test's time, are tests/test_compare.py's
    monkeypatch.setattr(compare, "figure", lambda report: b"")
    monkeypatch.setattr(compare, "snapshots", lambda report: None)
    path = write(tmp_path, team_file(duration=0.5, record=0.05) +
                 "world: {obstacles: [{shape: circle, center: [0, 0], radius: 0.4}]}\n")
    out = tmp_path / "cmp"
    assert cli.main(["compare", str(path), "--laws", "deformation", "--seeds", "2", "--workers", "1",
                     "--out", str(out)]) == 0
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        counts = json.loads((out / "runs" / row["point"] / "summary.json").read_text())["violations"]
        assert {k: row[k] for k in counts} == {k: str(n) for k, n in counts.items()}
    hits = mean_ci(int(row["robot_obstacle"]) for row in rows)
    assert hits.mean > 0  # the circle sits in the middle of the team
    table = (out / "table.md").read_text()
    assert f"| `robot_obstacle` | lower | {hits.format()} |" in table
    assert "| `boundary_exits` | lower | 0 ± 0 |" in table


def test_the_shipped_obstacle_pentagon_runs_robot_1_through_a_circle():
    cfg = shortened("obstacle_pentagon", 0.2)  # 6 s of the 30: robot 1 enters the circle at about 4.7 s
    result = runner.execute(cfg)
    counts = result.summary["violations"]
    raw = {"team": {"radius": cfg.team.radius}, "world": cfg.world.model_dump(mode="json", exclude_none=True)}
    assert counts == _recount(result.data, raw)
    assert counts["robot_obstacle"] > 0 and counts["boundary_exits"] == counts["robot_collisions"] == 0
    inside = cfg.world_geometry.obstacles[0].signed_distance(result.data["q"][:, 1:2], result.data["t"])
    assert np.count_nonzero(inside[:, 0] < cfg.team.radius) == counts["robot_obstacle"]  # robot 1, circle 0 only


def test_object_obstacle_counts_the_samples_with_an_msm_particle_inside_an_obstacle():
    cfg = shortened("msm_sheet", 0.1, ["world={obstacles: [{shape: circle, center: [0.0, 0.0], radius: 0.05}]}"])
    result = runner.execute(cfg)
    obj = result.data["object"]  # (T, V, 3): the sheet's particles, z = 0
    inside = [any(np.hypot(*v[:2]) - 0.05 < 0 for v in vertices) for vertices in obj]
    counts = result.summary["violations"]
    assert counts["object_obstacle"] == sum(inside) == len(obj)  # the sheet's middle stays over the circle
    assert counts["robot_obstacle"] == 0  # the robots hold its corners, 0.28 m or more from the centre
