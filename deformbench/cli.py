"""The ``deformbench`` command line: it parses arguments and calls the runner, nothing more.

Subcommands are entries of :data:`COMMANDS`, each added with the :func:`command` decorator (a
name, a one-line summary, examples, a function declaring its arguments); later features
(render, compare, sweep, bench) add theirs the same way.

Exit status: 0 success; 1 a diverged run (check-physics: a case outside its tolerance); 2 bad
input (config, arguments, run folder, check name), reported as one line on stderr before
anything is written; 130 / 143 a run stopped by SIGINT / SIGTERM.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from deformbench import __version__, catalog, config, figures, rundir, runner, signals, sim, timeseries
from deformbench.errors import Error, PhysicsError, RecordingError, Status

__all__ = ["COMMANDS", "Command", "command", "exit_status", "main"]

EXIT_DIVERGED = 1
EXIT_USAGE = 2


@dataclass(frozen=True)
class Command:
    """A subcommand: name, one-line summary, example lines, argument declarations, handler."""

    name: str
    summary: str
    examples: str
    arguments: Callable[[argparse.ArgumentParser], None]
    handler: Callable[[argparse.Namespace], int]


COMMANDS: list[Command] = []


def command(name: str, summary: str, examples: str,
            arguments: Callable[[argparse.ArgumentParser], None] = lambda p: None):
    """Register the decorated ``handler(args) -> exit status`` as subcommand ``name``."""

    def deco(handler):
        COMMANDS.append(Command(name, summary, textwrap.dedent(examples).strip(), arguments, handler))
        return handler

    return deco


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: the problem and where to look, exit status 2."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _overrides(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   help="override a key of the file, e.g. 'phases[0].size=0.5' (quote [ ] for the "
                        "shell; the value is YAML; repeatable, applied in order)")
    p.add_argument("--seed", type=int, metavar="N", help="replace the file's seed")


def _run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="experiment YAML file, or a shipped experiment's name")
    p.add_argument("--out", metavar="DIR", help="run folder (default: runs/<name>-<UTC time>)")
    p.add_argument("--force", action="store_true",
                   help="reuse a non-empty run folder, replacing its run files")
    _overrides(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar; print only the run folder")
    p.add_argument("--no-figure", action="store_true", help="do not draw figure.png (deformbench plot draws it later)")


def _print_notes(cfg: config.Config) -> None:
    """What loading changed that the file does not say (:attr:`Config.notes`), on stderr."""
    for note in cfg.notes:
        print(f"deformbench: {note}", file=sys.stderr)


def exit_status(status: Status, stop: signals.Stop) -> int:
    """A run's exit status: 0 completed, 1 diverged, 128 + signal interrupted."""
    if status == Status.INTERRUPTED:
        return stop.exit_status
    return EXIT_DIVERGED if status == Status.DIVERGED else 0


def _mujoco_warnings(summary: dict) -> str:
    """The physics line's MuJoCo warnings: the simulation-warning count and, when MuJoCo
    printed any message, how many and the first (all of them are in run.log)."""
    text = f"MuJoCo warnings {summary['mujoco_warnings']}"
    n = summary["mujoco_messages"]
    if n:
        text += f", {n} message{'s' * (n > 1)} in run.log, the first: {summary['mujoco_first_message']}"
    return text


@command("run", "run an experiment and write its run folder", """
    deformbench run experiments/paper_fig3_pentagon.yaml
    deformbench run paper_fig3_pentagon --out runs/demo --force
    deformbench run kinematic_rotate --set 'phases[1].angle_deg=-45' --seed 7
    deformbench run experiments/kinematic_track.yaml --set noise.measurement_std=0.01 --quiet
    """, _run_arguments)
def _run(args) -> int:
    path = catalog.resolve(args.file)
    cfg = config.load(path, args.set, args.seed)
    _print_notes(cfg)
    folder = Path(args.out) if args.out else rundir.default_folder(cfg.name)
    stop = signals.Stop()
    with signals.handled(stop.handler):
        try:
            outcome = runner.run(cfg, folder, force=args.force, progress=not args.quiet and sys.stderr.isatty(),
                                 figure=not args.no_figure, stop=stop)
        except (config.ConfigError, PhysicsError) as exc:  # building the scene or the initial draw
            raise config.ConfigError.of(path, exc) from None
    s = outcome.summary
    if args.quiet:
        print(folder)
    else:
        rtf = f", {s['real_time_factor']:.0f}x real time" if s["real_time_factor"] else ""
        print(f"{cfg.name}: {outcome.message} ({s['wall_time']:.2f} s wall{rtf})")
        if s["samples"]:
            reached = s["time_to_1pct"]
            when = f", 1 % of gamma(0) at t = {reached:g} s" if reached is not None else ""
            print(f"  gamma {s['gamma_initial']:.3g} -> {s['gamma_final']:.3g}{when}; "
                  f"size s_d {s['s_d_final']:.4g} m; Prop. 3 bound violations: "
                  f"{s['bound_violations'] or 0:.0f}")
        print(f"  run folder: {folder}")
        if not args.no_figure:
            print(f"  figure:     {folder / 'figure.png'}")
        print(f"  data:       {folder / 'timeseries.npz'} ({s['samples']} samples), "
              f"{folder / 'summary.json'}, {folder / 'config.yaml'}")
        if "video" in s:
            where = folder / "video.mp4" if (folder / "video.mp4").exists() else "none"
            print(f"  video:      {where} ({s['video']})")
        if s.get("peak_grasp_force") is not None:
            print(f"  physics:    peak grasp force {s['peak_grasp_force']:.3g} N, peak strain "
                  f"{s['peak_strain']:.3g}, peak grasp error {s['peak_grasp_error'] * 1e3:.3g} mm, "
                  f"over-stretched samples {s['overstretched_samples']:.0f}, {_mujoco_warnings(s)}")
        hits = [f"{name} {n}" for name, n in s["violations"].items() if n]
        if hits:
            print(f"  violations: {', '.join(hits)} (samples of {s['samples']}; docs/world.md)")
        counts = s.get("safety_status_counts")
        if counts is not None and (counts["relaxed"] or counts["fallback"]):
            low, closest, stretch = cfg.safety.min_distance, s["safety_min_pair_distance"], s["safety_max_stretch"]
            print(f"  safety:     {counts['relaxed']} relaxed, {counts['fallback']} fallback of "
                  f"{sum(counts.values())} filtered commands"
                  + ("" if closest is None else f"; closest pair {closest:.3g} m")
                  + ("" if low is None else f" (min_distance {low:g} m)")
                  + ("" if stretch is None else f"; largest stretch {stretch:.3g} x max_distance"))
    if outcome.status != Status.COMPLETED:
        print(f"deformbench: {outcome.message}; the samples before it are in {folder}", file=sys.stderr)
    return exit_status(outcome.status, stop)


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", metavar="FILE", nargs="+", help="experiment files or shipped names")
    _overrides(p)


@command("validate", "check experiment files as run does up to its first step, without running them", """
    deformbench validate experiments/*.yaml
    deformbench validate my_experiment.yaml --set duration=5
    """, _validate_arguments)
def _validate(args) -> int:
    status = 0
    for name in args.files:
        try:
            cfg = _buildable(name, args.set, args.seed)
        except Error as exc:
            print(f"deformbench: error: {exc}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        _print_notes(cfg)
        print(f"ok: {name} ({cfg.simulator}, {cfg.N} robot{'s' * (cfg.N != 1)}, {cfg.duration:g} s, "
              f"{len(cfg.phases)} phase{'s' if len(cfg.phases) > 1 else ''}, {cfg.samples} samples)")
    return status


def _buildable(name: str, overrides: list[str], seed: int | None) -> config.Config:
    """The validated experiment ``name`` after what run does before its first step: its
    environment built (the MuJoCo model compiled) and reset once (the initial draw), then
    discarded; an error of that stage names the file as a config error does."""
    from deformbench.env import environment

    path = catalog.resolve(name)
    cfg = config.load(path, overrides, seed)
    try:
        environment(cfg, reward=False).reset()
    except Error as exc:
        raise config.ConfigError.of(path, exc) from None
    return cfg


@command("list", "show the shipped experiments with their descriptions", """
    deformbench list
    deformbench run "$(deformbench list --names | head -n 1)"
    """, lambda p: p.add_argument("--names", action="store_true", help="print only the names"))
def _list(args) -> int:
    found = catalog.shipped()
    if not found:
        print(f"deformbench: no shipped experiments: {catalog.FOLDER} is missing (they ship with "
              "the source tree; install it with pip install -e .)", file=sys.stderr)
        return 0
    width = max(map(len, found))
    for name, path in found.items():
        if args.names:
            print(name)
            continue
        try:
            cfg = config.load(path)
            about = f"{cfg.N} robot{'s' * (cfg.N != 1)}, {cfg.duration:g} s: {cfg.description}"
        except config.ConfigError as exc:
            about = f"INVALID: {exc}"
        print(f"{name:<{width}}  {about}")
    if not args.names:
        print(f"\n(from {catalog.FOLDER}; run one with: deformbench run NAME)")
    return 0


def _run_config(folder: Path, overrides=()) -> config.Config:
    """The resolved config of a run folder; RunFolderError if it is not one."""
    if not (folder / "config.yaml").is_file():
        raise rundir.RunFolderError(f"{folder} is not a run folder: it has no config.yaml")
    return config.load(folder / "config.yaml", overrides)


def _plot_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", metavar="RUN_DIR", help="a run folder written by deformbench run")
    p.add_argument("--output", metavar="FILE", help="where to write the PNG (default: RUN_DIR/figure.png)")


@command("plot", "redraw figure.png of a run folder from its recorded data", """
    deformbench plot runs/demo
    deformbench plot runs/demo --output /tmp/demo.png
    """, _plot_arguments)
def _plot(args) -> int:
    folder = Path(args.folder)
    cfg = _run_config(folder)
    data = rundir.read_timeseries(folder)
    rundir.check_arrays(data, figures.shapes(cfg), folder / "timeseries.npz")
    status = rundir.read_summary(folder).get("status", "completed")
    out = rundir.writable(Path(args.output) if args.output else folder / "figure.png")
    rundir.write_bytes(out, figures.png(data, cfg, status))
    print(out)
    return 0


def _render_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", metavar="RUN_DIR", help="run folder of a physics run (simulator: mujoco)")
    p.add_argument("--output", metavar="FILE", help="video file to write (default: RUN_DIR/video.mp4)")
    p.add_argument("--fps", type=int, metavar="N", help="frames per second (default: the run's render.fps)")


@command("render", "re-render video.mp4 of a physics run from its recorded states", """
    deformbench render runs/demo
    deformbench render runs/demo --output rod.mp4 --fps 10
""", _render_arguments)
def _render(args) -> int:
    folder = Path(args.folder)
    cfg = _run_config(folder, [] if args.fps is None else [f"render.fps={args.fps}"])
    simulator = sim.get(cfg.simulator)
    if not simulator.capabilities.render:
        raise config.ConfigError(f"{folder}: a {cfg.simulator} run has no states to render")
    if "render_state" not in timeseries.recorded(cfg):
        raise config.ConfigError(f"{folder}: a {cfg.simulator} run without an object has no states to render "
                                 "(an MSM object, object: {model: msm, ...}, records them)")
    data = rundir.read_timeseries(folder)
    if "render_state" not in data:
        raise rundir.RunFolderError(f"{folder / 'timeseries.npz'}: no render_state recorded: the video "
                                    "needs the states a physics run records (rerun it)")
    rundir.check_arrays(data, simulator.render_shapes(cfg), folder / "timeseries.npz")
    out = Path(args.output) if args.output else folder / "video.mp4"
    print(f"{out}: {simulator.render(cfg, data, out)}")
    return 0


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"expected seconds >= 0, got {text!r}")
    return value


def _bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="short measurements, 2 rounds a row (noisier; what CI runs)")
    p.add_argument("--repeat", type=_positive_int, metavar="N",
                   help="at least N interleaved rounds per row (default 5; --quick: 2)")
    p.add_argument("--budget", type=_seconds, default=0.0, metavar="SECONDS",
                   help="go on measuring a row until it has used SECONDS (default 0: just --repeat rounds)")
    from deformbench.bench import SECTIONS

    p.add_argument("--only", metavar="SECTION", action="append", choices=list(SECTIONS),
                   help=f"measure only this section (repeatable): {', '.join(SECTIONS)} (default: all)")
    p.add_argument("--json", metavar="FILE", help="also write every sample, the machine and versions as JSON")
    p.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"),
                   help="measure nothing: print each row's change between two --json files")


@command("bench", "measure every layer against its reference and print one table", """
    deformbench bench --quick
    deformbench bench --repeat 9 --json bench.json
    deformbench bench --only physics --repeat 11 --json physics.json
    deformbench bench --compare before.json after.json
""", _bench_arguments)
def _bench(args) -> int:
    from deformbench import bench
    from deformbench.bench import machine

    if args.compare:
        print(bench.compare(*map(Path, args.compare)))
        return 0

    def progress(i, total):
        if sys.stderr.isatty():
            print(f"bench: section {i + 1} of {total}", file=sys.stderr)

    effort = bench.Effort(repeat=args.repeat or (2 if args.quick else 5), budget=args.budget, quick=args.quick)
    load, speed = machine.load(), machine.yardstick()
    rows = bench.run(effort, progress=progress, only=args.only)
    print(bench.format_table(rows))
    if args.json:
        Path(args.json).write_text(bench.to_json(rows, bench.meta(effort, load, speed)))
    return 0


def _check_physics_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", metavar="NAME", action="append", default=[],
                   help="run only this case (repeatable; default: every case; an unknown name "
                        "lists the valid ones)")
    p.add_argument("--json", metavar="FILE", help="also write the results and the cases' tolerances as JSON")


@command("check-physics", "check the MuJoCo physics against textbook mechanics; exit 1 if a case is off", """
    deformbench check-physics
    deformbench check-physics --case bending_moment --case cantilever
    deformbench check-physics --json physics.json
    """, _check_physics_arguments)
def _check_physics(args) -> int:
    from deformbench.physics import validation

    try:
        validation.select(args.case or None)
    except ValueError as exc:
        print(f"deformbench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.json and not Path(args.json).resolve().parent.is_dir():
        print(f"deformbench: error: --json {args.json}: its folder does not exist", file=sys.stderr)
        return EXIT_USAGE
    results = validation.run(args.case or None)
    print(validation.format_table(results))
    if args.json:
        validation.write_json(results, Path(args.json))
    off = [r for r in results if not r.ok]
    print(f"{len(results) - len(off)} of {len(results)} within tolerance" + (
        f"; off: {', '.join(dict.fromkeys(r.case for r in off))}" if off else ""))
    return 1 if off else 0


@command("schema", "print the experiment file reference (markdown)", """
    deformbench schema
    deformbench schema > docs/schema.md
    """)
def _schema(args) -> int:
    sys.stdout.write(config.schema_markdown())
    return 0


def _hertz(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected samples per second > 0, got {text!r}")
    return value


def _recording_command_arguments(p: argparse.ArgumentParser) -> None:
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    info = actions.add_parser("info", help="frames, markers, rate, duration, rope length, held markers and "
                              "likely dropped frames of each file",
                              description="Print, per file, its frames, markers, rate, duration, rope length (the "
                                          "spline through the markers: mean, min and max over frames), held "
                                          "markers, and the steps where frames were likely dropped (every "
                                          "marker's step 1.8 times its neighbouring steps or more; "
                                          "docs/recordings.md).")
    info.add_argument("files", metavar="FILE", nargs="+",
                      help="recordings: DEFORM .pkl/.pickle, .npz or .csv (docs/recordings.md)")
    info.add_argument("--format", choices=["deform", "npz", "csv"], help="the files' format (default: by suffix)")
    info.add_argument("--rate", type=_hertz, metavar="HZ", help="the files' sample rate (default: the file's; "
                      "DEFORM 100 Hz; a csv has none)")


@command("recording", "read recordings of markers (DEFORM pickles, .npz, .csv) and describe them", """
    deformbench recording info DEFORM/data_set/DLO1/eval/*.pkl
    deformbench recording info rope.csv --rate 120
    """, _recording_command_arguments)
def _recording(args) -> int:
    from deformbench import recordings

    status = 0
    for name in args.files:
        try:
            rec = recordings.read(name, format=args.format, rate=args.rate)
        except Error as exc:
            print(f"deformbench: error: {exc}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        length = recordings.lengths(rec.markers)
        rate = "uneven times" if rec.rate is None else f"{rec.rate:g} Hz"
        print(f"{name}: {rec.frames} frames, {rec.count} markers, {rate}, {rec.duration:g} s; rope length "
              f"{length.mean():.4g} m (min {length.min():.4g}, max {length.max():.4g}); held "
              f"{', '.join(map(str, rec.held))}")
        jumps = recordings.jumps(rec.markers)
        if jumps:
            steps = ", ".join(f"{k} -> {k + 1} ({ratio:.1f}x)" for k, ratio in jumps)
            print(f"  likely dropped frames: every marker's step {recordings.geometry.JUMP:g}x or more its "
                  f"neighbouring steps at {steps}")
    return status


def _recording_arguments(p: argparse.ArgumentParser) -> None:
    """How replay and calibrate read recordings and build each replay's experiment: --set,
    --velocity, --format, --rate."""
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   help="override a key of every replay's experiment (as for run; repeatable)")
    p.add_argument("--velocity", action="store_true",
                   help="start each cable with the markers' velocity at frame 0 (default: at rest)")
    p.add_argument("--format", choices=["deform", "npz", "csv"], help="the files' format (default: by suffix)")
    p.add_argument("--rate", type=_hertz, metavar="HZ", help="the files' sample rate (default: the file's)")
    p.add_argument("--skip-unreplayable", action="store_true",
                   help="leave out each recording that cannot be replayed (unreadable, or its experiment "
                        "refused: a frame 0 that folds back, say), one line on stderr each (default: an error)")


class _Skipped:
    """--skip-unreplayable's report: each left-out recording's reason on stderr, and a count."""

    def __init__(self, enabled: bool):
        self.lines: list[str] = []
        self.enabled = enabled

    def __call__(self, reason: str) -> None:
        self.lines.append(reason)
        print(f"skipped: {reason}", file=sys.stderr)

    @property
    def hook(self):
        """The ``skip`` argument of replay.plan and calibrate.calibrate: this, or None without the flag."""
        return self if self.enabled else None

    def read(self, read, paths) -> list:
        """``read(path)`` of each path, the unreadable ones skipped when enabled."""
        out = []
        for path in paths:
            try:
                out.append(read(path))
            except RecordingError as exc:
                if not self.enabled:
                    raise
                self(str(exc))
        return out

    def summary(self, total: int) -> None:
        if self.lines:
            print(f"{len(self.lines)} of {total} recordings skipped (--skip-unreplayable)", file=sys.stderr)


def _replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", metavar="RECORDING", nargs="+",
                   help="recordings held by their two ends: DEFORM .pkl/.pickle, .npz or .csv (docs/recordings.md)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the replay folder: DIR/<recording name>/ per recording, and DIR/table.md")
    p.add_argument("--object", metavar="FILE.yaml",
                   help="take the cable's material from this file's object: section (not kind, length, start)")
    _recording_arguments(p)
    p.add_argument("--video", action="store_true",
                   help="also write each run's video.mp4, the recorded markers drawn as ghost spheres")
    p.add_argument("--force", action="store_true", help="replace the run files of existing run folders")
    _backend_arguments(p)
    p.add_argument("--quiet", action="store_true", help="print only the table's path")


@command("replay", "replay recorded ropes with a cable held by grippers that follow the recorded ends, and "
         "score it", """
    deformbench replay DEFORM/data_set/DLO1/eval/*.pkl --out runs/dlo1
    deformbench replay take.npz --out runs/take --object rope.yaml --velocity --set object.vertices=60
    """, _replay_arguments)
def _replay(args) -> int:
    from deformbench import recordings, replay

    obj = None if args.object is None else replay.object_section(args.object)
    skipped = _Skipped(args.skip_unreplayable)
    planned = replay.plan(args.files, args.out, obj=obj, overrides=args.set, velocity=args.velocity,
                          force=args.force, skip=skipped.hook,
                          read=lambda path: recordings.read(path, format=args.format, rate=args.rate))
    skipped.summary(len(args.files))
    backend = _backend(args)(len(planned))
    with backend:
        summaries = replay.run(planned, args.out, backend, log=(lambda line: None) if args.quiet else print,
                               movie=args.video)
    print(Path(args.out) / replay.TABLE)
    return 0 if all(s["status"] == Status.COMPLETED for s in summaries) else EXIT_DIVERGED


def _calibrate_arguments(p: argparse.ArgumentParser) -> None:
    from deformbench import calibrate

    p.add_argument("files", metavar="TRAIN", nargs="+",
                   help="train recordings held by their two ends: DEFORM .pkl/.pickle, .npz or .csv")
    p.add_argument("--params", required=True, metavar="NAME,...",
                   help=f"the object parameters to fit, comma separated: {', '.join(calibrate.PARAMETERS)}")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the calibration folder: DIR/object.yaml, history.csv, objective.png, eval/")
    p.add_argument("--eval", metavar="RECORDING", nargs="+", default=[],
                   help="recordings to replay with the fitted object into DIR/eval/ (a replay folder)")
    p.add_argument("--metric", choices=list(calibrate.METRICS), default="error",
                   help="the objective: error, the free markers' mean Euclidean error, mm (default), or "
                        "l1, DEFORM's mean absolute coordinate error over all markers, m; mean over TRAIN")
    p.add_argument("--budget", type=_positive_int, default=40, metavar="N",
                   help="most evaluations of the objective (default 40)")
    p.add_argument("--frames", type=_positive_int, metavar="N",
                   help="replay only the first N frames of each train recording (default: all)")
    p.add_argument("--every", type=_positive_int, default=1, metavar="K",
                   help="fit on every K-th train recording (default 1: all)")
    p.add_argument("--object", metavar="FILE.yaml",
                   help="start from this file's object: section (not kind, length, start; default: the "
                        "object defaults)")
    _recording_arguments(p)
    p.add_argument("--force", action="store_true", help="replace the files of an existing DIR")
    _backend_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar or lines; print only object.yaml's path")


@command("calibrate", "fit a cable's material to recorded ropes: the mean replay error over train recordings, "
         "minimised by scipy's Nelder-Mead", """
    deformbench calibrate DEFORM/data_set/DLO1/train/*.pkl --params young,damping,drag --out runs/fit
    deformbench calibrate train/*.pkl --params young,damping --out runs/fit --every 4 --frames 200 --budget 30 \\
        --eval DEFORM/data_set/DLO1/eval/*.pkl --workers 2
    """, _calibrate_arguments)
def _calibrate(args) -> int:
    from deformbench import calibrate, recordings, replay

    names = calibrate.parameters(args.params)
    out = Path(args.out)
    if out.exists() and any(out.iterdir()) and not args.force:
        raise rundir.RunFolderError(f"{out} exists and is not empty: pass --force to replace its files, or pick "
                                    "another --out")
    obj = None if args.object is None else replay.object_section(args.object)
    read = lambda path: recordings.read(path, format=args.format, rate=args.rate)  # noqa: E731
    if not args.skip_unreplayable:
        for path in args.eval:  # checked before the calibration spends its time
            replay.check_held(read(path))
    skipped = _Skipped(args.skip_unreplayable)
    train = calibrate.subsample(skipped.read(read, args.files), every=args.every, frames=args.frames)
    say = (lambda line: None) if args.quiet else print
    with _backend(args)(len(train)) as backend:
        fit = calibrate.calibrate(train, names, out, backend, obj=obj, overrides=args.set, velocity=args.velocity,
                                  metric=args.metric, budget=args.budget, log=say, progress=not args.quiet,
                                  skip=skipped.hook)
    skipped.summary(len(args.files))
    say(f"best: {calibrate.describe(fit.best)}: {calibrate.METRICS[args.metric]} {fit.objective:.4g}")
    status = 0
    if args.eval:
        skipped = _Skipped(args.skip_unreplayable)
        planned = replay.plan(args.eval, out / calibrate.EVAL, obj=fit.section, overrides=args.set,
                              velocity=args.velocity, force=True, read=read, skip=skipped.hook)
        skipped.summary(len(args.eval))
        with _backend(args)(len(planned)) as backend:
            summaries = replay.run(planned, out / calibrate.EVAL, backend, log=say)
        say(str(out / calibrate.EVAL / replay.TABLE))
        status = 0 if all(s["status"] == Status.COMPLETED for s in summaries) else EXIT_DIVERGED
    print(out / calibrate.OBJECT)
    return status


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _many_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by sweep and compare: overrides, the folder, resuming, where runs execute."""
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   help="override a key of the file for every run (as for run; repeatable)")
    p.add_argument("--out", metavar="DIR", help="the sweep folder (default: runs/<name>-<kind>-<UTC time>)")
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="continue the sweep in --out DIR: run only the points that are missing, "
                            "failed or interrupted (or whose experiment changed)")
    again.add_argument("--force", action="store_true",
                       help="rerun every point in an existing --out DIR, replacing its run files")
    _backend_arguments(p)
    p.add_argument("--figures", action="store_true", help="draw every run's figure.png (default: none)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or table; print only the folder")


def _backend_arguments(p: argparse.ArgumentParser) -> None:
    """Where many runs execute (sweep, compare, replay): workers and backend."""
    p.add_argument("--workers", type=_positive_int, metavar="N",
                   help="worker processes (default: this machine's cores, at most one per run; "
                        "1 runs in this process)")
    p.add_argument("--backend", choices=["local", "dask"],
                   help="local processes (default) or a Dask cluster (pip install 'deformbench[dask]')")
    p.add_argument("--address", metavar="tcp://HOST:PORT",
                   help="scheduler of a running Dask cluster (with --backend dask; none: a LocalCluster)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="shorthand: --scheduler tcp://HOST:PORT = --backend dask --address tcp://HOST:PORT; "
                        "--scheduler local = --backend dask (a LocalCluster)")


def _backend(args):
    """A factory of the chosen backend, checked now (before anything is written)."""
    from deformbench.sweep import backends

    name, address = args.backend or ("dask" if args.scheduler else "local"), args.address
    if args.scheduler:
        if name != "dask" or address:
            raise backends.BackendError("--scheduler already picks the Dask backend and its address: "
                                        "drop --backend / --address")
        address = None if args.scheduler == "local" else args.scheduler
    backends.check(name, address)
    workers = args.workers or backends.default_workers()
    return lambda n: backends.make_backend(name, min(workers, n), address)


def _execute(args, plan, kind: str):
    """Run a planned sweep as the options say; the folder and the report."""
    from deformbench.sweep import engine

    backend = _backend(args)
    if args.out:
        out = Path(args.out)
    elif args.resume:
        raise engine.SweepFolderError("--resume needs --out DIR: the folder of the sweep to continue")
    else:
        out = rundir.default_folder(f"{plan.name}-{kind}")
    log = (lambda line: None) if args.quiet else print
    report = engine.execute(plan, out, backend, resume=args.resume, force=args.force,
                            progress=not args.quiet and sys.stderr.isatty(), figures=args.figures, log=log)
    return out, report


def _counts(report) -> str:
    return ", ".join(f"{n} {status}" for status, n in report.counts.items())


def _sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="experiment YAML file, or a shipped experiment's name")
    p.add_argument("--grid", metavar="KEY=VALUES", action="append", default=[],
                   help="a grid axis: key.path=v1,v2,... (YAML values) or key=start:stop[:step] "
                        "(integers, stop excluded); repeatable, every combination runs; replaces "
                        "the file's sweep: section")
    _many_arguments(p)


@command("sweep", "run an experiment over a parameter grid into a sweep folder", """
    deformbench sweep paper_fig3_pentagon --grid controller.gain=0.5,1,2 --grid seed=0:20
    deformbench sweep my_sweep.yaml --workers 4 --out runs/my-sweep
    deformbench sweep my_sweep.yaml --out runs/my-sweep --resume
    deformbench sweep kinematic_track --grid seed=0:100 --scheduler tcp://10.0.0.5:8786
    deformbench sweep kinematic_track --grid seed=0:8 --backend dask --workers 2
    """, _sweep_arguments)
def _sweep(args) -> int:
    from deformbench.config import grid
    from deformbench.sweep import engine

    try:
        axes = [grid.parse_axis(expr) for expr in args.grid] or None
    except ValueError as exc:
        raise config.ConfigError(f"--grid: {exc}") from None
    bars = not args.quiet and sys.stderr.isatty()
    plan = engine.plan(catalog.resolve(args.file), axes, args.set, progress=bars)
    out, report = _execute(args, plan, "sweep")
    if args.quiet:
        print(out)
    elif report.ran or report.signal is not None:
        print(engine.summary_table(report))
        print(f"{_counts(report)}; results: {out / engine.RESULTS}, run folders: {out / engine.RUNS}")
    return report.exit_code


def _compare_arguments(p: argparse.ArgumentParser) -> None:
    from deformbench import laws

    p.add_argument("file", metavar="FILE", help="experiment YAML file, or a shipped experiment's name")
    p.add_argument("--laws", metavar="A,B,...", help="team laws to compare, comma-separated "
                   f"(default: the velocity laws: {','.join(laws.comparable())}); for a file with compare.arms, "
                   "the arms to compare (default: every arm)")
    p.add_argument("--seeds", type=_positive_int, default=10, metavar="N",
                   help="run every law at seeds 0..N-1 (default: 10)")
    p.add_argument("--with", dest="variants", action="append", default=[], metavar="KEY=V1,V2",
                   help="also compare every law at each of these values of KEY (repeatable; a "
                        "column per law and value past the first); values are YAML and a comma inside "
                        "brackets does not split, e.g. 'safety=null,{min_distance: 0.3}' or, one limit "
                        "per robot, 'team.max_speed=[0.15,0.2],[0.3,0.4]'")
    p.add_argument("--paired", metavar="BASE", help="also compare every other law (or arm) with BASE trial by "
                   "trial (a seed at one value of each --with axis): the mean and 95 %% interval of the "
                   "relative difference x / x_BASE - 1 of each metric, in table.md")
    _many_arguments(p)


@command("compare", "compare team laws (or a file's arms) on one experiment over seeds: table.md, compare.png",
         """
    deformbench compare experiments/compare_kinematic.yaml --seeds 10
    deformbench compare journal_hexagon --seeds 1
    deformbench compare journal_hexagon --laws U_f_alpha_g10,displacement --set 'team.initial={random: {spread: 3.0}}'
    deformbench compare compare_kinematic --laws deformation,distance,anchored --seeds 5 --workers 2
    deformbench compare compare_kinematic --out runs/cmp --resume
    deformbench compare compare_ring --seeds 10 --with 'safety=null,{min_distance: 0.1}'
    deformbench compare compare_ring --with 'force_feedback=null,{limit: 1.0}'
    deformbench compare journal_sheet --seeds 5 --paired U_f \\
        --with 'team.max_speed=[0.15,0.1125,0.1875,0.135],[0.3,0.225,0.375,0.27]'
    """, _compare_arguments)
def _compare(args) -> int:
    from deformbench import compare
    from deformbench.config import grid

    names = None if args.laws is None else [n.strip() for n in args.laws.split(",")]
    bars = not args.quiet and sys.stderr.isatty()
    try:
        variants = [grid.parse_axis(v) for v in args.variants]
    except ValueError as exc:
        raise config.ConfigError(f"--with: {exc}") from None
    plan = compare.plan(catalog.resolve(args.file), names, range(args.seeds), args.set, progress=bars,
                        variants=variants)
    if args.paired is not None:
        compare.check_paired(plan, args.paired)
    out, report = _execute(args, plan, "compare")
    command = " ".join(["deformbench compare", args.file, "--laws", ",".join(compare.chosen(plan)), "--seeds",
                        str(args.seeds), *(f"--with '{v}'" for v in args.variants),
                        *(f"--set '{s}'" for s in args.set), *(["--paired", args.paired] if args.paired else [])])
    table = compare.write(report, command, args.paired)
    if args.quiet:
        print(out)
    else:
        print(table)
        drawn = "compare.png, snapshots.png" if (out / compare.SNAPSHOT_FIGURE).exists() else "compare.png"
        print(f"{_counts(report)}; comparison folder: {out} (table.md, {drawn}, results.csv, runs/)")
    return report.exit_code


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    examples = "\n".join(f"  {line}" for c in COMMANDS for line in c.examples.splitlines()[:1])
    parser = _Parser(
        prog="deformbench",
        description="Deformation-based multirobot shape control testbed (Aranda, Corrales, "
                    "Mezouar): run experiments described in YAML and plot their results.",
        epilog=f"examples:\n{examples}\n\nexit status: 0 ok, 1 diverged run, 2 bad input, "
               "130/143 interrupted (SIGINT/SIGTERM)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"deformbench {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for c in COMMANDS:
        p = sub.add_parser(c.name, help=c.summary, description=c.summary[0].upper() + c.summary[1:] + ".",
                           epilog="examples:\n" + textwrap.indent(c.examples, "  "),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        c.arguments(p)
        p.set_defaults(handler=c.handler)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``deformbench`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except Error as exc:
        print(f"deformbench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C outside a run's loop (which handles it itself)
        print("deformbench: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:  # stdout closed early (deformbench list | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
