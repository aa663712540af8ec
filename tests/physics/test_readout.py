"""A run records the raw state per sample and derives forces, strain and grasp errors at its end:
the batched derivation must equal the plant's live readouts at every sample."""

import numpy as np
import pytest

from deformbench import physics
from deformbench.config.topology import ring_length
from deformbench.physics import Floor, GripperSpec, ObjectSpec, SceneSpec, readout

OBJECTS = {
    "rod": ObjectSpec(kind="rod", vertices=13, length=0.6, radius=0.01, young=1e7),
    "ring": ObjectSpec(kind="ring", vertices=16, length=ring_length(0.15, 16), radius=0.01, young=1e7),
    "sheet": ObjectSpec(kind="sheet", vertices=5, length=0.4, young=1e5, radius=0.01),
}


def live_and_raw(plant, samples=6, steps=15, seed=0):
    """Drive the plant with random commands; at each sample, its live sample() and raw()."""
    rng = np.random.default_rng(seed)
    live, raw = [], []
    for _ in range(samples):
        plant.apply(rng.normal(scale=0.05, size=(plant.N, 2)), rng.normal(scale=0.5, size=plant.N))
        for _ in range(steps):
            plant.step()
        live.append(plant.sample())
        raw.append(plant.raw())
    return live, {k: np.stack([r[k] for r in raw]) for k in raw[0]}


@pytest.mark.parametrize("actuation", ["mocap", "position"])
@pytest.mark.parametrize("kind", sorted(OBJECTS))
def test_batched_readouts_equal_the_live_ones(kind, actuation):
    floor = Floor(friction=0.8) if kind == "rod" and actuation == "mocap" else None
    spec = SceneSpec(object=OBJECTS[kind], grippers=GripperSpec(actuation=actuation),
                     floor=floor)
    plant = physics.MujocoPlant(physics.build(spec))
    live, raw = live_and_raw(plant)
    derived = plant.readouts(raw)
    assert set(live[0]) == (set(raw) - set(physics.RAW_ONLY)) | set(derived)
    for k, row in enumerate(live):
        for key, value in row.items():
            got = derived[key][k] if key in derived else raw[key][k]
            np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-15, err_msg=key)
    assert np.abs(derived["grasp_force"]).max() > 0  # the commands loaded the grasps
    assert ("bending_energy" in derived) == (kind == "rod")


def test_cached_grasp_rows_follow_contacts_coming_and_going():
    # on a floor under gravity, contact rows appear and vanish; the grasp rows must stay right
    spec = SceneSpec(object=OBJECTS["rod"], floor=Floor(friction=0.8))
    plant = physics.MujocoPlant(physics.build(spec))
    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(20):
        plant.apply(rng.normal(scale=0.1, size=(plant.N, 2)))
        for _ in range(5):
            plant.step()
        seen.add(plant.data.nefc)
        cached = plant._connect_forces()
        plant._conn_rows = None  # forget the cache: search the rows afresh
        np.testing.assert_array_equal(plant._connect_forces(), cached)
    assert len(seen) > 1  # the constraint count did change


def test_readout_formulas_on_a_hand_made_state():
    x = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0], [0.3, 0.4, 1.0]])
    edges, rest = np.array([[0, 1], [1, 2]]), np.array([0.5, 0.8])
    np.testing.assert_allclose(readout.strain(x, edges, rest), [0.0, 0.25])
    np.testing.assert_allclose(readout.strain(np.stack([x, 2 * x]), edges, rest), [[0.0, 0.25], [1.0, 1.5]])
    # a gripper at the origin turned by 90 degrees: its offset (1, 0, 0) points along +y
    origin, yaw, offset = np.zeros((1, 3)), np.array([np.pi / 2]), np.array([[[0.0, 0, 0], [1.0, 0, 0]]])
    held = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    assert readout.grasp_error(origin, yaw, held, np.array([[0, 1]]), offset) == pytest.approx([0.0], abs=1e-15)
    assert readout.grasp_error(origin, yaw, held, np.array([[0, 2]]), offset) == pytest.approx([np.sqrt(2)])
    force = np.array([[[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]])  # (1, 2, 3)
    arm = np.array([[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    f, m = readout.wrench(force, arm, np.zeros((1, 2, 3)))
    np.testing.assert_allclose(f, [[0.0, 3.0, 0.0]])
    np.testing.assert_allclose(m, [[0.0, 0.0, 1.0 - 2.0]])
    pad = np.array([[[0.5, 0.0, 0.0], [0.0, 0.0, 0.25]]])  # a jaw-pad contact's force, moment
    f, m = readout.wrench(force, arm, pad)
    np.testing.assert_allclose(f, [[0.5, 3.0, 0.0]])
    np.testing.assert_allclose(m, [[0.0, 0.0, -0.75]])
    assert readout.overstretched(np.array([[0.01, -0.2]]), np.array([[0.001]]), 0.1, 0.005).tolist() == [True]
    assert readout.overstretched(np.array([[0.01]]), np.array([[0.001]]), 0.1, 0.005).tolist() == [False]
