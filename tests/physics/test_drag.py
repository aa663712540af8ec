"""object.drag on a flex object: a damper c m_v on each vertex's slide joints, none on the
cable's twist hinges, nothing at all at drag 0; a free cable's momentum decays as exp(-c t)."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench.config.objects import ObjectSpec
from deformbench.physics import SceneSpec, build, validation
from deformbench.physics import scene as names
from tests.support import invalid


def model(**kw):
    obj = ObjectSpec(kind="cable", length=0.5, vertices=11, mass=0.05, **kw)
    return build(SceneSpec(object=obj, robots=2, ghosts=False, gravity=(0.0, 0.0, -9.81))).compile()


def vertex_dofs(m) -> np.ndarray:
    """(V, 3) the dof addresses of the vertex bodies' slides."""
    bodies = [m.body(names.vertex(v)).id for v in range(11)]
    return m.body_dofadr[bodies][:, None] + np.arange(3)


def test_drag_puts_c_times_the_vertex_mass_on_every_vertex_slide():
    m = model(drag=3.0)
    dofs = vertex_dofs(m)
    assert m.body_dofnum[[m.body(names.vertex(v)).id for v in range(11)]].tolist() == [3] * 11
    np.testing.assert_allclose(m.dof_damping[dofs], 3.0 * 0.05 / 11, rtol=1e-12)


def test_drag_leaves_every_other_dof_undamped():
    m = model(drag=3.0)
    others = np.setdiff1d(np.arange(m.nv), vertex_dofs(m).ravel())
    assert len(others) == 10  # the cable's 10 twist hinges (mocap grippers have no dofs)
    assert not m.dof_damping[others].any()


def test_no_drag_leaves_the_compiled_model_as_without_the_key():
    a, b = model(), model(drag=0.0)
    assert not a.dof_damping.any()
    assert np.array_equal(a.dof_damping, b.dof_damping)


def test_a_negative_drag_is_refused_naming_the_key():
    raw = {"object": {"kind": "cable", "drag": -1.0}}
    assert "object.drag" in invalid(raw)


def test_a_free_cable_momentum_decays_as_exp_minus_c_t():
    (row,) = validation.run(["drag_decay"])
    assert row.ok, row
    assert row.ratio == pytest.approx(1.002, abs=5e-4)  # MuJoCo's implicit step: (1 + c dt)^(-t / dt)
    assert row.mujoco_warnings == 0
