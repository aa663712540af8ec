"""Scenes compile for every object kind and actuation mode, and start where the spec says."""

import dataclasses
import pickle

import mujoco
import numpy as np
import pytest

from deformbench import physics
from deformbench.config.topology import ring_length
from deformbench.physics import Floor, GripperSpec, ObjectSpec, SceneSpec
from deformbench.physics import scene as names


def small(kind: str, actuation: str = "mocap", **scene) -> SceneSpec:
    obj = {"rod": ObjectSpec(kind="rod", vertices=13, length=0.6, radius=0.01, young=1e7),
           "ring": ObjectSpec(kind="ring", vertices=16, length=ring_length(0.15, 16), radius=0.01, young=1e7),
           "sheet": ObjectSpec(kind="sheet", vertices=5, length=0.4, young=1e5, radius=0.01)}[kind]
    return SceneSpec(object=obj, grippers=GripperSpec(actuation=actuation), **scene)


@pytest.mark.parametrize("actuation", ["mocap", "position"])
@pytest.mark.parametrize("kind", ["rod", "ring", "sheet"])
def test_scene_compiles_and_starts_at_the_grasp_points(kind, actuation):
    plant = physics.MujocoPlant(physics.build(small(kind, actuation)))
    m = plant.model
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert np.all(m.opt.gravity == 0)
    assert m.nmocap == (8 if actuation == "mocap" else 4)  # grippers + ghosts
    assert m.nu == (0 if actuation == "mocap" else 24)
    rest = plant.scene.rest
    np.testing.assert_allclose(plant.vertices(), rest, atol=1e-12)
    np.testing.assert_allclose(plant.positions(), rest[list(plant.scene.grasp), :2], atol=1e-12)
    flex_bits = (m.flex_contype[0], m.flex_conaffinity[0])
    assert flex_bits == names.FLEX_BITS and m.flex_selfcollide[0] != mujoco.mjtFlexSelf.mjFLEXSELF_NONE
    for i in range(4):  # the jaws touch the object only (never the floor or each other)
        body = m.body(f"gripper_{i}").id
        geoms = [g for g in range(m.ngeom) if m.body_rootid[m.geom_bodyid[g]] == m.body_rootid[body]]
        jaws = [g for g in geoms if "_pad_" in m.geom(g).name]
        assert len(jaws) == (0 if kind == "sheet" else 2)
        assert all((m.geom_contype[g], m.geom_conaffinity[g]) == names.JAW_BITS for g in jaws)
        assert all(m.geom_contype[g] == m.geom_conaffinity[g] == 0 for g in set(geoms) - set(jaws))
    for _ in range(20):
        plant.step()
    assert plant.grasp_error().max() < 1e-6
    assert plant.warnings() == {}


def test_floor_scene_locks_the_rod_twist_and_uses_the_elliptic_cone():
    plant = physics.MujocoPlant(physics.build(small("rod", floor=Floor(friction=0.8))))
    m = plant.model
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.gravity[2] == pytest.approx(-9.81)
    twist = [j for j in range(m.njnt) if m.joint(j).name.startswith("object_twist")]
    locked = {int(m.eq_obj1id[e]) for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT}
    assert len(twist) == 12 and locked == set(twist)
    plant.apply(np.zeros((4, 2)))
    for _ in range(150):
        plant.step()
    weight = 0.1 * 9.81  # the object's weight, N
    floor = plant.floor_force()
    lift = floor[2] + plant.grasp_wrench()[0][:, 2].sum()
    assert lift == pytest.approx(weight, rel=1e-3)  # floor and grippers carry the rod
    assert floor[2] > 0.02 * weight  # the floor pushes up on the sagging spans


def test_start_shape_places_vertices_and_grippers():
    a = np.linspace(-0.3, 0.3, 13) / 0.3  # an arc of radius 0.3 and the rod's length
    start = np.column_stack([0.3 * np.sin(a), 0.3 * (1 - np.cos(a))])
    rod = ObjectSpec(kind="rod", vertices=13, length=0.6, start={"points": start.tolist()}, radius=0.01, young=1e7)
    spec = SceneSpec(object=rod)
    plant = physics.MujocoPlant(physics.build(spec))
    np.testing.assert_allclose(plant.vertices()[:, :2], start, atol=1e-12)
    np.testing.assert_allclose(plant.positions(), start[list(plant.scene.grasp)], atol=1e-12)
    e = plant.scene.edges
    d = start[e[:, 1]] - start[e[:, 0]]
    np.testing.assert_allclose(plant.angles(), np.arctan2(d[:, 1], d[:, 0]), atol=1e-12)


def test_the_package_docstring_example_runs():
    doc = physics.__doc__
    block = doc.split("::\n\n", 1)[1].split("\n\n``", 1)[0]
    namespace: dict = {}
    exec("\n".join(line[4:] for line in block.splitlines()), namespace)
    assert namespace["force"].shape == (4, 2) and np.all(np.isfinite(namespace["force"]))
    assert namespace["worst"] < physics.STRAIN_LIMIT["rod"]
    assert set(namespace["row"]) >= {"theta", "grasp_force", "object", "render_state"}


def model_bytes(m: mujoco.MjModel) -> bytes:
    buf = np.zeros(mujoco.mj_sizeModel(m), dtype=np.uint8)
    mujoco.mj_saveModel(m, None, buf)
    return buf.tobytes()


@pytest.mark.parametrize("kind", ["rod", "ring", "sheet"])
def test_a_scene_compiles_from_its_specs_xml_to_the_model_its_tree_compiles_to(kind, monkeypatch):
    """The XML of a spec is made once per spec in a process: later scenes of an equal spec
    build no MJCF tree, and every path gives the same model, byte for byte (MJB)."""
    spec = small(kind, "position", ghosts=True, floor=Floor() if kind == "rod" else None)
    tree = physics.build(spec)
    tree.mjcf.find("body", "gripper_0")  # the tree handed out: compile() writes its XML
    from_tree = model_bytes(tree.compile())
    physics.build(spec).compile()  # makes (or finds) the spec's XML
    monkeypatch.setattr(names, "_tree", lambda scene: pytest.fail("an MJCF tree was built"))
    equal = SceneSpec(**{f.name: getattr(spec, f.name) for f in dataclasses.fields(spec)})  # another object
    assert model_bytes(physics.build(equal).compile()) == from_tree


def test_an_edited_tree_compiles_with_its_edits():
    spec = small("rod")
    physics.build(spec).compile()  # the spec's XML, cached
    scene = physics.build(spec)
    scene.mjcf.option.timestep = 0.0005  # edited after build, before compile
    assert scene.compile().opt.timestep == 0.0005
    assert physics.build(spec).compile().opt.timestep == spec.dt  # the cached XML is the spec's


def test_a_spec_that_does_not_pickle_still_compiles(monkeypatch):
    spec = small("ring")
    expected = model_bytes(physics.build(spec).compile())

    def refuse(*args, **kwargs):
        raise pickle.PicklingError("a user's object")

    monkeypatch.setattr(names.pickle, "dumps", refuse)
    assert model_bytes(physics.build(spec).compile()) == expected
