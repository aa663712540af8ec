"""The controllers of a run are built once: config validation builds them (so what a law refuses
is a config error) and the first run of that config takes them; a later environment of the same
config builds its own, so no two runs share a controller's state."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from deformbench import config, env, runner
from deformbench.control import baselines, deformation
from deformbench.errors import Status

#: A small kinematic experiment with two phases: the standard law, then S1 (fix_size).
TWO_PHASES = {
    "duration": 0.2, "dt": 0.01,
    "team": {"shape": {"polygon": {"sides": 4}}, "initial": {"random": {"spread": 2.0}}},
    "phases": [{"strategy": "standard", "until": 0.1}, {"strategy": "fix_size", "size": 0.5}],
}


@pytest.fixture
def built(monkeypatch) -> list[str]:
    """The names of the classes of every controller constructed while the test runs, in order
    (the constructors of the standard law, S1 and the anchored baseline counted)."""
    names: list[str] = []
    for cls in (deformation.Standard, deformation.FixSize, baselines.Anchored):
        def counted(self, *args, _init=cls.__init__, _name=cls.__name__, **kwargs):
            names.append(_name)
            _init(self, *args, **kwargs)
        monkeypatch.setattr(cls, "__init__", counted)
    return names


def test_validation_and_a_run_build_each_phase_controller_once(built):
    cfg = config.validate(copy.deepcopy(TWO_PHASES))
    assert built == ["Standard", "FixSize"]
    result = runner.execute(cfg)
    assert result.status == Status.COMPLETED
    assert built == ["Standard", "FixSize"]


def test_a_run_takes_the_controller_validation_built(built):
    cfg = config.validate(copy.deepcopy(TWO_PHASES))
    made = cfg._built[0]
    assert env.build_controller(cfg) is made
    assert built == ["Standard", "FixSize"]


def test_a_second_environment_of_one_config_builds_its_own_controller(built):
    cfg = config.validate(copy.deepcopy(TWO_PHASES))
    first, second = env.build_controller(cfg), env.build_controller(cfg)
    assert first is not second
    assert built == ["Standard", "FixSize", "Standard", "FixSize"]


def test_shallow_copies_of_a_config_hand_its_controller_to_one_run_only(built):
    cfg = config.validate(copy.deepcopy(TWO_PHASES))
    twin = copy.copy(cfg)
    assert env.build_controller(cfg) is not env.build_controller(twin)
    assert built == ["Standard", "FixSize", "Standard", "FixSize"]


def test_runs_of_one_config_with_a_stateful_law_record_identical_arrays(built):
    """The anchored baseline fixes its targets at its first call: the run that takes the
    validated controller and the next one, which builds a new controller, both start from an
    unused one and record the same arrays, bit for bit."""
    cfg = config.validate({**copy.deepcopy(TWO_PHASES), "controller": {"law": "anchored"}})
    first, second = runner.execute(cfg), runner.execute(cfg)
    assert built == ["Anchored", "Anchored", "Anchored", "Anchored"]
    assert first.data.keys() == second.data.keys()
    for key in first.data:
        np.testing.assert_array_equal(first.data[key], second.data[key], err_msg=key)
