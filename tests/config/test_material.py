"""object.material: a preset of object keys (dlo1, fitted by deformbench calibrate) under the
keys the object gives; run and replay take it; other models and unknown names are refused."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from deformbench import config
from deformbench.config.loader import parse_overrides
from deformbench.config.objects import MATERIALS, ObjectSpec

CABLE_RUN = {"simulator": "mujoco", "duration": 0.1, "dt": 0.002,
             "team": {"shape": {"points": [[-1, 0, 0], [1, 0, 0]]}},
             "controller": {"law": "deformation", "gain": 1.0}, "object": {"kind": "cable"}}


def test_dlo1_sets_the_calibrated_young_damping_and_drag():
    obj = ObjectSpec(kind="cable", material="dlo1")
    assert (obj.young, obj.damping, obj.drag) == (5.991e6, 0.01627, 0.5475)
    assert MATERIALS["dlo1"] == {"young": 5.991e6, "damping": 0.01627, "drag": 0.5475}


def test_keys_the_object_gives_win_over_the_preset():
    obj = ObjectSpec(kind="cable", material="dlo1", young=2e6)
    assert (obj.young, obj.damping) == (2e6, 0.01627)


def test_run_takes_the_material_from_set():
    cfg = config.validate(CABLE_RUN, "exp", parse_overrides(["object.material=dlo1"]))
    assert (cfg.object.material, cfg.object.young, cfg.object.drag) == ("dlo1", 5.991e6, 0.5475)


def test_the_dumped_object_loads_back_the_same():
    obj = ObjectSpec(kind="cable", material="dlo1", damping=0.02)
    assert ObjectSpec.model_validate(obj.model_dump()) == obj


def test_an_msm_object_refuses_a_material_naming_the_key():
    with pytest.raises(ValidationError, match="material is a key of flex objects .* this is a msm object"):
        ObjectSpec(model="msm", kind="sheet", material="dlo1")


def test_an_unknown_material_names_the_key_and_the_presets():
    with pytest.raises(config.ConfigError) as info:
        config.validate(CABLE_RUN | {"object": {"kind": "cable", "material": "dlo9"}}, "exp")
    assert str(info.value) == "exp: object.material: must be 'dlo1', got 'dlo9'"
