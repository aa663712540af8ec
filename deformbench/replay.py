"""Replay recorded ropes in the MuJoCo testbed and score the simulation against them
(``deformbench replay``, docs/recordings.md "Replay"; issue 24).

Each recording (:mod:`deformbench.recordings`, held by its two ends) becomes an experiment
(:func:`experiment`): a 3D cable of frame 0's length (the spline's), starting on frame 0's
spline (``object.start.polyline``, optionally with the markers' velocity at frame 0), held by two
mocap grippers that follow the recorded ends (``team.trajectory``, :func:`gripper_trajectory`):
each gripper's origin on its end's outer marker, its tangent from the held pair. Gravity is on;
there is no floor (``--set floor.enabled=true`` adds one). The controller's commands move
nothing (the trajectory drives the grippers).

Several recordings are points of the sweep engine (:func:`deformbench.sweep.engine.run_point`
on a :mod:`~deformbench.sweep.backends` backend: local processes or Dask), which run in memory
and come back here; this process writes every folder::

    OUT/<name>/    a run folder: config.yaml, timeseries.npz, summary.json (the run's keys plus
                   the replay's, :data:`SUMMARY_KEYS`), figure.png (:func:`figure`),
                   trajectory.npz (the grippers' input), replay.npz (:data:`deformbench.timeseries.REPLAY`)
                   and, with --video, video.mp4 (:func:`video`: the recorded markers as ghost spheres)
    OUT/table.md   one row per recording and their mean (:func:`table`)

Workers read each point's trajectory.npz from OUT: Dask workers on other hosts need OUT on a
shared file system.

The simulated cable is read at the markers' frame-0 normalised arc lengths (markers sit on the
material), linearly between its vertices (:func:`sample`).
"""

from __future__ import annotations

import dataclasses
import io
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deformbench import config, figures, recordings, rundir, runner
from deformbench.config import ConfigError
from deformbench.config.errors import located
from deformbench.config.loader import parse_overrides
from deformbench.config.overrides import apply
from deformbench.errors import RecordingError, Status
from deformbench.recordings import baselines, trajectory
from deformbench.recordings.trajectory import PoseTrajectory
from deformbench.sweep import engine
from deformbench.sweep.backends import Backend

__all__ = ["CURVE_PER", "FLIP", "MAX_STEP", "SET_BY_REPLAY", "SUMMARY_KEYS", "TABLE", "Replay", "check_held",
           "execute", "experiment", "figure", "gripper_trajectory", "object_section", "plan", "run", "sample", "scores",
           "simulated", "table", "video", "write"]

#: Spline points per marker piece of the start polyline (its length is the spline's within
#: 1e-5 on DEFORM's spacing).
CURVE_PER = 16
#: The coarsest physics step, s: the step is the recording's period divided into whole steps
#: of at most this (5 steps a frame at 100 Hz). On DLO1's 14 eval files with the default
#: material, 0.005 s (--set dt=0.005) runs the loop about 1.4 times as fast but moves the
#: free-marker error by up to 18 mm (file 67: 130.5 -> 148.3 mm; the mean 72.1 -> 73.5 mm).
MAX_STEP = 0.002
#: The object keys the recording sets (refused in --object's section).
SET_BY_REPLAY = ("kind", "length", "start")
#: The half turn about z from the first held end's tangent frame to the last gripper's rest
#: frame: the last gripper's x axis points out of the cable at rest, its end's tangent into it.
FLIP = np.diag([-1.0, -1.0, 1.0])
#: The replay's summary.json keys (beside the run's): mean and max Euclidean error of the free
#: markers, mm; DEFORM's L1 over all markers, m; the two baselines' free-marker means, mm.
SUMMARY_KEYS = ("error_mean_mm", "error_max_mm", "l1_m", "baseline_straight_mm", "baseline_rigid_mm")
TABLE = "table.md"
TRAJECTORY, ARRAYS = "trajectory.npz", "replay.npz"


@dataclass(frozen=True, eq=False)
class Replay:
    """One planned replay: the recording, its run folder and its experiment (resolved, plain
    data: what a worker validates and runs)."""

    name: str
    recording: recordings.Recording
    folder: Path
    config: dict
    trajectory: PoseTrajectory


def check_held(rec: recordings.Recording) -> None:
    """RecordingError unless ``rec`` is held by its two ends: pairs (0, 1) and (M-1, M-2)."""
    M = rec.count
    if sorted(rec.held) != sorted(((0, 1), (M - 1, M - 2))):
        raise RecordingError(f"{rec.source}: the replay holds the rope by its two ends, the held pairs (0, 1) and "
                             f"({M - 1}, {M - 2}); this recording holds {', '.join(map(str, rec.held))} (give the "
                             "held pairs of the ends, or trim the markers)")


def gripper_trajectory(rec: recordings.Recording, source: str) -> PoseTrajectory:
    """The two grippers' poses in every frame: gripper 0 on marker 0, the last on marker M-1;
    their rotations since the cable's straight rest (:func:`recordings.end_poses` frames, the
    last turned by :data:`FLIP`). Times from the first frame's."""
    M = rec.count
    held = ((0, 1), (M - 1, M - 2))
    _, frames = recordings.end_poses(rec.markers, held)
    position = rec.markers[:, [0, M - 1]]
    rotation = np.stack([frames[0], frames[1] @ FLIP], axis=1)
    return PoseTrajectory(t=rec.t - rec.t[0], position=position, rotation=rotation, source=source)


def _start(rec: recordings.Recording, velocity: bool) -> tuple[dict, float]:
    """object.start from frame 0 (the spline's points, their velocities when ``velocity``) and
    the polyline's length, m."""
    points = recordings.curve(rec.markers[:1], CURVE_PER)[0]
    start = {"polyline": points.tolist()}
    if velocity:
        v = recordings.velocities(rec.t, rec.markers)[0]  # (M, 3), frames 0 and 1
        s = (np.arange(CURVE_PER) / CURVE_PER)[None, :, None]
        along = ((1 - s) * v[:-1, None] + s * v[1:, None]).reshape(-1, 3)
        start["velocity"] = np.vstack([along, v[-1:]]).tolist()
    return start, float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def experiment(rec: recordings.Recording, track: str | None, obj: dict | None = None,
               velocity: bool = False) -> dict:
    """The raw experiment that replays ``rec``: its grippers driven by the trajectory file
    ``track`` (None: none, to check the rest), the object ``obj`` (an ``object:`` section
    without :data:`SET_BY_REPLAY`) over the cable defaults."""
    if rec.rate is None:
        raise RecordingError(f"{rec.source}: the replay needs evenly sampled frames: give the rate (--rate HZ)")
    period = 1.0 / rec.rate
    start, length = _start(rec, velocity)
    M = rec.count
    team = {"shape": {"points": [rec.markers[0, 0].tolist(), rec.markers[0, M - 1].tolist()]}}
    return {
        "name": _name(rec),
        "description": f"replay of {rec.source}",
        "simulator": "mujoco",
        "duration": rec.duration,
        "dt": period / math.ceil(period / MAX_STEP - 1e-9),
        "control_dt": period,
        "team": team | ({} if track is None else {"trajectory": track}),
        "controller": {"law": "deformation", "gain": 1.0},
        "object": {"kind": "cable", **(obj or {}), "length": length, "start": start},
        "floor": {"enabled": False},
        "grippers": {"actuation": "mocap", "orientation_gain": 0.0},
        "record": {"every": period},
    }


def _name(rec: recordings.Recording) -> str:
    """The run's name: the recording file's stem, made file-name safe."""
    return re.sub(r"[^A-Za-z0-9_.-]", "-", Path(rec.source).stem).lstrip("-_.") or "recording"


def object_section(path: str | Path) -> dict:
    """The ``object:`` section of the YAML file ``path`` (--object), without the keys the
    recording sets; ConfigError naming the file and the key."""
    raw = config.read(path)
    obj = raw.get("object")
    if not isinstance(obj, dict):
        raise ConfigError(f"{path}: --object takes a YAML file with an object: section (a mapping of its keys)")
    for key in SET_BY_REPLAY:
        if key in obj and not (key == "kind" and obj[key] == "cable"):
            raise located(str(path), ("object", key), "the replay sets it from the recording (a cable of its length "
                          "starting on its frame 0): remove it")
    return obj


def plan(paths: Sequence[str | Path], out: str | Path, *, obj: dict | None = None, overrides: Sequence[str] = (),
         velocity: bool = False, force: bool = False, read=recordings.read,
         skip: Callable[[str], None] | None = None) -> list[Replay]:
    """Read every recording and validate its experiment; nothing is written (ConfigError,
    RecordingError or RunFolderError, one line naming the file, otherwise).

    Args:
        paths: recording files; out: the replay folder (one run folder per recording).
        obj: an ``object:`` section (:func:`object_section`); overrides: --set expressions.
        velocity: start the cable with the markers' velocity at frame 0 (else at rest).
        force: replace the run files of existing run folders.
        read: path -> Recording (:func:`deformbench.recordings.read` with the CLI's options).
        skip: when given, a recording that cannot be replayed (its file unreadable or its
            experiment refused: a RecordingError or ConfigError of its own, e.g. a frame 0 that
            folds back) is left out and its one-line reason given to ``skip``; ConfigError when
            none is left. Two files of one name and existing folders still raise.
    """
    out, parsed = Path(out), parse_overrides(list(overrides))
    planned, names = [], {}
    for path in paths:
        try:
            rec = read(path)
            check_held(rec)
            raw = experiment(rec, None, obj, velocity)
            cfg = config.validate(raw, str(path), parsed)  # everything but the trajectory file, not written yet
            folder = out / raw["name"]
            track = gripper_trajectory(rec, str(folder / TRAJECTORY))
            track.check_run(cfg.N, cfg.duration)
        except (ConfigError, RecordingError) as exc:
            if skip is None:
                if isinstance(exc, ConfigError) and exc.at[:2] == ("object", "start"):  # frame 0, the recording's
                    raise located(exc.source, exc.at, f"{exc.reason}; this recording's frame 0 cannot start the "
                                  "cable: pass --skip-unreplayable to leave it out") from None
                raise
            skip(str(exc))
            continue
        if raw["name"] in names:
            raise ConfigError(f"{path}: its run folder {raw['name']} is also {names[raw['name']]}'s: replay files "
                              "of different names (or one at a time into different --out folders)")
        names[raw["name"]] = str(path)
        if folder.exists() and any(folder.iterdir()) and not force:
            raise rundir.RunFolderError(f"{folder} exists and is not empty: pass --force to replace its run "
                                        "files, or pick another --out")
        driven = raw | {"team": raw["team"] | {"trajectory": str((folder / TRAJECTORY).absolute())}}
        planned.append(Replay(raw["name"], rec, folder, apply(driven, parsed, str(path)), track))
    if not planned and paths:
        raise ConfigError(f"none of the {len(paths)} recordings can be replayed (each skipped above)")
    return planned


def run(replays: Sequence[Replay], out: str | Path, backend: Backend, log=print, movie: bool = False) -> list[dict]:
    """Run the planned replays on ``backend`` and write their folders (with video.mp4 when
    ``movie``) and OUT/table.md; the summaries, in the order of ``replays`` (an error's: its
    status and message only)."""
    out = Path(out)
    summaries: list[dict | None] = [None] * len(replays)
    for i, result in execute(replays, backend):
        r = replays[i]
        if isinstance(result, str):
            summaries[i] = {"name": r.name, "status": Status.ERROR, "message": result}
        else:
            summaries[i] = write(r, result, movie)
        log(f"{r.folder}: {_line(summaries[i])}")
    rundir.write_bytes(out / TABLE, table(replays, summaries).encode())
    return summaries


def execute(replays: Sequence[Replay], backend: Backend):
    """Write each replay's trajectory.npz (its folder made) and run the replays on ``backend``;
    yields (index in ``replays``, its RunResult, or the message of its error) as they finish."""
    for r in replays:
        r.folder.mkdir(parents=True, exist_ok=True)
        trajectory.write(r.trajectory, r.folder / TRAJECTORY)
    tasks = [engine.Task(r.name, r.config) for r in replays]
    for i, outcome in backend.map(engine.run_point, tasks):
        if isinstance(outcome, BaseException) or outcome.run is None:
            yield i, str(outcome) if isinstance(outcome, BaseException) else outcome.message
        else:
            yield i, outcome.run


def simulated(replay: Replay, result: runner.RunResult) -> np.ndarray:
    """(T, M, 3) the simulated markers of a finished replay: its cable at the recorded markers'
    frame-0 normalised arc lengths (:func:`sample`)."""
    u = recordings.normalised(recordings.arc_lengths(replay.recording.markers[:1]))[0]
    return sample(result.data["object"], u)


def _line(summary: dict) -> str:
    """One line about a replay's result."""
    if "error_mean_mm" not in summary:
        return f"{summary['status']}: {summary['message']}"
    return (f"{summary['status']}; free markers {summary['error_mean_mm']:.1f} mm mean, "
            f"{summary['error_max_mm']:.1f} mm max; L1 {summary['l1_m']:.4f} m; baselines "
            f"{summary['baseline_straight_mm']:.1f} / {summary['baseline_rigid_mm']:.1f} mm")


def sample(vertices: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(T, M, 3) the polylines ``vertices`` (T, V, 3) at normalised arc lengths ``u`` (M,),
    linearly between vertices."""
    out = np.empty((len(vertices), len(u), 3))
    for k, frame in enumerate(vertices):
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(frame, axis=0), axis=1))])
        for axis in range(3):
            out[k, :, axis] = np.interp(u * s[-1], s, frame[:, axis])
    return out


def scores(rec: recordings.Recording, sim: np.ndarray) -> tuple[dict[str, np.ndarray], dict]:
    """replay.npz's arrays (:data:`deformbench.timeseries.REPLAY`) and the summary keys
    (:data:`SUMMARY_KEYS` and the baselines' L1) of the simulated markers ``sim`` (T', M, 3)
    against the recording's first T' frames."""
    real = rec.markers[:len(sim)]
    free, held = rec.free, rec.held
    error = np.linalg.norm(sim - real, axis=2)
    straight = baselines.straight(real, held)
    rigid = baselines.rigid(real, held)
    arrays = {"t": rec.t[:len(sim)] - rec.t[0], "real_markers": real, "sim_markers": sim, "marker_error": error,
              "free_error": baselines.free_error(sim, real, free),
              "baseline_straight": baselines.free_error(straight, real, free),
              "baseline_rigid": baselines.free_error(rigid, real, free)}
    summary = {"error_mean_mm": 1e3 * float(arrays["free_error"].mean()),
               "error_max_mm": 1e3 * float(error[:, list(free)].max()),
               "l1_m": baselines.l1(sim, real),
               "baseline_straight_mm": 1e3 * float(arrays["baseline_straight"].mean()),
               "baseline_rigid_mm": 1e3 * float(arrays["baseline_rigid"].mean()),
               "baseline_straight_l1_m": baselines.l1(straight, real),
               "baseline_rigid_l1_m": baselines.l1(rigid, real),
               "frames_compared": len(sim)}
    return arrays, summary


def write(replay: Replay, result: runner.RunResult, movie: bool = False) -> dict:
    """Write the run folder of a finished replay (video.mp4 too when ``movie``); its summary."""
    rec = replay.recording
    arrays, extra = scores(rec, simulated(replay, result))
    summary = result.summary | {"recording": rec.source, "markers": rec.count, "frames": rec.frames,
                                "length_m": replay.config["object"]["length"],
                                "start_velocity": "velocity" in replay.config["object"]["start"], **extra}
    runner.save(dataclasses.replace(result, summary=summary), replay.folder, figure=False)
    rundir.write_npz(replay.folder / ARRAYS, arrays)
    rundir.write_bytes(replay.folder / "figure.png", figure(arrays, result.data["object"], replay.name, summary))
    if movie:
        summary["video"] = video(replay, result, arrays["real_markers"], replay.folder / "video.mp4")
        rundir.write_json(replay.folder / "summary.json", summary)
    return summary


def figure(arrays: dict[str, np.ndarray], cable: np.ndarray, name: str, summary: dict) -> bytes:
    """figure.png of a replay: the free markers' error over time with both baselines', and three
    frames (first, middle, last) of the simulated cable (``cable`` (T, V, 3)) over the recorded
    markers, in plan (x-y) and side (x-z) view."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image

    t = arrays["t"]
    fig = Figure(figsize=(13, 10), facecolor="white")
    grid = fig.add_gridspec(3, 3, height_ratios=[1.0, 1.2, 1.2])
    ax = fig.add_subplot(grid[0, :])
    for key, label, style in (("free_error", "simulation", "-"), ("baseline_straight", "straight segment", "--"),
                              ("baseline_rigid", "rigid frame 0", ":")):
        ax.plot(t, 1e3 * arrays[key], style, label=label)
    ax.set(xlabel="t (s)", ylabel="free markers' mean error (mm)",
           title=f"{name}: {summary['error_mean_mm']:.1f} mm mean, L1 {summary['l1_m']:.4f} m")
    ax.legend(loc="upper left")
    real, sim = arrays["real_markers"], arrays["sim_markers"]
    for col, k in enumerate(sorted({0, len(t) // 2, len(t) - 1})):
        for row, (j, plane) in enumerate(((1, "plan, x-y"), (2, "side, x-z")), start=1):
            view = fig.add_subplot(grid[row, col])
            view.plot(cable[k, :, 0], cable[k, :, j], "-", color="tab:blue", label="simulated cable")
            view.plot(sim[k, :, 0], sim[k, :, j], "x", color="tab:blue", label="simulated markers")
            view.plot(real[k, :, 0], real[k, :, j], "o", mfc="none", color="tab:red", label="recorded markers")
            view.set(aspect="equal", title=f"t = {t[k]:.2f} s, {plane}", xlabel="x (m)",
                     ylabel="y (m)" if j == 1 else "z (m)")
            view.set_adjustable("datalim")
    view.legend(loc="lower right", fontsize=8)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.96, hspace=0.35, wspace=0.3)  # no tight layout: 1 s
    with matplotlib.rc_context(figures.RASTER):
        canvas = FigureCanvasAgg(fig)
        canvas.figure.set_dpi(figures.DPI)
        canvas.draw()
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])).save(
        buf, format="png", compress_level=1)
    return buf.getvalue()


#: video.mp4 (--video): frames per second of simulated time, size in pixels, and the free
#: camera: from the front (-y) and ELEVATION degrees above, at DISTANCE times the recorded
#: markers' largest extent from their centre.
FPS, WIDTH, HEIGHT, ELEVATION, DISTANCE = 25, 640, 480, 20.0, 1.6


def video(replay: Replay, result: runner.RunResult, real: np.ndarray, path: Path) -> str:
    """video.mp4: the simulated cable and grippers (the recorded render states) with the
    recorded markers ``real`` (T, M, 3) drawn as ghost spheres, from a free camera framing the
    markers (the scene's ghosts of the team's desired shape hidden); a one-line report (why not,
    without OpenGL)."""
    import mujoco

    from deformbench.physics import build, render
    from deformbench.physics.scene import GHOST_RADIUS

    status = render.available()
    if not status.available:
        return status.reason
    t, states = result.data["t"], result.data["render_state"]
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    points = real.reshape(-1, 3)
    camera.lookat[:] = (points.min(axis=0) + points.max(axis=0)) / 2
    camera.distance = DISTANCE * float(np.ptp(points, axis=0).max() + 4 * GHOST_RADIUS)
    camera.azimuth, camera.elevation = 90.0, -ELEVATION
    option = mujoco.MjvOption()
    option.sitegroup[2] = 0  # the ghosts of the desired shape
    frames = np.minimum(np.searchsorted(t, np.arange(0.0, t[-1] + 1e-12, 1.0 / FPS) - 1e-9), len(t) - 1)
    model = build(result.config.scene_spec()).compile()
    with render.Renderer(model, WIDTH, HEIGHT, camera=camera, option=option) as r:
        render.write_video(path, (r.frame(states[k], spheres=real[k]) for k in frames), FPS)
    return f"{len(frames)} frames at {FPS} fps, {status.reason}"


#: table.md's columns: header and summary key (None: the status).
COLUMNS = (("status", None), ("free mean (mm)", "error_mean_mm"), ("free max (mm)", "error_max_mm"),
           ("L1 (m)", "l1_m"), ("straight (mm)", "baseline_straight_mm"), ("rigid (mm)", "baseline_rigid_mm"),
           ("real-time factor", "real_time_factor"))


def table(replays: Sequence[Replay], summaries: Sequence[dict]) -> str:
    """table.md: one row per replay (its summary's :data:`COLUMNS`) and the mean of the
    completed ones."""
    lines = ["| recording | " + " | ".join(h for h, _ in COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
    done = [s for s in summaries if "error_mean_mm" in s]
    for r, s in zip(replays, summaries):
        cells = [str(s["status"]) if key is None else _cell(s.get(key)) for _, key in COLUMNS]
        lines.append(f"| {r.recording.source} | " + " | ".join(cells) + " |")
    if done:
        means = [f"{len(done)} of {len(summaries)}" if key is None else _cell(float(np.mean([s[key] for s in done])))
                 for _, key in COLUMNS]
        lines.append("| mean | " + " | ".join(means) + " |")
    return "\n".join(lines) + "\n"


def _cell(value) -> str:
    """A number of table.md (4 significant digits), or a dash."""
    return "-" if value is None else f"{value:.4g}"
