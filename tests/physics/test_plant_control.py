"""The paper's claims in physics (standard law with mocap grippers), determinism, divergence."""

import logging

import numpy as np
import pytest

from deformbench import control, physics, shape
from deformbench.config.topology import ring_length
from deformbench.control.orientation import OrientationLaw
from deformbench.env import ControllerPolicy, Environment, Task
from deformbench.errors import Diverged
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec, log


def arc(span: float, s: np.ndarray) -> np.ndarray:
    """Points at arc lengths s of a unit-length rod bent into an arc turning by ``span`` rad."""
    R = 1.0 / span
    a = s / R
    return np.column_stack([R * np.sin(a), R * (1 - np.cos(a))])


def bent_rod(actuation="mocap", gain=0.0) -> SceneSpec:
    """A soft 1 m rod that starts bent (an arc turning 3 rad): the standard law can then reach an
    arc turning 1 rad without stretching it (from a straight start it cannot, see docs/design.md). It
    shrinks the team, so the spans buckle: soft (E = 1e5 Pa) keeps the buckling loads small.
    Inextensible edges: with E A from the material the spans take their 0.5 N loads as about
    1 % of compression (strain = N / E A, the same at any E), which is physics, not a slip."""
    s = np.linspace(-0.5, 0.5, 21)
    obj = ObjectSpec(kind="rod", vertices=21, young=1e5, start={"points": np.asarray(arc(3.0, s)).tolist()},
                     stretch="inextensible", radius=0.01)
    return SceneSpec(object=obj, robots=4, grippers=GripperSpec(actuation=actuation)), gain


def run_standard(scene: tuple[SceneSpec, float], steps: int, every: int = 5):
    """The standard law on the plant through the environment, eq. 31 with gain k_a when > 0;
    the fit at every controller period."""
    spec, gain = scene
    plant = physics.MujocoPlant(physics.build(spec))
    c = arc(1.0, np.linspace(-0.5, 0.5, 4))
    law = OrientationLaw(gain) if gain > 0 else None
    env = Environment(plant, Task(None, orientation=law), control_every=every, steps=steps)
    policy = ControllerPolicy(control.Standard(c, gain=1.0))
    fits = []
    timestep = env.reset()
    while not timestep.last():
        fits.append(shape.fit(plant.positions(), c))
        timestep = env.step(policy(timestep))
    return plant, fits


def test_standard_law_keeps_centroid_and_H_and_decreases_gamma_in_physics():
    plant, fits = run_standard(bent_rod(gain=2.0), 1000)  # 2 s, controller at 100 Hz
    H = np.array([f.H for f in fits])
    q_o = np.array([f.q_o for f in fits])
    gamma = np.array([f.gamma for f in fits])
    assert np.abs(H - H[0]).max() < 1e-12  # mocap grippers: explicit Euler, exact to rounding
    assert np.abs(q_o - q_o[0]).max() < 1e-12
    assert np.all(np.diff(gamma) < 0)
    assert gamma[-1] == pytest.approx(gamma[0] * (1 - 0.01) ** (2 * (len(gamma) - 1)), rel=1e-6)
    assert plant.grasp_error().max() < 5e-4  # the object follows
    assert np.abs(plant.strain()).max() < 1e-3  # and is not over-stretched


def test_standard_law_with_position_grippers_stays_close_to_the_claims():
    plant, fits = run_standard(bent_rod(actuation="position"), 500)
    H = np.array([f.H for f in fits])
    gamma = np.array([f.gamma for f in fits])
    assert np.abs(H - H[0]).max() < 5e-3 * np.abs(H[0]).max()  # servo compliance only
    euler = gamma[0] * (1 - 0.01) ** (2 * (len(gamma) - 1))  # the mocap (exact) value
    assert gamma[-1] == pytest.approx(euler, rel=0.05)


@pytest.mark.parametrize("actuation", ["mocap", "position"])
def test_physics_runs_are_deterministic(actuation):
    a, _ = run_standard(bent_rod(actuation, gain=2.0), 200)
    b, _ = run_standard(bent_rod(actuation, gain=2.0), 200)
    assert np.array_equal(a.vertices(), b.vertices())
    assert np.array_equal(a.grasp_force(), b.grasp_force())
    assert np.array_equal(a.angles(), b.angles())


@pytest.mark.parametrize("gravity", [0.0, -9.81])
def test_save_and_restore_repeat_a_run_bit_for_bit(gravity):
    spec = SceneSpec(object=ObjectSpec(kind="rod", vertices=15, length=0.7, radius=0.01, young=1e7), robots=3,
                     gravity=(0.0, 0.0, gravity))
    plant = physics.MujocoPlant(physics.build(spec))
    # planar: x/y slides, no twist; hanging: 3D slides and the twist frames in mjData.plastic
    assert (plant.model.nplastic > 0) == (gravity != 0)
    commands = [np.sin(0.3 * k + np.arange(6)).reshape(3, 2) * 0.05 for k in range(20)]

    def drive():
        for v in commands:
            plant.apply(v, v[:, 0] * 10.0)
            for _ in range(5):
                plant.step()
        return plant.vertices(), plant.data.plastic.copy(), plant.angles()

    drive()
    snap = plant.save()
    first = drive()
    plant.restore(snap)
    second = drive()
    for x, y in zip(first, second):
        assert np.array_equal(x, y)
    plant.reset()
    np.testing.assert_array_equal(plant.vertices(), plant.scene.rest)


def test_bad_physics_raises_diverged_and_warnings_go_to_the_logger(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    plant = physics.MujocoPlant(physics.build(SceneSpec(object=ObjectSpec(kind="rod", vertices=11,
                                                                          length=0.5, radius=0.01, young=1e7))))
    before = log.total()
    plant.step()
    plant.data.qvel[3] = np.nan  # a broken state: MuJoCo warns of a bad qvel
    with caplog.at_level(logging.WARNING, logger="deformbench.mujoco"):
        with pytest.raises(Diverged, match="MuJoCo found the simulation unstable"):
            plant.step()
    assert log.total() > before
    assert any("QVEL" in r.getMessage() for r in caplog.records)
    assert "mjWARN_BADQVEL" in plant.warnings()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_eq31_turns_rod_grippers_to_the_chain_directions():
    plant, _ = run_standard(bent_rod(gain=5.0), 1000)
    law = OrientationLaw(5.0)
    for _ in range(100):  # hold still for 1 s: eq. 31 alone, updated at 100 Hz
        plant.apply(np.zeros((4, 2)), law(plant.positions(), plant.angles()))
        for _ in range(5):
            plant.step()
    error = np.angle(np.exp(1j * (control.desired_orientations(plant.positions()) - plant.angles())))
    assert np.degrees(np.abs(error)).max() < 0.1


@pytest.mark.parametrize("kind", ["ring", "sheet"])
def test_eq31_on_closed_objects_keeps_the_initial_angles_under_translation(kind):
    obj = (ObjectSpec(kind="ring", vertices=16, length=ring_length(0.15, 16), radius=0.01, young=1e7) if kind == "ring"
           else ObjectSpec(kind="sheet", vertices=5, length=0.4, young=1e5, radius=0.01))
    plant = physics.MujocoPlant(physics.build(SceneSpec(object=obj)))
    theta = plant.angles()
    law = OrientationLaw(3.0, closed=True)
    law.reset(plant.positions(), theta)
    for _ in range(50):  # carry the object without deforming it
        plant.apply(np.tile([0.1, 0.05], (4, 1)), law(plant.positions(), plant.angles()))
        for _ in range(5):
            plant.step()
    np.testing.assert_allclose(plant.angles(), theta, atol=1e-9)


def test_divergence_is_read_from_the_models_own_counters(monkeypatch):
    """Another library replacing MuJoCo's warning callback must not hide a divergence: the plant
    reads its own MjData's counters."""
    import mujoco

    plant = physics.MujocoPlant(physics.build(SceneSpec(object=ObjectSpec(kind="rod", vertices=11,
                                                                          length=0.5, radius=0.01, young=1e7))))
    mujoco.set_mju_user_warning(lambda message: None)  # silences deformbench's route
    try:
        plant.step()
        plant.data.qvel[3] = np.nan
        with pytest.raises(Diverged, match="MuJoCo found the simulation unstable"):
            plant.step()
    finally:
        log.install()
