"""The error hierarchy, the run status and the named registries."""

import json

import pytest

import deformbench
from deformbench import config, errors, laws, rundir
from deformbench.registry import Registry, did_you_mean
from deformbench.sweep import backends

CLASSES = [errors.ConfigError, errors.RunFolderError, errors.BackendError, errors.SpecError, errors.PhysicsError,
           errors.Diverged]


@pytest.mark.parametrize("cls", CLASSES)
def test_every_error_is_a_deformbench_error(cls):
    assert issubclass(cls, deformbench.Error)
    assert deformbench.Error is errors.Error


@pytest.mark.parametrize("cls", CLASSES[:4])
def test_input_errors_are_value_errors(cls):
    assert issubclass(cls, ValueError)


def test_physics_errors_are_not_value_errors():
    assert issubclass(errors.Diverged, errors.PhysicsError)
    assert not issubclass(errors.PhysicsError, ValueError)


def test_modules_share_the_classes():
    assert config.ConfigError is errors.ConfigError
    assert config.errors.ConfigError is errors.ConfigError
    assert rundir.RunFolderError is errors.RunFolderError
    assert backends.BackendError is errors.BackendError


def test_diverged_message():
    exc = errors.Diverged(12, 0.125, "robot positions became non-finite")
    assert str(exc) == "robot positions became non-finite at step 12 (t = 0.125 s)"
    assert (exc.step, exc.t, exc.reason) == (12, 0.125, "robot positions became non-finite")


def test_spec_error_carries_its_key_path_as_data():
    exc = errors.SpecError(("object", "radius"), "0.05 m is too thick")
    assert str(exc) == "object.radius: 0.05 m is too thick"
    assert (exc.at, exc.reason) == (("object", "radius"), "0.05 m is too thick")


def test_a_spec_error_is_located_at_the_experiment_key_it_carries(monkeypatch):
    from deformbench.config import scene as spec

    def refuse(self):
        raise errors.SpecError(("scene", "robots"), "must be an integer >= 1, got 0")

    monkeypatch.setattr(spec.SceneSpec, "__post_init__", refuse)
    body = {"simulator": "mujoco", "duration": 1.0, "dt": 0.01,
            "team": {"shape": {"polygon": {"sides": 4, "radius": 0.2}}}}
    with pytest.raises(errors.ConfigError) as info:
        config.validate(body, "x.yaml")
    assert str(info.value) == "x.yaml: team: must be an integer >= 1, got 0"


def test_status_is_a_string():
    assert deformbench.Status is errors.Status
    assert errors.Status.COMPLETED == "completed"
    assert str(errors.Status.INTERRUPTED) == "interrupted"
    assert json.dumps({"s": errors.Status.DIVERGED}) == '{"s": "diverged"}'
    assert errors.Status("error") is errors.Status.ERROR


def test_status_finished():
    finished = {status: status.finished for status in errors.Status}
    assert finished == {
        errors.Status.COMPLETED: True,
        errors.Status.DIVERGED: True,
        errors.Status.INTERRUPTED: False,
        errors.Status.ERROR: False,
        errors.Status.PENDING: False,
    }


def test_did_you_mean():
    assert did_you_mean("kinematc", ["kinematic", "mujoco"]) == " (did you mean 'kinematic'?)"
    assert did_you_mean("xyz", ["kinematic", "mujoco"]) == ""
    assert did_you_mean(None, ["kinematic"]) == ""
    assert did_you_mean(12, ["12", "34"]) == ""  # only text is compared (a value may be huge)
    assert did_you_mean("x" * 10_000, ["x"]) == ""
    assert did_you_mean("pentagn", ["pentagon"], what="the shipped experiment") == \
        " (did you mean the shipped experiment 'pentagon'?)"


def _colours() -> Registry[int]:
    registry: Registry[int] = Registry("colour")
    for value, name in enumerate(["red", "green", "blue"]):
        assert registry.register(name, value) == value
    return registry


def test_registry_lookup():
    registry = _colours()
    assert registry.get("green") == 1
    assert registry["blue"] == 2
    assert registry.names() == ["red", "green", "blue"]
    assert list(registry) == ["red", "green", "blue"]
    assert registry.items() == [("red", 0), ("green", 1), ("blue", 2)]
    assert len(registry) == 3
    assert "red" in registry
    assert "purple" not in registry


def test_registry_refuses_a_duplicate():
    registry = _colours()
    with pytest.raises(ValueError, match="^a colour named 'red' is registered already$"):
        registry.register("red", 7)
    assert registry["red"] == 0
    assert len(registry) == 3


def test_registry_unregister():
    registry = _colours()
    assert registry.unregister("green") == 1
    assert registry.names() == ["red", "blue"]
    with pytest.raises(errors.ConfigError, match="^unknown colour 'green'; available: red, blue$"):
        registry.unregister("green")


def test_registry_unknown_name():
    registry = _colours()
    with pytest.raises(errors.ConfigError) as near:
        registry.get("gren")
    assert str(near.value) == "unknown colour 'gren' (did you mean 'green'?); available: red, green, blue"
    with pytest.raises(errors.ConfigError) as far:
        registry["purple"]
    assert str(far.value) == "unknown colour 'purple'; available: red, green, blue"


def test_unknown_law():
    with pytest.raises(deformbench.Error) as info:
        laws.get("deformaton")
    assert isinstance(info.value, errors.ConfigError)
    assert str(info.value).startswith("unknown law 'deformaton' (did you mean 'deformation'?); available: "
                                      "deformation, decoupled, displacement, ")
