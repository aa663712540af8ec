"""The MuJoCo testbed as the runner drives it: plant, per-sample physics records, video.

:func:`recording` gives the runner's recording of a :class:`~deformbench.physics.MujocoPlant`
(planar) or :class:`~deformbench.physics.SpatialPlant` (3D):
a sampler that stores the plant's readouts in the timeseries and the step that
derives the rest after the loop; :func:`render` writes video.mp4 from the recorded render
states (the keys of :func:`shapes`), so a live run and ``deformbench render RUN_DIR`` produce
the same frames. These are the hooks of the mujoco simulator's entry
(:mod:`deformbench.sim.mujoco`).

The keys a physics run adds, their shapes and meanings are declared in
:mod:`deformbench.timeseries` (``when``: physics, planar physics, 3D physics, ...).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from deformbench import timeseries
from deformbench.config import MujocoConfig
from deformbench.measures import ObjectMeasure
from deformbench.recorder import Recorder, blocks
from deformbench.shape import Shape

__all__ = ["extras", "recording", "render", "shapes"]

_LOG = logging.getLogger("deformbench.physics")


def recording(plant, shape: Shape, recorder: Recorder):
    """(sample, derive) of a physics run on ``plant`` toward the desired ``shape``.

    ``sample(row)`` copies the plant's :meth:`~deformbench.physics.MujocoPlant.raw` state (gathers
    only) into the recorder's row; ``derive(rows)``, after the loop, fills the derived keys
    (vertices, angles, forces, strain, grasp errors) of the first ``rows`` rows at once, the
    object's measures (gamma_obj against its rest shape, its boundary's self-intersections:
    :class:`~deformbench.measures.ObjectMeasure`), and the ghost markers: the desired shape
    H c_io + q_o of each recorded q, also written into the render states so that the video
    shows them.
    """
    raw = plant.raw()
    derived = plant.readouts(raw)
    stored = {k: v for k, v in raw.items() if k not in plant.RAW_ONLY} | {"ghost": plant.positions()}
    arrays = {k: recorder.add(k, v.shape, v.dtype) for k, v in (stored | derived).items()}
    arrays |= {k: np.empty((recorder.capacity, *raw[k].shape)) for k in plant.RAW_ONLY}
    measure = ObjectMeasure(plant.rest_vertices(), *plant.boundary(), planar=plant.scene.spec.planar)
    arrays |= {k: recorder.add(k) for k in measure.KEYS}

    def sample(row: int) -> None:
        for key, value in plant.raw().items():
            arrays[key][row] = value

    def derive(rows: int) -> None:
        for block in blocks(rows):  # a block of rows at a time: the temporaries stay small
            for key, value in plant.readouts({k: arrays[k][block] for k in raw}).items():
                arrays[key][block] = value
            for key, value in measure(arrays["object"][block]).items():
                arrays[key][block] = value
            ghost = shape.fit_rows(recorder["q"][block]).destination
            arrays["ghost"][block] = ghost
            if plant.ghost_columns is not None:
                arrays["render_state"][block, plant.ghost_columns] = ghost

    return sample, derive


def extras(plant, warnings) -> dict:
    """summary.json keys of a physics run: its MuJoCo warnings (``warnings``, the run's
    :class:`~deformbench.physics.log.Tally`: the simulation-warning counters by kind, and the
    messages MuJoCo printed, compile-time and step-time, with the first; all of them are in
    the run folder's run.log), and the edges' effective axial stiffness E A (N; null for the
    sheet) with whether the time step clamped it."""
    spec = plant.scene.spec
    edge = spec.edge_spring
    if edge is not None and edge.clamped:
        _LOG.warning("object: the step cannot hold the material's E A = %.4g N; the edges were "
                     "clamped to the stiffest it allows, E A = %.4g N (summary.json "
                     "axial_stiffness): lower dt to reach the material's",
                     edge.requested * spec.object.spacing, spec.axial_stiffness)
    return warnings.summary() | {"axial_stiffness": spec.axial_stiffness,
                                 "axial_stiffness_clamped": None if edge is None else edge.clamped}


def shapes(config: MujocoConfig) -> dict[str, tuple]:
    """The timeseries keys :func:`render` reads and their shapes (None: the samples axis T,
    :func:`deformbench.timeseries.shapes`): t, render_state and, when the video draws forces,
    grasp_force."""
    return timeseries.shapes(config, ("t", "render_state", "grasp_force") if config.render.forces
                             else ("t", "render_state"))


def render(config: MujocoConfig, data: dict[str, np.ndarray], path: Path) -> str:
    """Write the video of a recorded physics run to ``path``; returns a one-line report.

    ``data`` holds the keys of :func:`shapes` (check a run folder's with
    :func:`deformbench.rundir.check_arrays` first): :func:`deformbench.physics.render.run_video`
    of the run's scene, with the grasp-force arrows when render.forces.
    """
    from deformbench.physics import build
    from deformbench.physics import render as video

    r = config.render
    return video.run_video(lambda: build(config.scene_spec()).compile(), data["t"], data["render_state"], path, r,
                           camera=r.chosen(config.spatial), forces=data["grasp_force"] if r.forces else None)
