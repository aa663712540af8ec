"""``deformbench bench``: the cost of every layer, each as a ratio against a reference run in the
same process, so the figures compare across machines.

Sections (targets from the project's issue on benchmarks):

1. physics-loop overhead: a full run's time per step over bare ``mj_step`` replaying its inputs,
   with the controller at every physics step (<= 1.05) and at the experiments' own rates
   (100 Hz over 500 Hz physics: <= 1.08), and the floor of any per-step Python controller
   (bare ``mj_step`` plus one matrix product);
2. kinematic throughput of the standard law: robot-steps/s against a plain NumPy step (>= 3x at
   N >= 1e4) and against the memory-bandwidth floor (>= 30 % at N = 1e5);
3. rendering: deformbench's video path over bare ``mujoco.Renderer`` + encoding (>= 0.9);
4. sweep scaling: parallel efficiency on all cores against one worker (>= 0.85);
5. object resolution: the rod's step cost at 20..160 vertices and its fitted exponent.

``--quick`` shortens every measurement (CI runs it); the figures are then noisier, the table
complete. Nothing here asserts a speed: the table reports, the reader judges.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

from deformbench import catalog, config

__all__ = ["Row", "format_table", "run"]


@dataclass(frozen=True)
class Row:
    """One figure of the table: what, its value, against what, the ratio and its target."""

    section: str
    case: str
    value: float | None
    unit: str
    reference: float | None = None
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""


def _experiment(name: str, factor: float, sets=()) -> config.Config:
    raw = config.scale_times(config.read(catalog.resolve(name)), factor)
    raw.setdefault("name", name)
    return config.validate(raw, name, [config.overrides.parse(s) for s in sets])


def _physics(quick: bool) -> list[Row]:
    from deformbench.bench import physics

    rows = []
    for label, name, sets in physics.CASES:
        base = config.read(catalog.resolve(name))
        factor = (0.5 if quick else 4.0) / base["duration"]
        cfg = _experiment(name, factor, [*sets, f"control_dt={base['dt']}", "render.enabled=false"])
        first = label == physics.CASES[0][0]  # there also the floor of any Python controller
        r = physics.overhead(cfg, repeats=1 if quick else 3, least=first)
        rows.append(Row("1 physics-loop overhead", f"{label}, controller at every step", r["run_step_us"],
                        "us/step", r["bare_step_us"], r["ratio"], "<= 1.05", r["ratio"] <= 1.05,
                        f"{r['steps']} steps"))
        if first:
            rows.append(Row("1 physics-loop overhead", f"{label}: the least Python controller",
                            r["least_step_us"], "us/step", r["bare_step_us"], r["least_ratio"],
                            note="bare replay + reading q and one matrix product per step"))
    for label, name, sets in physics.SHIPPED_RATES:
        base = config.read(catalog.resolve(name))
        cfg = _experiment(name, (0.5 if quick else 4.0) / base["duration"], [*sets, "render.enabled=false"])
        r = physics.overhead(cfg, repeats=1 if quick else 4)
        rows.append(Row("1 physics-loop overhead", f"{label}, shipped rates", r["run_step_us"], "us/step",
                        r["bare_step_us"], r["ratio"], "<= 1.08", r["ratio"] <= 1.08,
                        f"{r['steps']} steps, controller every {cfg.control_every}"))
    return rows


def _kinematic(quick: bool) -> list[Row]:
    from deformbench.bench import kinematic

    rows = []
    for n in kinematic.SIZES:
        r = kinematic.throughput(n, min_time=0.02 if quick else 0.2)
        rows.append(Row("2 kinematic throughput", f"N = {n}: vs plain NumPy", r["robot_steps_per_s"],
                        "robot-steps/s", r["plain_robot_steps_per_s"], r["speedup_vs_plain"],
                        ">= 3" if n >= 10_000 else "", r["speedup_vs_plain"] >= 3 if n >= 10_000 else None,
                        f"{r['step_us']:.3g} us/step"))
        rows.append(Row("2 kinematic throughput", f"N = {n}: of bandwidth floor", r["step_us"], "us/step",
                        None, r["floor_fraction"], ">= 0.30" if n == 100_000 else "",
                        r["floor_fraction"] >= 0.30 if n == 100_000 else None))
    return rows


def _render(quick: bool) -> list[Row]:
    from deformbench.bench import render

    cfg = _experiment("paper_fig2_rod", (0.4 if quick else 4.0) / 30.0,
                      ["render.enabled=false", "render.width=320" if quick else "render.width=640",
                       "render.height=240" if quick else "render.height=480"])
    r = render.throughput(cfg)
    if "skipped" in r:
        return [Row("3 rendering", "video path vs bare renderer", None, "frames/s", note=r["skipped"])]
    return [Row("3 rendering", f"video path vs bare renderer, {cfg.render.width}x{cfg.render.height}",
                r["fps"], "frames/s", r["bare_fps"], r["ratio"], ">= 0.9", r["ratio"] >= 0.9,
                f"{r['frames']} frames")]


def _sweep(quick: bool) -> list[Row]:
    from deformbench.bench import sweep

    workers = os.cpu_count() or 1
    r = sweep.efficiency(workers, runs=4 if quick else 16, quick=quick)
    return [Row("4 sweep scaling", f"{r['runs']} runs on {workers} workers vs 1", r["wall_parallel"], "s",
                r["wall_serial"], r["efficiency"], ">= 0.85", r["efficiency"] >= 0.85,
                "efficiency = serial / (workers x parallel)")]


def _resolution(quick: bool) -> list[Row]:
    from deformbench.bench import resolution

    cfgs = {v: _experiment("paper_fig2_rod", (0.2 if quick else 1.0) / 30.0,
                           [f"object.vertices={v}", "object.radius=0.002", "render.enabled=false"])
            for v in resolution.VERTICES}
    r = resolution.scaling(cfgs)
    base = r["step_us"][resolution.VERTICES[0]]
    rows = [Row("5 object resolution", f"rod, {v} vertices", c, "us/step", base, c / base)
            for v, c in r["step_us"].items()]
    rows.append(Row("5 object resolution", "fitted exponent p (cost ~ V^p)", r["exponent"], ""))
    return rows


SECTIONS = (_physics, _kinematic, _render, _sweep, _resolution)


def run(quick: bool = False, progress=None) -> list[Row]:
    """Every section's rows. ``progress(section_index, total)`` is told before each section."""
    rows = []
    for i, section in enumerate(SECTIONS):
        if progress is not None:
            progress(i, len(SECTIONS))
        rows.extend(section(quick))
    return rows


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "NO"
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.3e}"


def format_table(rows: list[Row]) -> str:
    """The rows as one markdown table."""
    head = "| section | case | value | unit | reference | ratio | target | met | note |"
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        lines.append(f"| {r.section} | {r.case} | {_fmt(r.value)} | {r.unit} | {_fmt(r.reference)} | "
                     f"{_fmt(r.ratio)} | {r.target} | {_fmt(r.met)} | {r.note} |")
    return "\n".join(lines)


def write_json(rows: list[Row], path: Path, quick: bool) -> None:
    """The rows as JSON: {"quick": ..., "cpus": ..., "rows": [...]}."""
    from deformbench import __version__

    doc = {"version": __version__, "quick": quick, "cpus": os.cpu_count(), "rows": [asdict(r) for r in rows]}
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")
