"""The safety filter never fails silently: every call ends in one documented status, non-finite
input and solver failures stop the robots, coincident robots separate, runs record and report
the statuses, and configs no bound can satisfy are refused in one line."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import clarabel
import numpy as np
import pytest

from deformbench import catalog, cli, config, runner
from deformbench.config import ConfigError
from deformbench.control import safety
from deformbench.control.safety import STATUS_CODES, SafetyFilter, SafetyStatus
from tests.support import write

T = 0.01  # the control period of every filter here, s


def pair_distances(q: np.ndarray) -> np.ndarray:
    """(P,) the distances of every pair of q, (N, d)."""
    i, j = np.triu_indices(len(q), 1)
    return np.linalg.norm(q[i] - q[j], axis=1)


def team(points: list, safety_section: str, duration: float = 0.2, record: float = 0.01,
         law: str = "deformation") -> str:
    """A kinematic experiment of len(points) robots from ``points`` (a polygon desired shape)."""
    return (f"duration: {duration}\ndt: 0.01\nrecord: {{every: {record}}}\nteam:\n"
            f"  shape: {{polygon: {{sides: {len(points)}, radius: 1.0}}}}\n  initial: {{points: {points}}}\n"
            f"controller: {{law: {law}, gain: 2.0}}\nsafety: {safety_section}\n")


# ---------------------------------------------------------------- statuses of one call
def test_the_status_codes_are_0_ok_1_active_2_relaxed_3_fallback():
    assert {s.value: s.code for s in SafetyStatus} == {"ok": 0, "active": 1, "relaxed": 2, "fallback": 3}
    assert list(STATUS_CODES) == [SafetyStatus.OK, SafetyStatus.ACTIVE, SafetyStatus.RELAXED, SafetyStatus.FALLBACK]
    assert SafetyStatus.RELAXED == "relaxed"  # a str, written as its value


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_positions_return_a_stop_with_status_fallback(bad):
    f = SafetyFilter(3, 2, period=T, min_distance=0.1, max_speed=1.0)
    q = np.array([[0.0, 0.0], [1.0, 0.0], [bad, 1.0]])
    u_nom = np.array([[0.3, 0.4], [0.0, 0.0], [0.0, -0.5]])
    u = f(q, u_nom)
    np.testing.assert_array_equal(u, np.zeros((3, 2)))
    assert f.last == safety.Intervention(change=0.5, slack=math.inf, status=SafetyStatus.FALLBACK)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_returns_a_stop_with_status_fallback(bad):
    """An overflowed law: the stop, never the NaN; every bound holds under it (slack 0)."""
    f = SafetyFilter(2, 3, period=T, min_distance=0.1, max_distance=2.0)
    q = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    u_nom = np.array([[0.1, 0.0, 0.0], [bad, 0.0, 0.0]])
    u = f(q, u_nom)
    np.testing.assert_array_equal(u, np.zeros((2, 3)))
    assert f.last == safety.Intervention(change=math.inf, slack=0.0, status=SafetyStatus.FALLBACK)


@pytest.fixture
def failing_solver(monkeypatch):
    """Clarabel replaced by a solver that returns NaN with a numerical-error status."""
    class Failing:
        def __init__(self, P, c, A, b, cones, settings):
            self.size = len(c)

        def solve(self):
            return SimpleNamespace(x=[math.nan] * self.size, status=clarabel.SolverStatus.NumericalError)

    monkeypatch.setattr(clarabel, "DefaultSolver", Failing)


def test_a_solver_failure_inside_the_bounds_returns_a_stop_with_status_fallback(failing_solver):
    """Two robots 0.3 m apart closing at 20 m/s under a 0.2 m minimum (the program is needed)."""
    f = SafetyFilter(2, 2, period=T, min_distance=0.2)
    u = f(np.array([[0.0, 0.0], [0.3, 0.0]]), np.array([[10.0, 0.0], [-10.0, 0.0]]))
    np.testing.assert_array_equal(u, np.zeros((2, 2)))
    assert f.last == safety.Intervention(change=10.0, slack=0.0, status=SafetyStatus.FALLBACK)


def test_a_solver_failure_outside_the_bounds_returns_a_stop_with_infinite_slack(failing_solver):
    f = SafetyFilter(2, 2, period=T, min_distance=0.2)
    u = f(np.array([[0.0, 0.0], [0.1, 0.0]]), np.array([[0.0, 2.0], [0.0, 2.0]]))
    np.testing.assert_array_equal(u, np.zeros((2, 2)))
    assert f.last == safety.Intervention(change=2.0, slack=math.inf, status=SafetyStatus.FALLBACK)


def test_a_command_within_every_bound_passes_unchanged_with_status_ok():
    f = SafetyFilter(2, 2, period=T, min_distance=0.2, max_distance=2.0, max_speed=1.0)
    u_nom = np.array([[0.5, 0.0], [-0.5, 0.0]])
    assert f(np.array([[0.0, 0.0], [1.0, 0.0]]), u_nom) is u_nom
    assert f.last == safety.Intervention(0.0, 0.0, SafetyStatus.OK)


def test_a_command_that_would_cross_a_bound_is_changed_with_status_active():
    """Head-on at 20 m/s, 0.3 m apart, 0.2 m minimum: changed, and the pair stays outside the
    minimum over the period (at its end: the barrier lets it close half its margin at most)."""
    f = SafetyFilter(2, 2, period=T, min_distance=0.2)
    q, u_nom = np.array([[0.0, 0.0], [0.3, 0.0]]), np.array([[10.0, 0.0], [-10.0, 0.0]])
    u = f(q, u_nom)
    assert f.last.status == SafetyStatus.ACTIVE and f.last.slack == 0.0
    assert f.last.change == pytest.approx(np.max(np.linalg.norm(u - u_nom, axis=1)))
    assert f.last.change == pytest.approx(10.0 - 2.5 / 1.2, rel=1e-7)  # 2 q_ij . u_ij = -(rate / T) h_ij
    h_end = pair_distances(q + T * u)[0] ** 2 - 0.2**2
    assert h_end >= 0.5 * (0.3**2 - 0.2**2) * (1 - 1e-9)


def test_a_state_outside_a_bound_is_relaxed_and_moves_back_at_the_speed_limit():
    """0.1 m apart under a 0.2 m minimum, both told to go up at 0.4 m/s with a 0.5 m/s limit: no
    command restores the bound within a period, so the least violation (slack > 0) moves both
    apart along their line at the full limit."""
    f = SafetyFilter(2, 2, period=T, min_distance=0.2, max_speed=0.5)
    u = f(np.array([[0.0, 0.0], [0.1, 0.0]]), np.array([[0.0, 0.4], [0.0, 0.4]]))
    assert f.last.status == SafetyStatus.RELAXED and f.last.slack > 0.0
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), [0.5, 0.5], rtol=1e-9)
    assert u[0, 0] < 0.0 < u[1, 0]  # apart along the line between them


def test_a_separating_command_outside_a_bound_passes_unchanged_but_says_relaxed():
    f = SafetyFilter(2, 2, period=T, min_distance=0.2)
    u_nom = np.array([[-5.0, 0.0], [5.0, 0.0]])
    assert f(np.array([[0.0, 0.0], [0.1, 0.0]]), u_nom) is u_nom
    assert f.last == safety.Intervention(0.0, 0.0, SafetyStatus.RELAXED)


def test_a_pair_beyond_its_maximum_is_relaxed():
    f = SafetyFilter(2, 2, period=T, max_distance=1.0, max_speed=1.0)
    u = f(np.array([[0.0, 0.0], [1.5, 0.0]]), np.zeros((2, 2)))
    assert f.last.status == SafetyStatus.RELAXED and f.last.slack > 0.0
    np.testing.assert_allclose(u, [[1.0, 0.0], [-1.0, 0.0]], atol=1e-7)  # together, at the limit


# ---------------------------------------------------------------- coincident robots
@pytest.mark.parametrize("max_speed", [None, 0.5])
@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("dim", [2, 3])
def test_coincident_robots_separate_and_say_relaxed_until_they_do(dim, n, max_speed):
    """n robots at one point under a common command, 0.1 m minimum: apart to the minimum within
    40 periods, every status relaxed exactly while some pair is inside it, never a NaN."""
    f = SafetyFilter(n, dim, period=T, min_distance=0.1, max_speed=max_speed)
    q = np.full((n, dim), 0.3)
    u_nom = np.zeros((n, dim))
    u_nom[:, 0] = 0.2
    statuses = []
    for _ in range(40):
        u = f(q, u_nom)
        assert np.all(np.isfinite(u))
        statuses.append(f.last.status)
        if pair_distances(q).min() >= 0.1:
            break
        q = q + T * u
    assert pair_distances(q).min() >= 0.1
    assert statuses[:-1] == [SafetyStatus.RELAXED] * (len(statuses) - 1)
    assert statuses[-1] in (SafetyStatus.OK, SafetyStatus.ACTIVE)


def test_numerically_coincident_robots_separate_along_the_pairs_fixed_direction():
    """1e-12 m apart: the same command as exactly coincident robots, the same for every call."""
    f = SafetyFilter(2, 2, period=T, min_distance=0.1, max_speed=0.5)
    u_nom = np.zeros((2, 2))
    exact = f(np.zeros((2, 2)), u_nom)
    near = f(np.array([[0.0, 0.0], [1e-12, 0.0]]), u_nom)
    np.testing.assert_allclose(near, exact, atol=1e-9)
    np.testing.assert_array_equal(f(np.zeros((2, 2)), u_nom), exact)
    np.testing.assert_allclose(exact, [[0.5, 0.0], [-0.5, 0.0]], atol=1e-7)  # e_01 = p_0 - p_1 = +x


# ---------------------------------------------------------------- what a run records
@pytest.fixture
def filter_calls(monkeypatch):
    """Every status the safety filter returned, in call order."""
    seen: list[SafetyStatus] = []
    call = SafetyFilter.__call__

    def logged(self, q, u_nom, **when):
        u = call(self, q, u_nom, **when)
        seen.append(self.last.status)
        return u

    monkeypatch.setattr(SafetyFilter, "__call__", logged)
    return seen


def test_summary_counts_and_samples_hold_every_control_periods_status(tmp_path, filter_calls):
    """Two coincident robots and two apart, sampled every 5 control periods: the counts are the
    per-period statuses, and each sample holds the most severe since the previous sample."""
    text = team([[0.0, 0.0], [0.0, 0.0], [1.5, 0.0], [1.5, 1.5]],
                "{min_distance: 0.2, max_distance: 3.0, max_speed: 1.0}", duration=0.5, record=0.05)
    result = runner.execute(config.load(write(tmp_path, text)))
    codes = np.array([s.code for s in filter_calls])
    assert len(codes) == 51 and set(codes) >= {1, 2}
    s = result.summary
    assert s["safety_status_counts"] == {status.value: int(np.sum(codes == status.code)) for status in SafetyStatus}
    expected = [codes[0]] + [codes[5 * k - 4: 5 * k + 1].max() for k in range(1, 11)]
    assert result.data["safety_status"].dtype == np.int8
    np.testing.assert_array_equal(result.data["safety_status"], expected)
    d = result.data["distance"][:, *np.triu_indices(4, 1)]
    assert s["safety_min_pair_distance"] == float(d.min()) == 0.0
    assert s["safety_max_stretch"] == pytest.approx(float(d.max()) / 3.0, rel=1e-15)


def test_without_a_maximum_the_largest_stretch_is_null(tmp_path):
    result = runner.execute(config.load(write(tmp_path, team([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]],
                                                              "{min_distance: 0.1}"))))
    assert result.summary["safety_max_stretch"] is None
    assert result.summary["safety_status_counts"]["fallback"] == 0


def test_a_run_without_a_safety_section_has_no_safety_keys(tmp_path):
    """No recorded safety key, none of the status summary's keys, the older metrics null."""
    text = team([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]], "null")
    result = runner.execute(config.load(write(tmp_path, text)))
    assert not [k for k in result.data if k.startswith("safety")]
    assert {k: v for k, v in result.summary.items() if k.startswith("safety")} == {
        "safety_share": None, "safety_peak_change": None, "safety_infeasible": None}


# ---------------------------------------------------------------- the CLI line
def run_cli(tmp_path, capsys, text: str) -> tuple[list[str], dict]:
    out = tmp_path / "run"
    assert cli.main(["run", str(write(tmp_path, text)), "--out", str(out), "--no-figure"]) == 0
    return capsys.readouterr().out.splitlines(), json.loads((out / "summary.json").read_text())


def test_run_prints_a_safety_line_when_a_command_was_relaxed(tmp_path, capsys):
    lines, s = run_cli(tmp_path, capsys, team([[0.0, 0.0], [0.0, 0.0], [1.5, 0.0]],
                                              "{min_distance: 0.2, max_distance: 3.0, max_speed: 1.0}"))
    relaxed = s["safety_status_counts"]["relaxed"]
    assert relaxed > 0 and s["safety_status_counts"]["fallback"] == 0
    assert (f"  safety:     {relaxed} relaxed, 0 fallback of 21 filtered commands; closest pair 0 m "
            f"(min_distance 0.2 m); largest stretch {s['safety_max_stretch']:.3g} x max_distance") in lines


def test_run_prints_no_safety_line_when_nothing_was_relaxed(tmp_path, capsys):
    lines, s = run_cli(tmp_path, capsys, team([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]], "{min_distance: 0.1}"))
    assert s["safety_status_counts"]["relaxed"] == s["safety_status_counts"]["fallback"] == 0
    assert not [line for line in lines if line.startswith("  safety:")]


# ---------------------------------------------------------------- refused at load
def load_error(tmp_path, text: str, sets=()) -> str:
    with pytest.raises(ConfigError) as info:
        config.load(write(tmp_path, text), list(sets))
    message = str(info.value)
    assert "\n" not in message
    return message.split(": ", 1)[1]  # without the file name


SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]


@pytest.mark.parametrize("written", [".inf", "-.inf", ".nan"])
def test_a_non_finite_max_distance_is_refused_in_one_line(tmp_path, written):
    shown = {".inf": "inf", "-.inf": "-inf", ".nan": "nan"}[written]
    assert load_error(tmp_path, team(SQUARE, f"{{max_distance: {written}}}")) == (
        f"safety.max_distance: {shown} is not a distance: give a number of metres or 'object', or leave "
        "max_distance out (null) for no maximum")


def test_a_non_finite_max_distance_set_on_the_command_line_is_refused_in_one_line(tmp_path):
    assert load_error(tmp_path, team(SQUARE, "{min_distance: 0.1}"), ["safety.max_distance=.inf"]) == (
        "safety.max_distance: inf is not a distance: give a number of metres or 'object', or leave "
        "max_distance out (null) for no maximum (set by --set safety.max_distance=.inf)")


def test_a_max_distance_out_of_range_names_the_range_without_pydantic_tags(tmp_path):
    assert load_error(tmp_path, team(SQUARE, "{max_distance: 1.0e+9}")) == (
        "safety.max_distance: must be <= 10000, got 1000000000.0")


def test_a_target_size_below_the_minimum_names_the_pair(tmp_path):
    text = team(SQUARE, "{min_distance: 0.9}") + "phases: [{strategy: fix_size, size: 0.5}]\n"
    assert load_error(tmp_path, text) == (
        "safety.min_distance: at the target size 0.5 m of phases[0] the desired shape puts robots 0 and 1 "
        "0.707 m apart, below safety.min_distance 0.9 m: raise the size or lower the bound")


def rod_error(sets: list[str]) -> str:
    with pytest.raises(ConfigError) as info:
        config.load(catalog.resolve("compare_rod"), sets)
    message = str(info.value)
    assert "\n" not in message
    return message.split(": ", 1)[1]


def test_an_object_bound_at_or_below_the_minimum_names_the_pair():
    """compare_rod's grippers 2 and 3 hold 11 free edges of 1/39 m between them: 0.282 m."""
    assert rod_error(["safety={max_distance: object, min_distance: 0.3}"]) == (
        "safety.min_distance: safety.max_distance (object) allows robots 2 and 3 at most 0.282 m apart, not "
        "above safety.min_distance 0.3 m: no two robots could satisfy both; lower min_distance "
        "(set by --set safety={max_distance: object, min_distance: 0.3})")


def test_object_bounds_narrower_than_the_shapes_ratio_name_both_pairs():
    assert rod_error(["team.shape={points: [[0, 0], [0.2, 0], [1.2, 0], [2.4, 0]]}",
                      "safety={max_distance: object, min_distance: 0.1}"]) == (
        "safety: the desired shape's distances span a ratio of 6 (from 0.2 m, robots 0 and 1, to 1.2 m, "
        "robots 2 and 3, at scale 1), more than their max_distance / min_distance = 2.82: no size of the "
        "shape meets both bounds (set by --set safety={max_distance: object, min_distance: 0.1})")
