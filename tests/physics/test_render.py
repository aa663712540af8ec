"""Off-screen video: frames are not blank, read back, and a re-render from recorded states is exact."""

import numpy as np
import pytest

from deformbench import physics
from deformbench.physics import ObjectSpec, SceneSpec, render

STATUS = render.available()
pytestmark = pytest.mark.skipif(not STATUS.available, reason=STATUS.reason)

SPEC = SceneSpec(object=ObjectSpec(kind="rod", vertices=15, length=0.6, radius=0.01, young=1e7), robots=3,
                 width=160, height=120)


def recorded_run(frames=8, every=10):
    """Drive the rod, render live every ``every`` steps, record what a re-render needs."""
    plant = physics.MujocoPlant(physics.build(SPEC))
    states, forces, live = [], [], []
    with render.Renderer(plant.model, SPEC.width, SPEC.height, force_scale=0.05) as r:
        plant.apply(np.array([[0.0, 0.2], [0.0, 0.0], [0.0, -0.2]]), [0.5, 0.0, -0.5])
        for k in range(frames * every):
            plant.step()
            if k % every == every - 1:
                plant.set_ghosts(plant.positions() + [0.0, 0.05])
                states.append(plant.render_state())
                forces.append(plant.grasp_force())
                live.append(r.frame(states[-1], forces[-1]))
    return plant, np.array(states), np.array(forces), np.array(live)


@pytest.mark.slow  # a video; fast: tests/physics/test_render3d.py's frames
def test_video_frames_are_not_blank_and_read_back(tmp_path):
    _, _, _, live = recorded_run()
    assert live.shape == (8, 120, 160, 3) and live.dtype == np.uint8
    assert live.std() > 10  # an image, not a flat colour
    object_red = (live[..., 0] > 150) & (live[..., 1] < 120) & (live[..., 2] < 100)
    assert object_red.sum(axis=(1, 2)).min() > 20  # the orange object is in every frame
    assert not np.array_equal(live[0], live[-1])  # and it moves
    path = render.write_video(tmp_path / "video.mp4", live, fps=10)
    back = render.read_video(path)
    assert back.shape == live.shape
    assert np.abs(back.astype(int) - live).mean() < 6  # lossy H.264, same picture


@pytest.mark.slow  # a video rerendered from recorded states
def test_rerender_from_recorded_states_equals_the_original_frames(tmp_path):
    plant, states, forces, live = recorded_run()
    model = physics.build(SPEC).compile()  # a fresh model, as `deformbench render` would build
    with render.Renderer(model, SPEC.width, SPEC.height, force_scale=0.05) as r:
        again = np.array([r.frame(s, f) for s, f in zip(states, forces)])
    assert np.array_equal(again, live)
    a = render.rerender(model, states, tmp_path / "a.mp4", 10, forces=forces, width=160,
                        height=120, force_scale=0.05)
    b = render.write_video(tmp_path / "b.mp4", live, fps=10)
    assert np.array_equal(render.read_video(a), render.read_video(b))
    assert states.shape[1] == plant.render_state().size


@pytest.mark.slow  # two GL contexts
def test_anti_aliasing_smooths_only_edges_and_leaves_the_model_as_it_was():
    plant = physics.MujocoPlant(physics.build(SPEC))
    given = plant.model.vis.quality.offsamples
    state = plant.render_state()
    frames = {}
    for samples in (0, 4):
        with render.Renderer(plant.model, SPEC.width, SPEC.height, samples=samples) as r:
            frames[samples] = r.frame(state).astype(int)
        assert plant.model.vis.quality.offsamples == given
    changed = np.any(frames[0] != frames[4], axis=-1)
    assert changed.any()  # the option reaches the GL context
    # only the pixels along edges (the rod, the grippers, the floor's grid lines) change
    assert changed.mean() < 0.2
    assert np.abs(frames[0] - frames[4]).mean() < 2.0
