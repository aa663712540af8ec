"""The Herguedas et al. (ICRA 2022) scenarios, herguedas_square (Fig. 2) and herguedas_pentagon
(Figs. 3-4): under the braking-distance barriers every barrier h >= 0 at every recorded sample and
no violation is counted and, with the paper's virtual agents, no obstacle enters the team polygon;
without them a robot runs into an obstacle; the target is reached (slow: the whole runs).

The end values are the paper's (Fig. 4, the pentagon with noise and moving obstacles: gamma,
e_s, e_theta and 0.1 |e_g| over 40 s), read from the vector paths of its PDF at t = 40 s with
gamma's plateau as zero (gamma >= 0; the curves are 0.0087 units wide at the figure's scale):
|e_s| 0.0039, |e_theta| 0.0017 rad, 0.1 |e_g| 0.0038 m, gamma 0 within its line's half width
(docs/safety.md, "The Herguedas scenarios"). The square's figure (Fig. 2) plots no errors: it is
held to the same values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import compare, config, runner, world
from deformbench.control.orientation import wrap
from deformbench.env.build import build_safety
from tests.support import EXPERIMENTS

#: The paper's plotted end values (module docstring): gamma, |e_s|, |e_theta| (rad), 0.1 |e_g| (m).
END = {"gamma": 0.0087 / 2, "e_s": 0.0039, "e_theta": 0.0017, "e_g_tenth": 0.0038}
#: Seconds in which each scenario's unfiltered team first hits an obstacle (robot 3 in both).
FIRST_HIT = {"herguedas_square": 4.0, "herguedas_pentagon": 5.01}


def _run(name: str, *sets: str) -> runner.RunResult:
    raw = config.read(EXPERIMENTS / f"{name}.yaml")
    raw.setdefault("name", name)
    return runner.execute(config.validate(raw, name, [config.overrides.parse(s) for s in ("compare=null", *sets)]))


def _lowest_barrier(result: runner.RunResult) -> float:
    """The smallest barrier value over every recorded sample (the run's own filter's barriers,
    from the recorded positions and velocities)."""
    f, data = build_safety(result.config), result.data
    return min(float(f.evaluate(q, v, t).h.min()) for q, v, t in zip(data["q"], data["velocity"], data["t"]))


def _edge_samples_inside(result: runner.RunResult) -> int:
    """The recorded samples at which a point of the team polygon's edges (robots in order, closed;
    101 points an edge) is inside an obstacle."""
    q, t = result.data["q"][:, :, :2], result.data["t"]
    s = np.linspace(0.0, 1.0, 101)[None, None, :, None]
    edges = q[:, :, None, :] * (1.0 - s) + np.roll(q, -1, axis=1)[:, :, None, :] * s
    d = world.signed_distances(result.config.world_geometry, edges.reshape(len(t), -1, 2), t)
    return int(np.count_nonzero(np.any(d < 0.0, axis=(1, 2))))


def _errors(result: runner.RunResult) -> dict[str, float]:
    """The final gamma and the non-shape errors e_s, e_theta (rad) and 0.1 |e_g| (m)."""
    data, phase = result.data, result.config.phases[0]
    return {"gamma": float(data["gamma"][-1]), "e_s": abs(float(data["s_h"][-1]) - phase.s_1),
            "e_theta": abs(wrap(float(data["alpha_h"][-1]) - math.radians(phase.angle_deg))),
            "e_g_tenth": 0.1 * float(np.linalg.norm(data["centroid"][-1] - np.array(phase.centroid)))}


#: The scenarios of the fast checks that run to the first hit: the square (fast: its filter's rows
#: are the pentagon's, bar the moving obstacles of tests/control/test_barrier.py) and the
#: pentagon in the slow step.
FIRST_HITS = ["herguedas_square", pytest.param("herguedas_pentagon", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", FIRST_HITS)
def test_under_the_barriers_every_barrier_holds_at_every_sample_and_nothing_is_hit(name):
    result = _run(name, f"duration={FIRST_HIT[name]}")
    assert _lowest_barrier(result) >= 0.0
    assert set(result.summary["violations"].values()) - {result.summary["violations"]["at_limit"]} <= {0}
    assert result.summary["safety_status_counts"]["fallback"] == 0


@pytest.mark.parametrize("name", sorted(FIRST_HIT))
def test_without_the_barriers_a_robot_runs_into_an_obstacle(name):
    result = _run(name, f"duration={FIRST_HIT[name]}", "safety=null")
    assert result.summary["violations"]["robot_obstacle"] >= 1
    assert "safety_status_counts" not in result.summary


@pytest.mark.parametrize("name", FIRST_HITS)
def test_the_virtual_agents_keep_every_obstacle_out_of_the_team_polygon(name):
    """The paper's virtual agents on the edges (eq. 30): no edge point inside an obstacle; with the
    barriers on the robots alone an obstacle enters the formation before the first hit's time."""
    assert _edge_samples_inside(_run(name, f"duration={FIRST_HIT[name]}")) == 0
    assert _edge_samples_inside(_run(name, f"duration={FIRST_HIT[name]}", "safety.virtual_agents=0")) >= 1


@pytest.mark.parametrize("name, per_edge", [("herguedas_square", 4), ("herguedas_pentagon", 3)])
def test_every_compare_arm_validates_and_the_filtered_ones_have_virtual_agents(name, per_edge):
    """The paper's 16 and 15 virtual agents, on the barriers and on the formation arm's velocity filter."""
    path = EXPERIMENTS / f"{name}.yaml"
    arms = {arm: config.load(path, sets) for arm, sets in compare._arms(path, []).items()}
    assert arms["barriers"].safety.virtual_agents == per_edge and arms["unfiltered"].safety is None
    assert arms["formation"].safety.virtual_agents == per_edge and arms["formation"].law_output == "velocity"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FIRST_HIT))
def test_the_whole_scenario_reaches_its_target_with_no_violation(name):
    result = _run(name)
    assert _lowest_barrier(result) >= 0.0
    violations = result.summary["violations"]
    assert (violations["robot_collisions"], violations["robot_obstacle"], violations["boundary_exits"]) == (0, 0, 0)
    errors = _errors(result)
    assert all(errors[k] <= END[k] for k in END), errors
    assert _edge_samples_inside(result) == 0
    unfiltered = _run(name, "safety=null")
    assert unfiltered.summary["violations"]["robot_obstacle"] >= 1


def test_the_figure_of_a_herguedas_phase_without_size_or_angle_targets_draws():
    """A herguedas phase leaves size and angle_deg null (free): the sizes panel draws no target
    line for them instead of failing on None."""
    from deformbench import figures

    result = _run("herguedas_square", "duration=0.2", "phases[0].size=null", "phases[0].angle_deg=null")
    fig = figures.draw(result.data, result.config)
    labels = [line.get_label() for ax in fig.axes for line in ax.get_lines()]
    assert "s_q (current)" in labels and "target size" not in labels and "target angle" not in labels
