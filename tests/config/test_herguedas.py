"""controller.law: herguedas and its phase: defaults, and every bad config refused with the key it
names (an unstable U_gamma with its eigenvalue, robots and options that take velocity commands)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from deformbench import config, env
from deformbench.control.barrier import BarrierFilter
from deformbench.control.safety import SafetyFilter
from deformbench.env.build import build_safety
from tests.support import invalid

SQUARE = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
RAW = {"name": "herg", "duration": 0.1, "dt": 0.01, "simulator": "kinematic",
       "team": {"shape": {"points": SQUARE}, "initial": {"points": [[0, 0], [2, 0], [2, 2], [0, 2]]},
                "dynamics": {"model": "double_integrator", "max_accel": 5.0}},
       "controller": {"law": "herguedas"}, "phases": [{"strategy": "herguedas"}]}


def _with(phase: dict | None = None, **top) -> dict:
    """RAW with the phase's keys ``phase`` and the top-level sections ``top`` merged in."""
    raw = copy.deepcopy(RAW)
    raw["phases"][0] |= phase or {}
    for key, value in top.items():
        raw[key] = raw[key] | value if isinstance(raw.get(key), dict) and isinstance(value, dict) else value
    return raw


def test_the_phase_defaults_are_the_paper_gains():
    phase = config.validate(_with()).phases[0]
    assert (phase.alpha_h, phase.alpha_g, phase.k_h, phase.k_g) == (1.0, 10.0, [4.0, 2.0], [4.0, 2.0])
    assert (phase.k_0, phase.k_s, phase.k_theta) == ([0.2, 1.0], [3.0, 1.0], [3.0, 1.0])
    assert (phase.centroid, phase.angle, phase.size) == (None, None, None)


def test_the_targets_reach_the_law():
    cfg = config.validate(_with({"centroid": [10.0, 10.0], "angle_deg": 90.0, "size": 2.0, "k_s": [2.0, 0.5]}))
    law = cfg.controller_for_run().controllers[0]
    assert law.output == "acceleration" and law.angle == pytest.approx(1.5707963267948966, rel=0, abs=1e-16)
    assert law.centroid.tolist() == [10.0, 10.0] and law.size == 2.0 and law.k_s == (2.0, 0.5)
    assert law.s_d == cfg.phases[0].s_1 == cfg.team.shape.geometry.scale_of(2.0)


def test_an_unstable_u_gamma_is_refused_at_k_h_with_its_eigenvalue():
    assert invalid(_with({"alpha_g": 0.0, "k_h": [4.0, 0.0]})) == (
        "<config>: phases[0].k_h: U_gamma = alpha_h U_H + alpha_g U_G (Herguedas et al. 2022, eqs. 8-10) is not "
        "stable with alpha_h = 1, alpha_g = 0, k_h = [4, 0], k_g = [4, 2]: robot 0's closed loop [[0, 1], [a21, "
        "a22]] = [[0, 1], [-4, 0]] (eqs. 11-13) has the eigenvalue 0+2i (eq. 15), whose real part is not < 0; it is "
        "Hurwitz exactly when a21 < 0 (raise the proportional gains k_h[0], k_g[0]) and a22 < 0 (raise the damping "
        "gains k_h[1], k_g[1])")
    # U_G can make it unstable too: m_i = 1/2 on a square, so a21 = -4 + 10 (4)(-1/2), a22 = -2 + 10 (-2)(-1/2)
    assert "a22]] = [[0, 1], [-24, 8]]" in invalid(_with({"k_g": [4.0, -2.0]}))


@pytest.mark.parametrize("team_dynamics, key, model", [
    (None, "team.dynamics", "single_integrator"),
    ({"model": "single_integrator"}, "team.dynamics.model", "single_integrator"),
    ({"model": "unicycle", "offset": 0.05}, "team.dynamics.model", "unicycle"),
])
def test_robots_that_take_velocity_commands_areinvalid(team_dynamics, key, model):
    raw = copy.deepcopy(RAW)
    if team_dynamics is None:
        del raw["team"]["dynamics"]
    else:
        raw["team"]["dynamics"] = team_dynamics
    assert invalid(raw) == (
        f"<config>: {key}: controller.law herguedas outputs accelerations, which drive double integrators: set "
        f"team.dynamics: {{model: double_integrator}} (a {model} takes velocity commands)")


@pytest.mark.parametrize("section, value, key, why", [
    ("controller", {"gain": 2.0}, "controller.gain", "the herguedas law sets its gains per term"),
    ("team", {"max_speed": 1.0}, "team.max_speed",
     "a speed limit bounds velocity commands (bound the accelerations with team.dynamics.max_accel)"),
    ("noise", {"bias": {"robot": 0, "velocity": [0.1, 0.0]}}, "noise.bias", "a bias is a velocity error"),
])
def test_options_that_act_on_velocity_commands_areinvalid(section, value, key, why):
    assert invalid(_with(**{section: value})) == (
        f"<config>: {key}: {why}, and controller.law herguedas outputs accelerations: remove {key}")


def test_a_velocity_gain_is_refused_under_an_acceleration_law():
    raw = _with()
    raw["team"]["dynamics"]["velocity_gain"] = 10.0
    assert invalid(raw) == (
        "<config>: team.dynamics.velocity_gain: nothing is tracked: the accelerations drive the robots directly, "
        "and controller.law herguedas outputs accelerations: remove team.dynamics.velocity_gain")


def test_a_velocity_law_on_double_integrators_still_needs_the_velocity_gain():
    raw = _with(controller={"law": "deformation"})
    raw["phases"] = [{"strategy": "standard"}]
    assert invalid(raw).startswith(
        "<config>: team.dynamics.velocity_gain: missing: a double_integrator needs velocity_gain (")


def test_a_centroid_velocity_isinvalid():
    assert invalid(_with({"centroid_velocity": [0.1, 0.0]})) == (
        "<config>: phases[0].centroid_velocity: the herguedas law outputs accelerations, and centroid_velocity is "
        "added to velocity commands: remove it and steer the centroid with centroid and k_0")


def test_a_3d_team_isinvalid():
    raw = _with()
    raw["team"]["shape"] = {"points": [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1]]}
    raw["team"]["initial"] = {"points": [[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 1]]}
    assert invalid(raw) == ("<config>: phases[0].strategy: the herguedas law is planar (U_theta turns by the "
                             "quarter turn S, eq. 20): give team.shape 2D points [x, y]")


def test_the_affine_term_on_a_collinear_shape_is_refused_at_alpha_g():
    raw = _with()
    raw["team"]["shape"] = {"points": [[0, 0], [1, 0], [2, 0], [3, 0]]}
    assert invalid(raw).startswith("<config>: phases[0].alpha_g: alpha_g > 0 needs a desired shape that spans "
                                    "the plane, but its points are collinear")
    assert config.validate(raw | {"phases": [{"strategy": "herguedas", "alpha_g": 0.0}]}).phases[0].alpha_g == 0.0


@pytest.mark.parametrize("key, value", [("k_s", [1.0, 0.0]), ("k_0", [-1.0, 1.0]), ("k_theta", [1.0, 2000.0])])
def test_rate_gains_out_of_range_are_refused_with_their_key(key, value):
    assert invalid(_with({key: value})).startswith(f"<config>: phases[0].{key}[")


def test_the_herguedas_strategy_needs_its_law_and_the_law_its_strategy():
    assert invalid(_with(controller={"law": "decoupled"})).startswith(
        "<config>: phases[0].strategy: strategy 'herguedas' is not available with controller.law 'decoupled' "
        "(laws that have it: herguedas)")
    assert invalid(_with() | {"phases": [{"strategy": "standard"}]}).startswith(
        "<config>: phases[0].strategy: strategy 'standard' is not available with controller.law 'herguedas'")


def test_a_safety_section_builds_the_barrier_filter_with_the_world_and_the_team_radius():
    raw = _with(safety={"min_distance": 0.5, "max_distance": 5.0, "barrier_gain": 2.0},
                world={"obstacles": [{"shape": "circle", "center": [5.0, 5.0], "radius": 0.5}]})
    raw["team"]["radius"] = 0.175
    cfg = config.validate(raw)
    f = build_safety(cfg)
    assert type(f) is BarrierFilter and f.input == "acceleration"
    assert env.environment(cfg).safety.input == "acceleration"
    assert (f.min_distance, f.clearance, f.gain, f.stretch_gain, f.period) == (0.5, 0.175, 2.0, 1.0, 0.01)
    assert f.alpha.tolist() == [5.0] * 4 and len(f.world.obstacles) == 1
    assert cfg.safety_clearance == 0.175
    raw["safety"]["clearance"] = 0.3
    assert build_safety(config.validate(raw)).clearance == 0.3


@pytest.mark.parametrize("key, value", [("max_speed", 1.0), ("rate", 0.5)])
def test_the_velocity_filters_keys_are_refused_under_an_acceleration_law(key, value):
    assert invalid(_with(safety={"min_distance": 0.5, key: value})) == (
        f"<config>: safety.{key}: safety.{key} is a key of the velocity filter, and controller.law herguedas "
        "outputs accelerations, filtered by braking-distance barriers (docs/safety.md): remove it")


@pytest.mark.parametrize("key", ["barrier_gain", "stretch_gain"])
def test_the_barriers_gains_are_refused_under_a_velocity_law(key):
    raw = _with(safety={"min_distance": 0.5, key: 2.0}, controller={"law": "deformation"},
                phases=[{"strategy": "standard"}])
    raw["team"]["dynamics"]["velocity_gain"] = 50.0
    assert invalid(raw) == (
        f"<config>: safety.{key}: safety.{key} is a key of the acceleration filter, and controller.law deformation "
        "outputs velocity commands (its filter is the velocity one, docs/safety.md): remove it")


def test_the_barriers_need_max_accel():
    raw = _with(safety={"min_distance": 0.5})
    del raw["team"]["dynamics"]["max_accel"]
    assert invalid(raw) == (
        "<config>: team.dynamics.max_accel: the braking-distance barriers brake at each robot's largest "
        "acceleration, and controller.law herguedas outputs accelerations with none set: give "
        "team.dynamics.max_accel (m/s^2)")


def test_safety_virtual_agents_reach_the_barrier_filter_per_edge():
    raw = _with(safety={"min_distance": 0.5, "virtual_agents": 4},
                world={"obstacles": [{"shape": "circle", "center": [5.0, 5.0], "radius": 0.5}]})
    f = build_safety(config.validate(raw))
    vi, vj, nu = f._virtual
    assert vi.tolist() == [0] * 4 + [1] * 4 + [2] * 4 + [3] * 4 and vj.tolist() == [1] * 4 + [2] * 4 + [3] * 4 + [0] * 4
    assert nu.tolist() == [0.2, 0.4, 0.6, 0.8] * 4
    del raw["safety"]["virtual_agents"]
    assert build_safety(config.validate(raw))._virtual[2].size == 0


@pytest.mark.parametrize("value, why", [(2.5, "expected an integer, got 2.5"), (-1, "must be >= 0, got -1")])
def test_safety_virtual_agents_must_be_a_whole_number_of_agents_per_edge(value, why):
    assert invalid(_with(safety={"min_distance": 0.5, "virtual_agents": value})) == (
        f"<config>: safety.virtual_agents: {why}")


def test_safety_virtual_agents_reach_the_velocity_filter_under_a_velocity_law():
    raw = _with(safety={"min_distance": 0.5, "virtual_agents": 2}, controller={"law": "deformation"},
                phases=[{"strategy": "standard"}],
                world={"obstacles": [{"shape": "circle", "center": [5.0, 5.0], "radius": 0.5}]})
    raw["team"]["dynamics"]["velocity_gain"] = 50.0
    f = build_safety(config.validate(raw))
    assert type(f) is SafetyFilter and f._mix.shape == (4 + 4 * 2, 4)
    np.testing.assert_allclose(f._mix[4:6], [[2 / 3, 1 / 3, 0.0, 0.0], [1 / 3, 2 / 3, 0.0, 0.0]], rtol=0, atol=1e-15)
