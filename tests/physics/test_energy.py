"""The rod's bending energy is MuJoCo's: its gradient is the passive bending force."""

import math

import numpy as np
import pytest

from deformbench import physics
from deformbench.config.topology import ring_length
from deformbench.physics import ObjectSpec, SceneSpec, energy
from deformbench.physics import scene as names


def test_bending_energy_of_an_arc_and_its_gradient_is_mujocos_force():
    V, kappa = 21, 2.0
    a = np.linspace(-0.5, 0.5, V) * kappa
    start = np.column_stack([np.sin(a) / kappa, (1 - np.cos(a)) / kappa])
    obj = ObjectSpec(kind="rod", vertices=V, young=1e7, damping=0.0, start={"points": np.asarray(start).tolist()},
                     radius=0.01)
    plant = physics.MujocoPlant(physics.build(SceneSpec(object=obj, robots=2)))
    EI = obj.young * math.pi * obj.radius**4 / 4
    interior = 1.0 - 1.0 / (V - 1)  # arc length between the first and last interior vertex
    assert plant.bending_energy() == pytest.approx(EI * kappa**2 * interior / 2, rel=5e-3)
    m, d = plant.model, plant.data
    x0 = plant.vertices()
    rest = np.full(V - 1, obj.spacing)
    for v in (1, 2, V - 2):
        dof = m.jnt_dofadr[m.body_jntadr[m.body(names.vertex(v)).id]]
        for j in range(2):
            h = np.zeros_like(x0)
            h[v, j] = 1e-7
            grad = (energy.rod_bending_energy(x0 + h, obj.young, obj.radius, rest)
                    - energy.rod_bending_energy(x0 - h, obj.young, obj.radius, rest)) / 2e-7
            assert -grad == pytest.approx(d.qfrc_passive[dof + j], rel=1e-6, abs=1e-9)
    with pytest.raises(ValueError, match="defined for the rod"):
        ring = ObjectSpec(kind="ring", vertices=12, length=ring_length(0.12, 12), radius=0.01, young=1e7)
        physics.MujocoPlant(physics.build(SceneSpec(object=ring))).bending_energy()
