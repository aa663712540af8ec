"""Plain helpers the tests import (``from tests.support import ...``): seeds split between the
fast and the slow suite, the xdist group of the process-pool tests, random team configurations
for the property tests, small experiment files, the CLI-refusal check and the process-tree probes
of the fault tests. Fixtures live in conftest.py."""

from __future__ import annotations

from contextlib import suppress
from pathlib import Path

import numpy as np
import pytest

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"

#: A small physics experiment: four mocap grippers on a 16-vertex rod bent to a U, 1 s.
ROD_SCENE = """\
simulator: mujoco
duration: 1.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[0, 0], [0, 1], [1, 1], [1, 0]]}
controller: {gain: 1.5}
object: {kind: rod, vertices: 16, start: {arc_deg: 90}}
record: {every: 0.02}
"""

#: For the fast tests that start a LocalBackend pool of two workers: the first pool of a process
#: starts its forkserver, which imports backends.PRELOAD (MuJoCo, matplotlib, the run modules:
#: ~2 s of CPU). Under ``--dist loadgroup`` these tests share one xdist worker, so one forkserver.
FORKSERVER = pytest.mark.xdist_group("forkserver")


def seeds(count: int, fast: int) -> list:
    """Seeds 0..count-1 as pytest parameters, those from ``fast`` on marked slow: the fast suite
    runs the first ``fast`` and `make test-slow` the rest, so CI still runs all ``count``."""
    return [pytest.param(seed, marks=pytest.mark.slow if seed >= fast else ()) for seed in range(count)]


def random_rotation(rng: np.random.Generator, dim: int) -> np.ndarray:
    """A uniformly random proper rotation, (dim, dim)."""
    Q, R = np.linalg.qr(rng.normal(size=(dim, dim)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_team(rng: np.random.Generator, n: int, dim: int = 2, spread: float = 1.0) -> np.ndarray:
    """(n, dim) points, scattered with a random offset."""
    return rng.normal(size=(n, dim)) * spread + rng.uniform(-5, 5, size=dim)


def random_similarity_image(rng, c, *, scale_range=(0.1, 10.0)):
    """(q, s, R, t): q = s R c + t for a random proper similarity."""
    dim = c.shape[1]
    s = rng.uniform(*scale_range)
    R = random_rotation(rng, dim)
    t = rng.uniform(-10, 10, size=dim)
    return c @ (s * R).T + t, s, R, t


def team_file(*, duration: float = 2.0, sides: int = 5, noise: str | None = None,
              record: float | None = None) -> str:
    """YAML text of a small kinematic experiment: a regular ``sides``-gon team from a random
    start, dt = 0.01 s; ``noise`` a YAML mapping for the noise section, ``record`` record.every."""
    text = (f"duration: {duration}\ndt: 0.01\nteam:\n  shape: {{polygon: {{sides: {sides}}}}}\n"
            "  initial: {random: {spread: 2.0}}\n")
    if noise is not None:
        text += f"noise: {noise}\n"
    if record is not None:
        text += f"record: {{every: {record}}}\n"
    return text


def write(tmp_path: Path, text: str, name: str = "exp.yaml") -> Path:
    """An experiment file ``name`` holding ``text`` in ``tmp_path``."""
    path = tmp_path / name
    path.write_text(text)
    return path


def shortened(name: str, factor: float = 0.5, sets=()):
    """A shipped experiment with its duration and phase end times scaled by ``factor``.

    ``sets`` are ``--set`` expressions applied after the scaling.
    """
    from deformbench import config

    raw = config.scale_times(config.read(EXPERIMENTS / f"{name}.yaml"), factor)
    raw.setdefault("name", name)
    return config.validate(raw, name, [config.overrides.parse(s) for s in sets])


def invalid(raw: dict) -> str:
    """The message of the ConfigError that validating the raw experiment ``raw`` must raise."""
    import pytest

    from deformbench import config

    with pytest.raises(config.ConfigError) as info:
        config.validate(raw)
    return str(info.value)


def refused(capsys, *argv, fragments=()) -> str:
    """Run the CLI: exit 2 and one line on stderr without a traceback, holding ``fragments``."""
    from deformbench import cli

    status = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("deformbench: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def family(pid: int) -> set[int]:
    """The descendants of process ``pid`` (Linux /proc)."""
    found, todo = set(), [pid]
    while todo:
        for children in Path(f"/proc/{todo.pop()}/task").glob("*/children"):
            with suppress(OSError):  # it ended meanwhile
                kids = {int(k) for k in children.read_text().split()} - found
                found |= kids
                todo += kids
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie has ended: only its parent's wait is missing)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def arc_markers(frames: int = 4, count: int = 13, radius: float = 0.3, angle: float = 2.5) -> np.ndarray:
    """(frames, count, 3) markers evenly spaced by angle on a circle arc of ``radius`` and ``angle``
    (radians) in a vertical plane, z up, the arc moved 0.01 m along x a frame: a recording's markers
    of known length ``radius * angle``."""
    a = np.linspace(0.0, angle, count)
    arc = np.stack([radius * np.cos(a), np.zeros(count), 0.5 + radius * np.sin(a)], axis=1)
    return arc + 0.01 * np.arange(frames)[:, None, None] * np.array([1.0, 0.0, 0.0])


def deform_pickle(markers: np.ndarray) -> bytes:
    """The bytes of a DEFORM-format recording of ``markers`` (T, M, 3): a pickled plain nested
    list of T frames x 3 coordinates x M markers."""
    import pickle

    return pickle.dumps(np.asarray(markers).transpose(0, 2, 1).tolist())


def synthetic_poses(length: float, duration: float):
    """Known end poses at 100 Hz: the ends of a straight cable of ``length`` m move in, sideways
    and up while their tangents turn up by 0.8 rad/s, the grippers' frames the replay's own
    (:func:`deformbench.replay.gripper_trajectory`: tangent frames, the last flipped)."""
    from deformbench import replay
    from deformbench.recordings.geometry import tangent_frames
    from deformbench.recordings.trajectory import PoseTrajectory

    t = np.arange(0.0, duration + 1e-9, 0.01)
    a = 0.8 * t
    zero = np.zeros_like(t)
    inward = [np.stack([np.cos(a), zero, np.sin(a)], 1), np.stack([-np.cos(a), zero, np.sin(a)], 1)]
    position = np.stack([np.stack([-length / 2 + 0.1 * t, 0.05 * t, 0.305 + zero], 1),
                         np.stack([length / 2 - 0.1 * t, zero, 0.305 + 0.05 * t], 1)], axis=1)
    rotation = np.stack([tangent_frames(inward[0]), tangent_frames(inward[1]) @ replay.FLIP], axis=1)
    return PoseTrajectory(t=t, position=position, rotation=rotation, source="generating")


def synthetic_recording(folder: Path, vertices: int, length: float, duration: float, obj: dict | None = None,
                        name: str = "synthetic.npz"):
    """The run of a cable of ``vertices`` and ``length`` m (no floor, gravity on; the object keys
    ``obj`` over the defaults) driven by :func:`synthetic_poses`, and the recording of its
    markers, written to ``folder / name``: one per vertex, the held pairs the grippers' origins
    and their grasp points (origin + R (+-h, 0, 0)), the cable's straight rest at t = 0."""
    from deformbench import config, quaternion, recordings, runner
    from deformbench.recordings import trajectory

    trajectory.write(synthetic_poses(length, duration), folder / "poses.npz")
    raw = {"name": "gen", "simulator": "mujoco", "duration": duration, "dt": 0.002, "control_dt": 0.01,
           "team": {"shape": {"points": [[-1, 0, 0], [1, 0, 0]]}, "trajectory": str(folder / "poses.npz")},
           "controller": {"law": "deformation", "gain": 1.0}, "floor": {"enabled": False},
           "grippers": {"actuation": "mocap", "orientation_gain": 0.0},
           "object": {"kind": "cable", "length": length, "vertices": vertices, **(obj or {})},
           "record": {"every": 0.01}}
    data = runner.execute(config.validate(raw)).data
    h = length / (vertices - 1)
    R = quaternion.to_matrix(data["orientation"])
    markers = data["object"].copy()
    markers[:, [0, -1]] = data["q"]
    markers[:, 1] = data["q"][:, 0] + h * R[:, 0, :, 0]
    markers[:, -2] = data["q"][:, 1] - h * R[:, 1, :, 0]
    rec = recordings.Recording(t=data["t"], markers=markers, held=recordings.ends(vertices), rate=100.0,
                               source=str(folder / name))
    recordings.write(rec, folder / name)
    return data, rec


def barrier_rates(f, q, v, u, t: float, tau: float = 1e-6):
    """(the rows' dh/dt under the accelerations u (N, d), b - gamma h - lhs(u) with gamma = 2, the
    barrier filter ``f``'s own; a central difference of h along the exact double-integrator motion
    under u, obstacles moving): both (rows,), for a BarrierFilter at positions q, velocities v, time t."""
    from deformbench.dynamics import double_integrator_step

    bars = f.evaluate(q, v, t)
    h = []
    for step in (tau, -tau):
        qq, vv = q.copy(), v.copy()
        double_integrator_step(qq, vv, u, step)
        h.append(f.evaluate(qq, vv, t + step).h)
    return bars.b - 2.0 * bars.h - bars.lhs(u), (h[0] - h[1]) / (2 * tau)


def free_plant(raw: dict):
    """The MuJoCo plant of the experiment ``raw`` (a mapping, not changed) with its grasps and the
    object's contacts switched off: each gripper or base moves free of the object."""
    import copy

    import mujoco

    from deformbench import config, physics

    raw = copy.deepcopy(raw)
    raw["object"]["contact"] = False
    plant = physics.plant(physics.build(config.validate(raw).scene_spec()))
    plant.data.eq_active[:] = 0
    mujoco.mj_forward(plant.model, plant.data)
    return plant
