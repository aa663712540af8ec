"""``deformbench bench``: the cost of every layer, each as a ratio against a reference measured
in the same run, so the figures compare across machines.

Every row is measured in interleaved rounds (subject, reference, subject, reference, ...: see
:mod:`deformbench.bench.stats`) after a warm-up, and reports the median of the pairs' ratios
with their range and number; a target is met when the median meets it. Sections (targets from
the project's issues on benchmarks):

1. physics-loop overhead: a full run's time per step over bare ``mj_step`` replaying its inputs,
   with the controller at every physics step (<= 1.05) and at the experiments' own rates
   (100 Hz over 500 Hz physics: <= 1.08), and the floor of any per-step Python controller
   (bare ``mj_step`` plus one matrix product);
2. kinematic throughput of the standard law: robot-steps/s against a plain NumPy step (>= 3x at
   N >= 1e4) and against the memory-bandwidth floor (>= 30 % at N = 1e5);
3. rendering: deformbench's video path over bare ``mujoco.Renderer`` + encoding (>= 0.9);
4. sweep scaling: parallel efficiency on all cores against one worker (>= 0.85);
5. object resolution: the rod's step cost at 20..160 vertices and its fitted exponent;
6. where users wait: ``make demo`` in its parts (simulation, rendering, encoding, figure) and
   the whole ``deformbench run`` command against the same run without a recorder;
7. the safety filter (on against off, same run), the braking-distance barrier filter per call
   among three obstacles (<= 1 ms at N = 5; against its own Clarabel solve at N = 4 .. 100:
   :mod:`deformbench.bench.barrier`), the journal's decoupled law against the standard law per
   kinematic step (<= 1.5 at N = 4 and 1e4) and its MSM sheet (>= 10 000 kinematic steps/s;
   :mod:`deformbench.bench.journal`), and the rows the next issues fill.

``Effort.quick`` shortens every measurement and takes fewer rounds (CI runs it); the figures are
then noisier, the table complete. Nothing here asserts a speed: the table reports, the reader
judges.
"""

from __future__ import annotations

import os

from deformbench import catalog, config
from deformbench.bench.report import BenchFileError, Row, compare, format_table, read, summary_table, to_json
from deformbench.bench.stats import Effort, rounds

__all__ = ["SECTIONS", "BenchFileError", "Effort", "Row", "compare", "format_table", "meta", "read", "run",
           "summary_table", "to_json"]

#: Rows left for the next issues to fill: (case, unit, issue).
PENDING: tuple[tuple[str, str, int], ...] = ()  # none now: issues 23 and 24 filled theirs


def _experiment(name: str, seconds: float, sets=()) -> config.Config:
    """The shipped experiment ``name`` shortened to ``seconds`` of simulated time, with ``sets``."""
    raw = config.read(catalog.resolve(name))
    raw = config.scale_times(raw, seconds / raw["duration"])
    raw.setdefault("name", name)
    return config.validate(raw, name, [config.overrides.parse(s) for s in sets])


def _seconds(effort: Effort) -> float:
    """Simulated seconds of a physics run measured whole."""
    return 0.5 if effort.quick else 4.0


def _us(pairs) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(x * 1e6 for x in p) for p in pairs)


#: Least rounds of a physics-loop row: a pair is a run of about a second with its replay taking
#: the same steps between the run's (:meth:`physics.Replay.interleaved`). With 15 rounds two
#: full runs on one idle machine put a row's medians up to 6.4 % apart (issue 25).
PHYSICS_ROUNDS = 31


def _physics(effort: Effort) -> list[Row]:
    from deformbench.bench import physics

    section, rows, effort = "1 physics-loop overhead", [], effort.at_least(PHYSICS_ROUNDS)
    for label, name, sets in physics.CASES:
        cfg = _experiment(name, _seconds(effort), [*sets, f"control_dt={config.read(catalog.resolve(name))['dt']}",
                                                   "render.enabled=false"])
        replay = physics.Replay(cfg)
        pairs = rounds([lambda cfg=cfg, replay=replay: replay.interleaved(cfg)], effort)
        rows.append(Row(section, f"{label}, controller at every step", "us/step", _us(pairs), target="<= 1.05",
                        note=f"{cfg.steps} steps", bound=">= 1"))
        if label == physics.CASES[0][0]:  # there also the floor of any Python controller
            rows.append(Row(section, f"{label}: the least Python controller", "us/step",
                            _us(rounds([replay.least], effort)),
                            note="bare replay + reading q and one matrix product per step", bound=">= 1"))
    for label, name, sets, target in physics.SHIPPED_RATES:
        cfg = _experiment(name, _seconds(effort), [*sets, "render.enabled=false"])
        replay = physics.Replay(cfg)
        pairs = rounds([lambda cfg=cfg, replay=replay: replay.interleaved(cfg)], effort)
        rows.append(Row(section, f"{label}, shipped rates", "us/step", _us(pairs), target=target,
                        note=f"{cfg.steps} steps, controller every {cfg.control_every}", bound=">= 1"))
    return rows


def _kinematic(effort: Effort) -> list[Row]:
    from deformbench.bench import kinematic

    section, rows = "2 kinematic throughput", []
    for n in kinematic.SIZES:
        m = kinematic.measures(n, min_time=0.02 if effort.quick else 0.2)
        speed = rounds([m["ours"], m["plain"]], effort)
        rows.append(Row(section, f"N = {n}: vs plain NumPy", "robot-steps/s",
                        tuple((n / ours, n / plain) for ours, plain in speed), target=">= 3" if n >= 10_000 else ""))
        floor = rounds([m["ours"], m["floor"]], effort)
        rows.append(Row(section, f"N = {n}: of bandwidth floor", "us/step", _us(floor), inverse=True,
                        target=">= 0.30" if n == 100_000 else "",
                        note="ratio: floor / ours", bound="<= 1"))
    return rows


def _render(effort: Effort) -> list[Row]:
    import tempfile

    from deformbench.bench import render

    w, h = (320, 240) if effort.quick else (640, 480)
    cfg = _experiment("paper_fig2_rod", 0.4 if effort.quick else 4.0,
                      ["render.enabled=false", f"render.width={w}", f"render.height={h}"])
    case = f"video path vs bare renderer, {w}x{h}"
    with tempfile.TemporaryDirectory() as tmp:
        frames = render.Frames(cfg, tmp)
        if frames.skipped is not None:
            return [Row("3 rendering", case, "frames/s", note=frames.skipped)]
        pairs = rounds([frames.ours, frames.bare], effort)
    return [Row("3 rendering", case, "frames/s", tuple(pairs), target=">= 0.9", note=f"{frames.frames} frames")]


def _sweep(effort: Effort) -> list[Row]:
    from deformbench.bench import sweep

    workers = os.cpu_count() or 1
    runs = 4 if effort.quick else 16
    pairs = sweep.efficiency(workers, runs, effort)
    return [Row("4 sweep scaling", f"{runs} runs on {workers} workers vs 1", "s", tuple(pairs), inverse=True,
                target=">= 0.85", note="reference: serial wall / workers (drift-cancelled); ratio: efficiency")]


def _resolution(effort: Effort) -> list[Row]:
    from deformbench.bench import resolution

    section = "5 object resolution"
    cfgs = {v: _experiment("paper_fig2_rod", 0.2 if effort.quick else 1.0,
                           [f"object.vertices={v}", "object.radius=0.002", "render.enabled=false"])
            for v in resolution.VERTICES}
    per_round = resolution.scaling(cfgs, effort)
    rows = [Row(section, f"rod, {v} vertices", "us/step", _us((r[i], r[0]) for r in per_round),
                note=f"reference: {resolution.VERTICES[0]} vertices")
            for i, v in enumerate(resolution.VERTICES)]
    rows.append(Row(section, "fitted exponent p (cost ~ V^p)", "",
                    tuple((resolution.exponent(resolution.VERTICES, r),) for r in per_round)))
    return rows


def _waiting(effort: Effort) -> list[Row]:
    from deformbench.bench import waiting

    section = "6 where users wait"
    seconds = 2.0 if effort.quick else 30.0  # make demo: the shipped 30 s
    cfg = _experiment("paper_fig2_rod", seconds)
    parts = waiting.demo(cfg, _experiment("paper_fig2_rod", 0.4), effort)
    whole = not effort.quick  # the targets are the whole demo's: a shortened one has none
    note = "paper_fig2_rod" if whole else f"paper_fig2_rod shortened to {seconds:g} s: no target"
    rows = [Row(section, f"make demo: {part}", "s", tuple((p[i],) for p in parts), target=target if whole else "",
                note=note)
            for i, (part, target) in enumerate((("simulation", ""), ("rendering", ""), ("encoding", ""),
                                                ("figure.png", "<= 1")))]
    rows.append(Row(section, "make demo: the four parts", "s", tuple((sum(p),) for p in parts),
                    target="<= 30" if whole else "", note=f"{note}; `make demo` adds start-up and writing the files"))
    raw = _experiment("paper_fig2_rod", _seconds(effort), ["render.enabled=false"]).model_dump(mode="json",
                                                                                              exclude_none=True)
    rows.append(Row(section, "deformbench run, shipped rates, vs the run without a recorder", "s",
                    tuple(waiting.command(raw, effort)),
                    note=f"{_seconds(effort):g} s of the rod, no video; reference: env + policy rollout in process"))
    return rows


def _next(effort: Effort) -> list[Row]:
    from deformbench.bench import physics

    section = "7 safety and next issues"
    on, off = (_experiment("compare_crowded", 1.0 if effort.quick else 8.0, [s])
               for s in ("safety={min_distance: 0.2, max_speed: 1.0}", "safety=null"))
    pairs = rounds([lambda: physics.run_step(on), lambda: physics.run_step(off)], effort)
    rows = [Row(section, "safety filter (QP) on vs off, kinematic N = 8", "us/step", _us(pairs),
                note=f"compare_crowded, {on.steps} steps, a QP every step")]
    return rows + _barriers(effort, section) + _journal(effort, section) + _recorded(effort, section) + [
        Row(section, case, unit, issue=issue) for case, unit, issue in PENDING]


def _recorded(effort: Effort, section: str) -> list[Row]:
    """A recorded rope replayed against real time, one core (issue 24; :mod:`deformbench.bench.recorded`)."""
    from deformbench.bench import recorded

    seconds = 1.0 if effort.quick else 5.0
    return [Row(section, "replay of a recorded rope vs real time, one core", "x real time",
                tuple(recorded.speeds(seconds, effort)), target=">= 2",
                note=f"deformbench replay of a synthetic DLO1-like rope ({recorded.MARKERS} markers, "
                     f"{seconds:g} s at {recorded.RATE:g} Hz): plan, run, files and figure")]


def _barriers(effort: Effort, section: str) -> list[Row]:
    """The braking-distance barrier filter per call among three obstacles, against Clarabel on
    its program (issue 23; :mod:`deformbench.bench.barrier`): the call itself at N = 5, whose
    target is the issue's (<= 1 ms), and the ratio at every N and at N = 5 with virtual agents."""
    from deformbench.bench import barrier

    rows = []
    for n in barrier.CASES:
        pairs = _us(barrier.calls(n, effort))
        note = "double integrators, 3 obstacles (2 moving) and bounds, D_min and D_max on every pair"
        if n == 5:
            rows.append(Row(section, "barrier filter (QP) per call, 3 obstacles, N = 5", "us/call",
                            tuple((p[0],) for p in pairs), target="<= 1000", note=note + "; the paper: about 3 ms"))
        rows.append(Row(section, f"barrier filter (QP) vs its Clarabel solve, 3 obstacles, N = {n}", "us/call", pairs,
                        note=note + "; reference: Clarabel on the same program, built once"))
        if n == 5:
            k = barrier.VIRTUAL
            rows.append(Row(section, f"barrier filter (QP) vs its Clarabel solve, 3 obstacles, N = 5, {k} virtual "
                            "agents an edge", "us/call", _us(barrier.calls(n, effort, k)),
                            note=note + f"; {5 * k} virtual agents (herguedas_pentagon's), a row each per obstacle"))
    return rows


def _journal(effort: Effort, section: str) -> list[Row]:
    """The journal's decoupled law against the standard law, and its MSM sheet (issue 22)."""
    from deformbench.bench import journal

    rows = []
    for n, alpha_g in journal.LAW_CASES:
        rows.append(Row(section, f"decoupled law (eq. 18) vs standard, kinematic N = {n:g}, alpha_g = {alpha_g:g}",
                        "us/step", _us(journal.decoupled(n, alpha_g, effort)), target="<= 1.5",
                        note="one Environment.step each, same plant and start; alpha_h = alpha_0 = alpha_theta "
                             "= alpha_s = 1, all three targets"))
    step = journal.msm_step(effort)
    name = journal.MSM_EXPERIMENT
    rows.append(Row(section, f"MSM sheet 10 x 10 ({name}) vs without the object, kinematic step", "steps/s",
                    tuple(step), note="one Environment.step under its own law; ratio: the speed kept"))
    rows.append(Row(section, f"MSM sheet 10 x 10 ({name}), kinematic step", "steps/s", tuple((a,) for a, _ in step),
                    target=">= 10000", note="the pairs' first halves"))
    run, steps = journal.msm_run(effort)
    rows.append(Row(section, f"MSM sheet 10 x 10 ({name}) vs without the object, whole run recording every step",
                    "steps/s", tuple(run), note=f"runner.execute wall time (loop + derived records), {steps} steps"))
    return rows


#: The sections by name, in the order of the module docstring (``bench --only NAME``).
SECTIONS = {"physics": _physics, "kinematic": _kinematic, "render": _render, "sweep": _sweep,
            "resolution": _resolution, "waiting": _waiting, "next": _next}


def run(effort: Effort, progress=None, only=None) -> list[Row]:
    """The rows of every section, or of the sections named in ``only`` (names of
    :data:`SECTIONS`; ValueError for an unknown one). ``progress(section_index, total)`` is told
    before each section."""
    chosen = list(SECTIONS) if only is None else list(dict.fromkeys(only))
    unknown = [name for name in chosen if name not in SECTIONS]
    if unknown:
        raise ValueError(f"unknown bench section {unknown[0]!r}; the sections are: {', '.join(SECTIONS)}")
    rows = []
    for i, name in enumerate(chosen):
        if progress is not None:
            progress(i, len(chosen))
        rows.extend(SECTIONS[name](effort))
    return rows


def meta(effort: Effort, load_start: float, yardstick_start: float) -> dict:
    """What the JSON says beside the rows: the effort, the machine (its load and speed,
    :func:`~deformbench.bench.machine.yardstick`, at the start as given and now), the versions
    and the git commit (None outside a git checkout)."""
    from deformbench.bench import machine

    return {"quick": effort.quick, "repeat": effort.repeat, "budget": effort.budget,
            "machine": machine.machine(load_start, yardstick_start), "versions": machine.versions(),
            "commit": machine.commit()}
