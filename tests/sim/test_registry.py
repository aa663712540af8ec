"""The simulator seam (deformbench.sim): the registry, the Plant protocol, the built-in entries, a
third simulator added by one module, the lazy MuJoCo import and an import graph without cycles."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from deformbench import config, env, runner, sim
from deformbench.config import KinematicConfig, MujocoConfig
from deformbench.errors import ConfigError
from deformbench.sim import kinematic as sim_kinematic
from deformbench.sim.kinematic import KinematicPlant
from deformbench.sim.kinematic import initial as kinematic_initial

PACKAGE = Path(sim.__file__).resolve().parent.parent

#: A small kinematic experiment (fixed start), as a file would hold it.
RAW = {"name": "toy", "seed": 1, "duration": 0.5, "dt": 0.01,
       "team": {"shape": {"points": [[0, 0], [1, 0], [0, 1]]},
                "initial": {"points": [[0.1, 0.0], [1.3, 0.2], [0.0, 0.8]]}},
       "controller": {"law": "deformation", "gain": 1.0},
       "phases": [{"strategy": "standard"}], "record": {"every": 0.1}}


def test_the_builtin_simulators_are_kinematic_then_mujoco():
    assert sim.available() == ["kinematic", "mujoco"]


def test_the_builtins_declare_their_config_models_and_capabilities():
    kinematic, mujoco = sim.get("kinematic"), sim.get("mujoco")
    assert (kinematic.config, mujoco.config) == (KinematicConfig, MujocoConfig)
    assert kinematic.capabilities == sim.Capabilities(has_object=False, grasp_forces=False,
                                                      gripper_orientation=False, render=True)
    assert mujoco.capabilities == sim.Capabilities(has_object=True, grasp_forces=True,
                                                   gripper_orientation=True, render=True)
    assert (kinematic.render, kinematic.render_shapes) == (sim_kinematic.render, sim_kinematic.render_shapes)


def test_an_unknown_simulator_name_is_a_config_error_naming_the_closest():
    with pytest.raises(ConfigError, match=r"^unknown simulator 'mujocoo' \(did you mean 'mujoco'\?\); "
                                          r"available: kinematic, mujoco$"):
        sim.get("mujocoo")


def test_a_taken_name_is_refused():
    with pytest.raises(ValueError, match="^a simulator named 'kinematic' is registered already$"):
        sim.register(sim.get("kinematic"))


def test_a_name_held_by_another_config_model_is_refused():
    entry = sim.Simulator(name="mujoco", config=KinematicConfig, capabilities=sim.Capabilities(),
                          plant=KinematicPlant)
    with pytest.raises(ValueError, match="^simulator 'mujoco': the config model MujocoConfig holds the name, "
                                         "not KinematicConfig$"):
        sim.register(entry)
    assert sim.get("mujoco").config is MujocoConfig


def test_render_hooks_must_come_exactly_with_the_render_capability():
    with pytest.raises(ValueError, match=r"^simulator 'x': give render and render_shapes exactly when "
                                         r"capabilities.render \(it is True\)$"):
        sim.Simulator(name="x", config=KinematicConfig, capabilities=sim.Capabilities(render=True),
                      plant=KinematicPlant)


def test_the_kinematic_plant_satisfies_the_plant_protocol_with_no_readouts():
    plant = env.build_plant(config.validate(dict(RAW, name="k")))
    assert isinstance(plant, sim.Plant)
    assert plant.observables == {}


def test_the_mujoco_plants_satisfy_the_plant_protocol():
    cfg = config.load(PACKAGE / "experiments" / "paper_fig2_rod.yaml", ["object.vertices=9"])
    plant = env.build_plant(cfg)
    assert isinstance(plant, sim.Plant)
    assert tuple(plant.observables) == ("theta", "object", "grasp_force", "grasp_moment", "strain")


# ------------------------------------------------------------------- a third simulator, in the test
class ToyConfig(KinematicConfig):
    """A kinematic experiment under another simulator name."""

    simulator: Literal["toy"] = "toy"


#: The toy plant's object: three vertices that never move, (3, 3) m.
FROZEN = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])


class FrozenObjectPlant(KinematicPlant):
    """Point robots beside an object that never moves."""

    @property
    def observables(self) -> dict:
        return {"object": FROZEN.copy}


def toy_plant(cfg: ToyConfig) -> FrozenObjectPlant:
    return FrozenObjectPlant(np.array(cfg.team.initial.points, dtype=float), cfg.dt)


def toy_recording(plant, shape, recorder):
    """Records the object at every sample."""
    stored = recorder.add("object", FROZEN.shape)

    def sample(row: int) -> None:
        stored[row] = plant.observables["object"]()

    return sample, None


@pytest.fixture
def toy():
    entry = sim.register(sim.Simulator(name="toy", config=ToyConfig, capabilities=sim.Capabilities(has_object=True),
                                       plant=toy_plant, initial=kinematic_initial, recording=toy_recording,
                                       extras=lambda plant, warnings: {"object_vertices": len(FROZEN)}))
    yield entry
    sim.unregister("toy")
    assert "toy" not in config.SIMULATORS


def test_a_registered_simulator_runs_a_config_through_the_runner(toy):
    result = runner.execute(config.validate(dict(RAW, simulator="toy")))
    assert result.status == "completed"
    assert result.summary["simulator"] == "toy"
    assert result.summary["object_vertices"] == 3
    assert result.data["object"].shape == (6, 3, 3)
    np.testing.assert_array_equal(result.data["object"], np.broadcast_to(FROZEN, (6, 3, 3)))
    plain = runner.execute(config.validate(RAW))  # the same team under the kinematic simulator
    np.testing.assert_array_equal(result.data["q"], plain.data["q"])


def test_a_registered_simulator_makes_an_environment_that_observes_its_readouts(toy, tmp_path):
    path = tmp_path / "toy.yaml"
    path.write_text(config.dump(dict(RAW, simulator="toy")))
    e = env.make(str(path))
    assert isinstance(e.plant, FrozenObjectPlant)
    timestep = e.reset()
    assert e.observation_spec()["object"].shape == (3, 3)
    np.testing.assert_array_equal(timestep.observation["object"], FROZEN)
    np.testing.assert_array_equal(timestep.observation["q"], RAW["team"]["initial"]["points"])


# ------------------------------------------------------------------- imports
@pytest.mark.slow  # a fresh interpreter; fast: tests/test_layers.py (no core or kinematic module imports the physics)
def test_a_kinematic_run_never_imports_mujoco():
    code = ("import sys, deformbench\n"
            "assert 'deformbench.config' not in sys.modules\n"
            "from deformbench import catalog, config, runner\n"
            "result = runner.execute(config.load(catalog.resolve('kinematic_transport'), ['duration=0.5']))\n"
            "print(result.status, 'mujoco' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    assert out.stdout == "completed False\n"
