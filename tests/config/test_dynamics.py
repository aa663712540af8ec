"""team.dynamics: its defaults, and every bad section refused with the key it names."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from deformbench import config
from deformbench.config import ConfigError
from tests.support import invalid, shortened

RAW = {"name": "dyn", "duration": 0.1, "dt": 0.01, "simulator": "kinematic",
       "team": {"shape": {"polygon": {"sides": 3}}, "initial": {"points": [[0, 0], [1, 0], [0, 1]]}}}


def _with(dynamics: dict, **top) -> dict:
    """RAW with team.dynamics ``dynamics`` and the top-level keys ``top``."""
    raw = copy.deepcopy(RAW) | top
    raw["team"]["dynamics"] = dynamics
    return raw


def test_no_section_is_a_single_integrator():
    cfg = config.validate(copy.deepcopy(RAW))
    assert cfg.team.dynamics is None and cfg.team.model == "single_integrator"


def test_a_unicycle_takes_one_heading_or_one_per_robot_in_degrees():
    one = config.validate(_with({"model": "unicycle", "offset": 0.05, "heading0_deg": 90}))
    each = config.validate(_with({"model": "unicycle", "offset": 0.05, "heading0_deg": [0, 90, -180]}))
    assert np.array_equal(one.team.dynamics.headings(3), np.full(3, np.pi / 2))
    assert np.array_equal(each.team.dynamics.headings(3), np.array([0.0, np.pi / 2, -np.pi]))
    assert np.array_equal(config.validate(_with({"model": "unicycle", "offset": 0.05})).team.dynamics.headings(3),
                          np.zeros(3))


def test_an_unknown_model_is_refused_with_the_models():
    assert invalid(_with({"model": "bicycle"})) == (
        "<config>: team.dynamics.model: must be 'single_integrator', 'double_integrator' or 'unicycle', got 'bicycle'")


@pytest.mark.parametrize("key, model", [("velocity_gain", "double_integrator"), ("max_accel", "double_integrator"),
                                        ("offset", "unicycle"), ("max_turn_rate", "unicycle"),
                                        ("max_wheel_speed", "unicycle"), ("wheel_base", "unicycle")])
@pytest.mark.parametrize("value", [-1.0, 0.0])
def test_a_limit_at_or_below_zero_is_refused_naming_it(key, model, value):
    needs = {"double_integrator": {"velocity_gain": 10.0}, "unicycle": {"offset": 0.05}}[model]
    pair = {"max_wheel_speed": {"wheel_base": 0.1}, "wheel_base": {"max_wheel_speed": 1.0}}.get(key, {})
    message = invalid(_with({"model": model, **needs, **pair, key: value}))
    assert message == f"<config>: team.dynamics.{key}: must be > 0, got {value!r}"


def test_a_key_of_another_model_is_refused_naming_its_model():
    assert invalid(_with({"model": "unicycle", "offset": 0.05, "max_accel": 2.0})) == (
        "<config>: team.dynamics.max_accel: max_accel is a double_integrator key, and model is unicycle: remove it "
        "or set model: double_integrator")
    assert invalid(_with({"max_turn_rate": 2.0})) == (
        "<config>: team.dynamics.max_turn_rate: max_turn_rate is a unicycle key, and model is single_integrator: "
        "remove it or set model: unicycle")
    assert invalid(_with({"model": "double_integrator", "velocity_gain": 5.0, "heading0_deg": 0})).startswith(
        "<config>: team.dynamics.heading0_deg: heading0_deg is a unicycle key, and model is double_integrator")


def test_each_model_needs_its_conversion():
    assert invalid(_with({"model": "double_integrator"})).startswith(
        "<config>: team.dynamics.velocity_gain: missing: a double_integrator needs velocity_gain (")
    assert invalid(_with({"model": "unicycle"})).startswith(
        "<config>: team.dynamics.offset: missing: a unicycle needs offset (")


def test_a_wheel_speed_limit_needs_the_wheel_base():
    assert invalid(_with({"model": "unicycle", "offset": 0.05, "max_wheel_speed": 1.0})) == (
        "<config>: team.dynamics.wheel_base: max_wheel_speed needs wheel_base: the wheel speeds are v +- w "
        "wheel_base / 2; give both or neither")


def test_a_velocity_gain_that_overshoots_in_one_step_isinvalid():
    assert invalid(_with({"model": "double_integrator", "velocity_gain": 150.0})) == (
        "<config>: team.dynamics.velocity_gain: velocity_gain 150 /s with dt = 0.01 s is k_v dt = 1.5 > 1: each "
        "step would overshoot the commanded velocity (and diverge at 2); lower velocity_gain to at most 100 or "
        "lower dt")
    assert config.validate(_with({"model": "double_integrator", "velocity_gain": 100.0})).team.dynamics.velocity_gain \
        == 100.0


def test_a_unicycle_team_in_3d_isinvalid():
    raw = _with({"model": "unicycle", "offset": 0.05})
    raw["team"] = {**raw["team"], "shape": {"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]},
                   "initial": {"points": [[0, 0, 1], [1, 0, 1], [0, 1, 1]]}}
    assert invalid(raw) == ("<config>: team.dynamics.model: a unicycle drives in the plane: give team.shape 2D "
                             "points [x, y], or use model: double_integrator for a 3D team")


def test_a_heading_list_of_the_wrong_length_isinvalid():
    assert invalid(_with({"model": "unicycle", "offset": 0.05, "heading0_deg": [0, 90]})) == (
        "<config>: team.dynamics.heading0_deg: 2 initial headings for a team of 3 robots: give one initial "
        "heading, or one per robot")


def test_double_integrators_under_mujoco_in_3d_are_refused():
    with pytest.raises(ConfigError) as info:
        shortened("cable_arc", 0.001, ["team.dynamics={model: double_integrator, velocity_gain: 10}"])
    assert str(info.value) == (
        "cable_arc: team.dynamics.model: MuJoCo's actuated bases move in the plane (slides x, y and a hinge): a 3D "
        "team's grippers are mocap or position servos; remove team.dynamics, or give team.shape 2D points (set by "
        "--set team.dynamics={model: double_integrator, velocity_gain: 10})")


def test_dynamics_with_an_msm_object_is_refused_as_not_yet_available():
    with pytest.raises(ConfigError) as info:
        shortened("msm_sheet", 0.01, ["render.enabled=false", "team.dynamics={model: unicycle, offset: 0.05}"])
    assert str(info.value) == (
        "msm_sheet: team.dynamics.model: an MSM object is carried by single integrators only: a unicycle team with "
        "an object is not yet available; remove team.dynamics or the object (set by --set team.dynamics={model: "
        "unicycle, offset: 0.05})")
