"""The ``deformbench`` command line: it parses arguments and calls the runner, nothing more.

Subcommands are entries of :data:`COMMANDS`, each added with the :func:`command` decorator (a
name, a one-line summary, examples, a function declaring its arguments); later features
(render, compare, sweep, bench) add theirs the same way.

Exit status: 0 success; 1 a diverged run; 2 bad input (config, arguments, run folder), reported
as one line on stderr before anything is written; 130 / 143 a run stopped by SIGINT / SIGTERM.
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

from deformbench import __version__, catalog, config, figures, rundir, runner

__all__ = ["COMMANDS", "Command", "command", "main"]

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


@command("run", "run an experiment and write its run folder", """
    deformbench run experiments/paper_fig3_pentagon.yaml
    deformbench run paper_fig3_pentagon --out runs/demo --force
    deformbench run kinematic_rotate --set 'phases[1].angle_deg=-45' --seed 7
    deformbench run experiments/kinematic_track.yaml --set noise.measurement_std=0.01 --quiet
    """, _run_arguments)
def _run(args) -> int:
    cfg = config.load(catalog.resolve(args.file), args.set, args.seed)
    folder = Path(args.out) if args.out else rundir.default_folder(cfg.name)
    outcome = runner.run(cfg, folder, force=args.force, progress=not args.quiet and sys.stderr.isatty())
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
        print(f"  figure:     {folder / 'figure.png'}")
        print(f"  data:       {folder / 'timeseries.npz'} ({s['samples']} samples), "
              f"{folder / 'summary.json'}, {folder / 'config.yaml'}")
    if outcome.status != "completed":
        print(f"deformbench: {outcome.message}; the samples before it are in {folder}", file=sys.stderr)
    return outcome.exit_code


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", metavar="FILE", nargs="+", help="experiment files or shipped names")
    _overrides(p)


@command("validate", "check experiment files without running them", """
    deformbench validate experiments/*.yaml
    deformbench validate my_experiment.yaml --set duration=5
    """, _validate_arguments)
def _validate(args) -> int:
    status = 0
    for name in args.files:
        try:
            cfg = config.load(catalog.resolve(name), args.set, args.seed)
        except config.ConfigError as exc:
            print(f"deformbench: error: {exc}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        print(f"ok: {name} ({cfg.simulator}, {cfg.N} robots, {cfg.duration:g} s, "
              f"{len(cfg.phases)} phase{'s' if len(cfg.phases) > 1 else ''}, {cfg.samples} samples)")
    return status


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
            about = f"{cfg.N} robots, {cfg.duration:g} s: {cfg.description}"
        except config.ConfigError as exc:
            about = f"INVALID: {exc}"
        print(f"{name:<{width}}  {about}")
    if not args.names:
        print(f"\n(from {catalog.FOLDER}; run one with: deformbench run NAME)")
    return 0


def _plot_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", metavar="RUN_DIR", help="a run folder written by deformbench run")
    p.add_argument("--output", metavar="FILE", help="where to write the PNG (default: RUN_DIR/figure.png)")


@command("plot", "redraw figure.png of a run folder from its recorded data", """
    deformbench plot runs/demo
    deformbench plot runs/demo --output /tmp/demo.png
    """, _plot_arguments)
def _plot(args) -> int:
    folder = Path(args.folder)
    if not (folder / "config.yaml").is_file():
        raise rundir.RunFolderError(f"{folder} is not a run folder: it has no config.yaml")
    cfg = config.load(folder / "config.yaml")
    data = rundir.read_timeseries(folder)
    status = rundir.read_summary(folder).get("status", "completed")
    out = Path(args.output) if args.output else folder / "figure.png"
    rundir.write_bytes(out, figures.png(data, cfg, status))
    print(out)
    return 0


@command("schema", "print the experiment file reference (markdown)", """
    deformbench schema
    deformbench schema > docs/schema.md
    """)
def _schema(args) -> int:
    sys.stdout.write(config.schema_markdown())
    return 0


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
    except (config.ConfigError, rundir.RunFolderError) as exc:
        print(f"deformbench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C outside a run's loop (which handles it itself)
        print("deformbench: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:  # stdout closed early (deformbench list | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
