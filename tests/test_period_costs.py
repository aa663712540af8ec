"""tools/period_costs.py: the parts of a physics run it times add up inside the run's wall time,
and it leaves the package as it found it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco

from deformbench import catalog, config, runner
from deformbench.env import Environment

_SPEC = importlib.util.spec_from_file_location("period_costs",
                                               Path(__file__).resolve().parents[1] / "tools" / "period_costs.py")
period_costs = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(period_costs)


def test_the_parts_fit_in_the_run_and_are_untimed_after_it():
    cfg = config.load(catalog.resolve("actuated_ring"), ["render.enabled=false", "duration=0.1"])
    originals = (Environment.step, mujoco.mj_step, runner.Recording.__call__)
    [(wall, spent)] = period_costs.costs(cfg)
    assert set(spent) == {label for *_, label in period_costs.PARTS} | {"mj_step"}
    assert 0 < spent["mj_step"] < spent["environment step (with mj_step)"] < wall
    assert spent["sensing"] + spent["observation"] < spent["environment step (with mj_step)"] - spent["mj_step"]
    assert (Environment.step, mujoco.mj_step, runner.Recording.__call__) == originals
