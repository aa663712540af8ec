"""Edge and grasp springs: the constraint parameters realise the stiffness they promise."""

import math

import mujoco
import numpy as np
import pytest

from deformbench import physics
from deformbench.config import stiffness
from deformbench.config.topology import ring_length
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec


@pytest.mark.parametrize("seed", range(5))
def test_a_spring_realises_its_stiffness_within_the_step_bound(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        K, A, dt = 10 ** rng.uniform(-1, 9), 10 ** rng.uniform(0, 4), 10 ** rng.uniform(-5, -2)
        sp = stiffness.spring(K, A, dt)
        s, b = -sp.solref[0], -sp.solref[1]
        d = sp.solimp[0]
        assert sp.solimp[1] == d and stiffness.D_MIN <= d <= stiffness.D_MAX + 1e-15
        assert math.sqrt(s) * dt <= stiffness.OMEGA_DT * (1 + 1e-12)  # refsafe bound
        assert b == pytest.approx(2.0 * math.sqrt(s))  # critical damping
        assert sp.stiffness == pytest.approx(s / ((1 - d) * A), rel=1e-12)
        # clamped exactly when the step is too coarse, and then to the stiffest
        largest = stiffness.largest_step(K, A)
        if abs(dt / largest - 1) > 1e-9:
            assert sp.clamped == (dt > largest)
        if sp.clamped:
            assert sp.stiffness == pytest.approx(stiffness.stiffest(A, dt).stiffness, rel=1e-12)
        else:
            assert sp.stiffness == pytest.approx(K, rel=1e-12)


def test_stiffest_is_never_reported_as_clamped():
    sp = stiffness.stiffest(400.0, 0.002)
    assert not sp.clamped and sp.solimp[0] == stiffness.D_MAX
    assert sp.stiffness == pytest.approx((0.5 / 0.002) ** 2 / (1e-4 * 400.0))


@pytest.mark.parametrize("actuation", ["mocap", "position"])
@pytest.mark.parametrize("kind", ["rod", "ring"])
def test_inverse_weights_are_mujocos(kind, actuation):
    """The springs assume MuJoCo's diagApprox; a MuJoCo change must fail here, not silently."""
    obj = ObjectSpec(kind=kind, vertices=16, length=0.6 if kind == "rod" else ring_length(0.15, 16),
                     mass=0.07, radius=0.01, young=1e7)
    spec = SceneSpec(object=obj, robots=4, grippers=GripperSpec(actuation=actuation, mass=0.8))
    plant = physics.MujocoPlant(physics.build(spec))
    m = plant.model
    np.testing.assert_allclose(m.flexedge_invweight0, 1.0 / obj.vertex_mass, rtol=1e-12)
    g = m.body_invweight0[m.body("gripper_0").id, 0]
    v = m.body_invweight0[m.body(f"object_{plant.scene.grasp[0]}").id, 0]
    expected = stiffness.stiffest(g + v, spec.dt)
    assert spec.grasp_spring.solref == pytest.approx(expected.solref, rel=1e-12)
    assert spec.grasp_spring.stiffness == pytest.approx(expected.stiffness, rel=1e-12)


def test_the_material_stiffness_reaches_the_model_and_the_summary_key():
    obj = ObjectSpec(kind="rod", vertices=20, radius=0.005, young=1e6)
    spec = SceneSpec(object=obj, robots=2)
    assert spec.axial_stiffness == pytest.approx(1e6 * math.pi * 0.005**2, rel=1e-12)
    assert not spec.edge_spring.clamped
    m = physics.build(spec).compile()
    flex_eq = [e for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_FLEX]
    assert len(flex_eq) == 1
    np.testing.assert_allclose(m.eq_solref[flex_eq[0]], spec.edge_spring.solref)
    np.testing.assert_allclose(m.eq_solimp[flex_eq[0], :2], spec.edge_spring.solimp[:2])


def test_a_step_that_cannot_hold_the_material_clamps_or_is_refused():
    stiff = ObjectSpec(kind="rod", vertices=40, young=1e12, radius=0.01)
    spec = SceneSpec(object=stiff, robots=2)
    assert spec.edge_spring.clamped
    assert spec.axial_stiffness == pytest.approx(
        stiffness.stiffest(1.0 / stiff.vertex_mass, spec.dt).stiffness * stiff.spacing)
    refused = ObjectSpec(kind="rod", vertices=40, young=1e12, clamp=False, radius=0.01)
    with pytest.raises(ValueError, match=r"scene\.dt: 0\.002 s is too coarse.*use dt <= 2\.26e-05 s"):
        SceneSpec(object=refused, robots=2)
    SceneSpec(object=refused, robots=2, dt=2e-5)  # a fine enough step holds it
