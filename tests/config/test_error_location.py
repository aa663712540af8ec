"""A ConfigError carries its location as data (issue 21): the file or option at fault
(``source``), the key path of the value (``at``) and what is wrong (``reason``), with the one-line
message built from them, so no caller parses the message."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import catalog, compare, config
from deformbench.config import loader
from deformbench.config.errors import format_path
from deformbench.errors import ConfigError, SpecError

ROTATE = catalog.resolve("kinematic_rotate")


def refused(path, sets=()) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        config.load(path, sets)
    return info.value


def leaves(node, path=()):
    """(key path, value) of every scalar of a raw experiment mapping."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from leaves(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from leaves(value, (*path, i))
    else:
        yield path, node


def numbers():
    """(experiment, key path) of every number of every shipped experiment, compare arms left
    out (an arm's overrides are validated when the comparison plans it, with its own test)."""
    out = []
    for path in catalog.shipped().values():
        out += [(path, at) for at, value in leaves(loader.read(path))
                if isinstance(value, int | float) and not isinstance(value, bool) and at[:1] != ("compare",)]
    return out


def test_every_number_of_a_shipped_experiment_set_to_text_is_refused_at_its_key_path():
    """A seeded sample of 40 of the shipped experiments' numbers, each set to text by --set."""
    cases = numbers()
    for k in np.random.default_rng(21).choice(len(cases), size=40, replace=False):
        path, at = cases[k]
        key = format_path(at)
        exc = refused(path, [f"{key}=text"])
        assert (exc.source, exc.at) == (str(path), at)
        assert exc.reason.startswith("expected ") and exc.reason.endswith(f"(set by --set {key}=text)")
        assert str(exc) == f"{path}: {key}: {exc.reason}" and exc.detail == f"{key}: {exc.reason}"


def test_an_unknown_key_in_a_file_is_located_at_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: 1\ndt: 0.1\nteam: {shape: {polygon: {sides: 4}}, initial: {ranodm: {spread: 1}}}\n")
    exc = refused(bad)
    assert (exc.source, exc.at) == (str(bad), ("team", "initial", "ranodm"))
    assert exc.reason == "unknown key (did you mean 'random'?); allowed here: points, random"
    assert str(exc) == f"{bad}: team.initial.ranodm: {exc.reason}"


def test_a_list_item_is_located_by_its_index():
    exc = refused(ROTATE, ["phases[1].until=-1"])
    assert exc.at == ("phases", 1, "until") and exc.reason == "must be > 0, got -1 (set by --set phases[1].until=-1)"


def test_an_override_that_cannot_be_applied_is_located_at_the_override():
    exc = refused(ROTATE, ["duration.x=1"])
    assert (exc.source, exc.at) == ("--set duration.x=1", ("duration", "x"))
    assert exc.reason == "duration is the value 20.0, not a mapping, so it has no key 'x'"
    assert str(exc) == f"--set duration.x=1: {exc.reason}"
    exc = refused(ROTATE, ["phases[9].until=1"])
    assert (exc.source, exc.at) == ("--set phases[9].until=1", ("phases", 9))


def test_an_unknown_simulator_is_located_at_simulator():
    exc = refused(ROTATE, ["simulator=bullet"])
    assert (exc.source, exc.at) == (str(ROTATE), ("simulator",))
    assert exc.reason == "unknown simulator 'bullet'; allowed: kinematic, mujoco"


def test_a_physics_value_is_located_at_its_experiment_key():
    exc = refused(catalog.resolve("paper_fig2_rod"), ["object.radius=0.5"])
    assert exc.at == ("object", "radius") and str(exc).startswith(f"{exc.source}: object.radius: ")


def test_a_file_that_cannot_be_read_names_the_file_and_no_key(tmp_path):
    exc = refused(tmp_path / "missing.yaml")
    assert (exc.source, exc.at, exc.reason) == (str(tmp_path / "missing.yaml"), (), "no such file")
    assert str(exc) == f"{tmp_path / 'missing.yaml'}: no such file" and exc.detail == "no such file"


def test_of_keeps_the_key_path_of_the_error_it_wraps():
    spec = ConfigError.of("rod.yaml", SpecError(("object", "radius"), "too thick"))
    assert (str(spec), spec.source, spec.at, spec.reason) == ("rod.yaml: object.radius: too thick", "rod.yaml",
                                                              ("object", "radius"), "too thick")
    plain = ConfigError.of("rod.yaml", RuntimeError("no GL"))
    assert (str(plain), plain.at, plain.reason, plain.detail) == ("rod.yaml: no GL", (), "no GL", "no GL")


def test_a_refused_compare_arm_keeps_the_key_path_of_its_override():
    with pytest.raises(ConfigError) as info:
        compare._check_arm(ROTATE, "fast", ["controller.gain=fast"])
    exc = info.value
    assert (exc.source, exc.at) == (str(ROTATE), ("controller", "gain"))
    assert str(exc) == (f"{ROTATE}: compare.arms.fast: controller.gain: expected a number, got 'fast' "
                        "(set by --set controller.gain=fast)")
