"""`deformbench compare`: team laws measured against each other on the same scenes, over seeds.

A comparison is a sweep (:mod:`deformbench.sweep.engine`) over ``controller.law`` x ``seed``,
and over the values of any ``--with`` axes between them (``--with 'safety=null,{min_distance:
0.3}'``: every law without and with the safety filter): a column of the table is a law with one
value of each such axis, named ``law`` for the first values and ``law +key`` (``law +key=value``
when an axis has more than two values) for the others. A file with ``compare.arms`` compares
its named arms instead, each the file with its own overrides (key path -> value), over ``arm``
x ``seed``: a column is an arm.
At one seed every law starts from the same initial positions and sees the same noise draws: the
runner draws both from independent streams spawned from the seed, whatever the law. Seeds only
perturb what is random in the experiment (``team.initial.random``, noise): give random starts,
or every seed repeats one scene. Planar and 3D experiment files compare alike: the baselines run
in both dimensions (the ``standard`` and ``fix_size`` phases only) and the metrics read a 3D
team's ``rotation`` where a planar one has ``alpha_h``.

Besides the sweep's results.csv and runs/, the comparison folder holds:

- table.md: per law, the mean and 95 % confidence interval (Student t) of every metric of
  :data:`deformbench.metrics.COLUMNS` (the metrics and the violation counters) over the law's
  completed runs, the best mean in bold (by ``Metric.better``); a metric no run defines is left
  out;
- compare.png: gamma(t) / gamma(0) per law (mean over seeds, with a band from the smallest to
  the largest seed) above one box plot per metric.
- snapshots.png (planar teams): the team polygon of each column's first seed at the
  ``compare.snapshots`` times and at its first self-intersecting sample (the journal's Fig. 4).

With ``--paired BASE`` (:func:`paired`), table.md also compares every other law (or arm) with
BASE trial by trial: a trial is one seed at one value of each ``--with`` axis, and for every
trial both completed, the relative difference x / x_BASE - 1 of each metric; the table gives
its mean and 95 % Student-t interval over the trials.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from deformbench import collector, config, figures, laws, metrics, rundir
from deformbench.config import ConfigError, grid
from deformbench.config import overrides as _overrides
from deformbench.errors import Status
from deformbench.registry import did_you_mean
from deformbench.sweep import engine
from deformbench.sweep.stats import Estimate, format_number, mean_ci

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ARM_KEY", "LAW_KEY", "check_paired", "chosen", "figure", "paired", "plan", "snapshots", "table",
           "write"]

LAW_KEY = "controller.law"
#: The grid key of a comparison of named arms (``compare.arms``): its values are the arm names.
ARM_KEY = "arm"
TABLE = "table.md"
FIGURE = "compare.png"
SNAPSHOT_FIGURE = "snapshots.png"
#: The timeseries keys compare.png reads of every run (declared in :mod:`deformbench.timeseries`).
SERIES = ("t", "gamma")
#: The timeseries keys snapshots.png reads of each column's first seed.
SNAPSHOT_SERIES = ("t", "q", "H", "centroid", "team_self_intersects")
#: Snapshot times as fractions of the duration, when ``compare.snapshots`` gives none.
SNAPSHOT_FRACTIONS = (0.0, 1 / 27, 1 / 9, 1 / 3, 1.0)


def plan(path: str | Path, names: Sequence[str] | None, seeds: Sequence[int], overrides: Sequence[str] = (),
         progress: bool = False, variants: Sequence[tuple[str, list]] = ()) -> engine.Plan:
    """The sweep of a comparison: every law in ``names`` (None: the velocity laws,
    :func:`deformbench.laws.comparable`) at every seed, validated; with ``variants``, (key path,
    values) axes, at each of their values too (``--with``).

    A file with ``compare.arms`` compares its arms instead: ``names`` picks arms by name (None:
    every arm, in file order), each the file (after ``overrides``) with the arm's own overrides.

    Raises ConfigError for an empty, unknown or repeated law or arm, no seeds, more than
    :data:`grid.MAX_POINTS <deformbench.config.grid.MAX_POINTS>` runs, or a point the config
    refuses (e.g. a baseline with a ``rotate`` phase, ``affine`` with fewer than 4 robots, or 5 on a
    non-coplanar 3D shape); an arm the config refuses is named (``compare.arms.NAME``).
    ``progress``: a bar while validating (see :func:`engine.plan <deformbench.sweep.engine.plan>`).
    """
    arms = _arms(path, overrides)
    if arms is None:
        names = laws.comparable() if names is None else list(names)
        _check_laws(names)
        key, what, presets = LAW_KEY, "laws", None
    else:
        names = list(arms) if names is None else list(names)
        _check_arm_names(path, names, arms)
        for name in names:
            _check_arm(path, name, [*overrides, *arms[name]])
        key, what, presets = ARM_KEY, "arms", {ARM_KEY: arms}
    if not seeds:
        raise ConfigError("--seeds: give at least one seed")
    for variant, _ in variants:
        if variant in (LAW_KEY, ARM_KEY, "seed") or variant.startswith("compare"):
            raise ConfigError(f"--with {variant}: the {what} and seeds are --laws and --seeds")
    _check_size([*names] * math.prod(len(v) for _, v in variants), seeds, what)
    option = {key: "--laws", "seed": "--seeds", **{k: "--with" for k, _ in variants}}
    return engine.plan(path, [(key, names), *variants, ("seed", list(seeds))], overrides,
                       option=option, progress=progress, presets=presets)


def chosen(plan: engine.Plan) -> list[str]:
    """The laws, or arms, a planned comparison compares, in plan order."""
    key = _head(plan)
    return list(dict.fromkeys(p.params[key] for p in plan.points))


def _head(plan: engine.Plan) -> str:
    """The grid key of a comparison's columns: ``arm`` for arms, else ``controller.law``."""
    return ARM_KEY if ARM_KEY in plan.keys else LAW_KEY


def _check_laws(names: Sequence[str]) -> None:
    """ConfigError for an empty, unknown or repeated law, or none."""
    for name in names:
        if not name.strip():
            raise ConfigError(f"--laws: an empty name in {','.join(names)!r}; allowed: "
                              + ", ".join(laws.available()))
        try:
            laws.get(name)
        except ValueError as exc:
            raise ConfigError(f"--laws: {exc}") from None
    if len(set(names)) != len(names) or not names:
        raise ConfigError(f"--laws: give each law once, got {','.join(names) or 'none'}")


def _arms(path: str | Path, overrides: Sequence[str]) -> dict[str, list[config.Override]] | None:
    """The file's ``compare.arms`` (after ``overrides``): name -> its overrides, named
    ``compare.arms.NAME`` in errors; None when it has none."""
    base = config.load(path, overrides)
    if base.compare is None or base.compare.arms is None:
        return None
    return {name: [_overrides.at(key, value, f"compare.arms.{name}") for key, value in sets.items()]
            for name, sets in base.compare.arms.items()}


def _check_arm_names(path: str | Path, names: Sequence[str], arms: Mapping[str, list]) -> None:
    """ConfigError for an arm ``--laws`` names that the file does not have, a repeated one, or none."""
    hint = (f"its arms: {', '.join(arms)} (compare.arms; --set compare=null compares the laws "
            f"{', '.join(laws.comparable())} instead)")
    for name in names:
        if name not in arms:
            raise ConfigError(f"--laws: {path} has no arm {name!r}{did_you_mean(name, arms)}; {hint}")
    if len(set(names)) != len(names) or not names:
        raise ConfigError(f"--laws: give each arm once, got {','.join(names) or 'none'}; {hint}")


def _check_arm(path: str | Path, name: str, sets: Sequence[str | config.Override]) -> None:
    """ConfigError naming ``compare.arms.NAME`` when the file with the arm's overrides is refused."""
    try:
        config.load(path, sets)
    except ConfigError as exc:
        text = exc.detail if exc.source == str(path) else str(exc)
        raise ConfigError(f"{path}: compare.arms.{name}: {text}", source=str(path), at=exc.at, reason=exc.reason,
                          detail=f"compare.arms.{name}: {text}") from None


def _check_size(names: Sequence[str], seeds: Sequence[int], what: str = "laws") -> None:
    """ConfigError for more runs than one sweep takes, saying how many seeds fit."""
    runs = len(names) * len(seeds)
    if runs > grid.MAX_POINTS:
        fit = grid.MAX_POINTS // len(names)
        raise ConfigError(f"--seeds: {len(names)} {what} x {len(seeds)} seeds = {runs} runs, more than the "
                          f"{grid.MAX_POINTS} one comparison takes: give --seeds {fit} or less, or fewer --laws; "
                          "split more seeds over sweeps of seed ranges, each with its own --out "
                          f"(deformbench sweep FILE --grid {LAW_KEY}=... --grid seed={fit}:{2 * fit})")


def check_paired(plan: engine.Plan, base: str) -> None:
    """ConfigError unless ``base`` is one of the laws (or arms) ``plan`` compares, beside another."""
    names = chosen(plan)
    what = "laws" if _head(plan) == LAW_KEY else "arms"
    if base not in names:
        raise ConfigError(f"--paired: {base!r} is not one of the compared {what}{did_you_mean(base, names)}; "
                          f"give one of: {', '.join(names)}")
    if len(names) < 2:
        raise ConfigError(f"--paired {base}: nothing to pair it with: compare it with at least one other "
                          f"of the {what} (--laws)")


def write(report: engine.Report, command: str | None = None, paired_with: str | None = None) -> str:
    """Write table.md (with the paired comparison against ``paired_with``, a law or arm, when
    given), compare.png and, for a planar team, snapshots.png into the comparison folder; return
    the table."""
    text = table(report, command, paired_with)
    rundir.write_bytes(report.folder / TABLE, text.encode())
    rundir.write_bytes(report.folder / FIGURE, figure(report))
    png = snapshots(report)
    if png is not None:
        rundir.write_bytes(report.folder / SNAPSHOT_FIGURE, png)
    return text


def _variant_keys(report: engine.Report) -> list[str]:
    return [k for k in report.plan.keys if k not in (_head(report.plan), "seed")]


def _columns(report: engine.Report) -> dict[str, str]:
    """point name -> its table column: its law (or arm), and the ``--with`` values past each axis's
    first (read from the plan's points: rows resumed from results.csv hold their values as text)."""
    keys, head = _variant_keys(report), _head(report.plan)
    planned = {p.name: p.params for p in report.plan.points}
    params = [planned.get(row["point"], row) for row in report.rows]
    values = {key: list(dict.fromkeys(grid.yaml_text(p[key]) for p in params)) for key in keys}
    out = {}
    for row, p in zip(report.rows, params):
        label = p[head]
        for key in keys:
            value = grid.yaml_text(p[key])
            if value != values[key][0]:
                label += f" +{key.split('.')[-1]}" + (f"={value}" if len(values[key]) > 2 else "")
        out[row["point"]] = label
    return out


def _laws(report: engine.Report, columns: dict[str, str]) -> list[str]:
    """The table's columns (laws, with their --with variants), in plan order."""
    return list(dict.fromkeys(columns[row["point"]] for row in report.rows))


def _completed(report: engine.Report, columns: dict[str, str], law: str) -> list[dict]:
    return [r for r in report.rows if columns[r["point"]] == law and r["status"] == Status.COMPLETED]


def _estimates(report: engine.Report, columns: dict[str, str]) -> list[tuple[metrics.Metric, dict[str, Estimate]]]:
    """(metric, law -> estimate) for every metric that some completed run defines."""
    names = _laws(report, columns)
    done = {law: _completed(report, columns, law) for law in names}
    out = []
    for m in metrics.COLUMNS:
        per_law = {law: mean_ci(r[m.name] for r in done[law]) for law in names}
        if any(e.n for e in per_law.values()):
            out.append((m, per_law))
    return out


def _best(metric: metrics.Metric, per_law: dict[str, Estimate]) -> set[str]:
    """The laws whose mean, as shown (3 significant digits), is best; none when the metric has
    no direction or every law shows the same mean."""
    means = {law: float(format_number(e.mean)) for law, e in per_law.items() if e.mean is not None}
    if metric.better is None or len(means) < 2 or len(set(means.values())) == 1:
        return set()
    best = (min if metric.better == "lower" else max)(means.values())
    return {law for law, v in means.items() if v == best}


def _trials(report: engine.Report) -> dict[str, dict[tuple[str, ...], dict]]:
    """law (or arm) -> trial -> its completed row; a trial is the run's other parameters (its
    seed and ``--with`` values, as YAML text), read from the plan's points as in :func:`_columns`."""
    head = _head(report.plan)
    keys = [k for k in report.plan.keys if k != head]
    planned = {p.name: p.params for p in report.plan.points}
    out: dict[str, dict[tuple[str, ...], dict]] = {}
    for row in report.rows:
        if row["status"] == Status.COMPLETED:
            p = planned.get(row["point"], row)
            out.setdefault(p[head], {})[tuple(grid.yaml_text(p[k]) for k in keys)] = row
    return out


def _relative(x: float | None, base: float | None) -> float | None:
    """x / base - 1, None when either is undefined or not finite or base is 0."""
    if x is None or base is None or not (math.isfinite(x) and math.isfinite(base)) or base == 0:
        return None
    return x / base - 1.0


def paired(report: engine.Report, base: str) -> tuple[dict[str, int], list[tuple[metrics.Metric, dict[str, Estimate]]]]:
    """Every other law (or arm) against ``base``, trial by trial.

    A trial is one seed at one value of each ``--with`` axis; for every trial that both the law
    and ``base`` completed, the relative difference x / x_base - 1 of each metric (left out
    where either is undefined or x_base = 0). Returns (law -> its trials paired with base,
    [(metric, law -> mean and 95 % Student-t interval of the relative differences)]) for every
    metric some pair defines; laws in plan order.
    """
    trials = _trials(report)
    ref = trials.get(base, {})
    others = {law: {t: (row, ref[t]) for t, row in runs.items() if t in ref}
              for law, runs in trials.items() if law != base}
    pairs = {law: len(both) for law, both in others.items()}
    out = []
    for m in metrics.COLUMNS:
        per_law = {law: mean_ci(_relative(x[m.name], b[m.name]) for x, b in both.values())
                   for law, both in others.items()}
        if any(e.n for e in per_law.values()):
            out.append((m, per_law))
    return pairs, out


def _percent(x: float) -> str:
    """A relative difference as a signed percentage, three significant digits."""
    return ("+" if x > 0 else "") + format_number(100.0 * x) + " %"


def _paired_cell(e: Estimate, pairs: int) -> str:
    """``mean [low, high]`` in %, the mean alone for one pair, ``–`` for none; (k/n) when only k
    of the n pairs define the difference."""
    if e.mean is None:
        return "–"
    cell = _percent(e.mean)
    if e.half_width is not None:
        cell += f" [{_percent(e.mean - e.half_width)}, {_percent(e.mean + e.half_width)}]"
    return cell + (f" ({e.n}/{pairs})" if e.n < pairs else "")


def _paired_lines(report: engine.Report, base: str) -> list[str]:
    """table.md's section of :func:`paired`: metrics as rows, the other laws (or arms) as columns."""
    pairs, rows = paired(report, base)
    names = list(pairs)
    lines = [f"## Paired against {base}", "",
             f"For every trial (a seed at one value of each --with axis) that both completed: the "
             f"relative difference x / x_{base} - 1 of each metric; its mean and [95 % Student-t "
             f"interval] over the trials, in %. (k/n): only k of the n pairs define it (x_{base} = 0 "
             "or undefined in the others).",
             "",
             "| metric | better | " + " | ".join(names) + " |",
             "|---|---|" + "---|" * len(names),
             "| trials paired | | " + " | ".join(str(pairs[law]) for law in names) + " |"]
    for m, per_law in rows:
        cells = [_paired_cell(per_law[law], pairs[law]) for law in names]
        lines.append(f"| `{m.name}` | {m.better or ''} | " + " | ".join(cells) + " |")
    return lines


def table(report: engine.Report, command: str | None = None, paired_with: str | None = None) -> str:
    """table.md: metrics as rows, laws as columns, mean ± 95 % CI half-width, best in bold; with
    ``paired_with`` (a law or arm), the section of :func:`paired` against it after the legend."""
    columns = _columns(report)
    names = _laws(report, columns)
    seeds = len({row["seed"] for row in report.rows})
    kind = "law" if _head(report.plan) == LAW_KEY else "arm"
    what = kind + "s" + (" and variants" if _variant_keys(report) else "")
    lines = [f"# {report.plan.name}: {len(names)} {what} x {seeds} seeds", ""]
    if command:
        lines += [f"Produced by `{command}`.", ""]
    lines += [
        f"Mean ± half-width of the 95 % confidence interval (Student t) over each {kind}'s completed "
        "runs; the best mean in **bold** (lower is better unless the metric says higher). "
        "(k/n): only k of the n completed runs define the metric.",
        "",
        "| metric | better | " + " | ".join(names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    totals = {law: sum(columns[r["point"]] == law for r in report.rows) for law in names}
    completed = {law: len(_completed(report, columns, law)) for law in names}
    lines.append("| runs completed | | " + " | ".join(f"{completed[law]}/{totals[law]}" for law in names) + " |")
    legend = []
    for m, per_law in _estimates(report, columns):
        best = _best(m, per_law)
        cells = []
        for law in names:
            e, done = per_law[law], completed[law]
            cell = e.format() + (f" ({e.n}/{done})" if e.n < done else "")
            cells.append(f"**{cell}**" if law in best else cell)
        lines.append(f"| `{m.name}` | {m.better or ''} | " + " | ".join(cells) + " |")
        legend.append(f"- `{m.name}`: {m.description}")
    failed = [r for r in report.rows if r["status"] != Status.COMPLETED]
    notes = [f"- {r['point']}: {r['status']}: {r['message']}" for r in failed]
    lines += ["", *legend]
    if paired_with is not None:
        lines += ["", *_paired_lines(report, paired_with)]
    if notes:
        lines += ["", "Runs that did not complete (left out of the statistics):", *notes]
    return "\n".join(lines) + "\n"


def _gamma_ratios(report: engine.Report, columns: dict[str, str], law: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t (T,), gamma / gamma(0) (S, T)) over the seeds of a law that ran, NaN past a run's end."""
    series = []
    for row in report.rows:
        if columns[row["point"]] == law and row["status"] in engine.FINISHED:
            ts = rundir.read_timeseries(report.folder / engine.RUNS / row["point"], SERIES)
            if len(ts["t"]) and ts["gamma"][0] > 0:
                series.append((ts["t"], ts["gamma"] / ts["gamma"][0]))
    if not series:
        return None
    t = max((s[0] for s in series), key=len)
    ratios = np.full((len(series), len(t)), np.nan)
    for k, (_, g) in enumerate(series):
        ratios[k, :len(g)] = g
    return t, ratios


def boxed(report: engine.Report) -> list[tuple[metrics.Metric, list[list[float]]]]:
    """The box plots of compare.png: (metric, its defined values in each law's completed runs, one
    list per law in table order) for every metric whose value differs between runs. One equal in
    every run (a counter at 0, say) has its row in table.md and no panel: a box plot of one value
    compares nothing."""
    columns = _columns(report)
    done = [_completed(report, columns, law) for law in _laws(report, columns)]
    out = []
    for m in metrics.COLUMNS:
        values = [[r[m.name] for r in rows if r[m.name] is not None] for rows in done]
        if len({x for v in values for x in v}) > 1:  # two values at least: the metric is defined, too
            out.append((m, values))
    return out


def _png(build: Callable[[engine.Report], Figure | None], report: engine.Report) -> bytes | None:
    """The figure ``build(report)`` as PNG bytes at 90 dpi, built and drawn under
    :data:`deformbench.figures.RASTER` (None when it draws none)."""
    import matplotlib

    with matplotlib.rc_context(figures.RASTER), collector.paused():
        fig = build(report)
        if fig is None:
            return None
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90)
    return buf.getvalue()


def figure(report: engine.Report) -> bytes:
    """compare.png: gamma / gamma(0) over time per law (mean, min-max band), and the box plots of
    :func:`boxed`."""
    return _png(_figure, report)


def _figure(report: engine.Report) -> Figure:
    """The Figure of :func:`figure`."""
    from matplotlib.figure import Figure

    columns = _columns(report)
    names = _laws(report, columns)
    colors = {law: f"C{k % 10}" for k, law in enumerate(names)}
    dashes = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (8, 2))]  # overlapping laws stay visible
    estimates = boxed(report)
    cols = 5
    rows = math.ceil(len(estimates) / cols)
    height = 5.0 + 3.3 * rows
    fig = Figure(figsize=(17, height))  # margins in inches: a layout engine doubles the drawing time
    grid = fig.add_gridspec(1 + rows, cols, height_ratios=[1.7] + [1] * rows, left=0.05, right=0.99,
                            top=1 - 0.45 / height, bottom=1.0 / height, wspace=0.28, hspace=0.75)
    ax = fig.add_subplot(grid[0, :])
    for law in names:
        data = _gamma_ratios(report, columns, law)
        if data is None:
            continue
        t, ratios = data
        with np.errstate(all="ignore"):
            mean, lo, hi = (np.nanmean(ratios, 0), np.nanmin(ratios, 0), np.nanmax(ratios, 0))
        k = names.index(law)
        ax.plot(t, mean, color=colors[law], lw=2.2, ls=dashes[k % len(dashes)], label=f"{law} ({len(ratios)} runs)")
        ax.fill_between(t, lo, hi, color=colors[law], alpha=0.15, lw=0)
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("gamma / gamma(0)")
    ax.set_title(f"{report.plan.name}: deformation over time, mean over seeds (band: smallest to largest)")
    ax.grid(True, which="major", alpha=0.3)
    if ax.lines:
        ax.legend(loc="best", fontsize=9)
    for k, (m, values) in enumerate(estimates):
        box = fig.add_subplot(grid[1 + k // cols, k % cols])
        parts = box.boxplot([v if v else [np.nan] for v in values], patch_artist=True, widths=0.6,
                            medianprops={"color": "black"})
        for patch, law in zip(parts["boxes"], names):
            patch.set_facecolor(colors[law])
            patch.set_alpha(0.5)
        box.set_xticks(range(1, len(names) + 1), names, rotation=35, ha="right", fontsize=8)
        flat = [x for v in values for x in v]
        if flat and min(flat) > 0 and max(flat) > 100 * min(flat):  # spans decades
            box.set_yscale("log")
        arrow = {"lower": " (lower is better)", "higher": " (higher is better)"}.get(m.better, "")
        box.set_title(m.name + arrow, fontsize=9)
        box.tick_params(axis="y", labelsize=8)
        box.grid(True, axis="y", alpha=0.3)
    return fig


def _first_runs(report: engine.Report, columns: dict[str, str]) -> dict[str, str | None]:
    """column -> the point of its first seed, None when that run did not finish."""
    planned = {p.name: p.params for p in report.plan.points}
    rows = [(row, planned.get(row["point"], row)) for row in report.rows]
    first = min(int(p["seed"]) for _, p in rows)
    out: dict[str, str | None] = {}
    for row, p in rows:
        if int(p["seed"]) == first:
            out[columns[row["point"]]] = row["point"] if row["status"] in engine.FINISHED else None
    return out


def _snapshot_times(cfg: config.Config) -> list[float]:
    """The snapshot times of a run, s: ``compare.snapshots``, or SNAPSHOT_FRACTIONS of its duration."""
    times = None if cfg.compare is None else cfg.compare.snapshots
    return list(times) if times is not None else [f * cfg.duration for f in SNAPSHOT_FRACTIONS]


def _panels(data: dict[str, np.ndarray], times: Sequence[float]) -> list[tuple[int, bool]]:
    """(sample index, whether it is the first self-intersecting sample) of each panel of a run:
    the sample nearest each time the run reached, then its first self-intersecting sample when
    that is not one of them."""
    t = data["t"]
    picks = list(dict.fromkeys(int(np.argmin(np.abs(t - x))) for x in times if x <= t[-1] + 1e-9))
    crossing = np.flatnonzero(data["team_self_intersects"])
    first = int(crossing[0]) if len(crossing) else None
    return [(k, k == first) for k in picks] + ([(first, True)] if first is not None and first not in picks else [])


def snapshots(report: engine.Report) -> bytes | None:
    """snapshots.png (as the journal's Fig. 4): one row per column (law or arm) of its first seed's
    run, the team polygon (robots in order, closed) and the fitted desired shape H c_io + q_o at
    each snapshot time, with a last panel at the first self-intersecting sample of a run that has
    one; self-intersecting snapshots drawn red. None for a 3D team."""
    return _png(_snapshots, report)


def _snapshots(report: engine.Report) -> Figure | None:
    """The Figure of :func:`snapshots` (None for a 3D team)."""
    from matplotlib.figure import Figure

    columns = _columns(report)
    runs = _first_runs(report, columns)
    cfgs = {col: config.validate(report.plan.configs[point], point) for col, point in runs.items() if point}
    if any(cfg.dim != 2 for cfg in cfgs.values()):
        return None
    data = {col: rundir.read_timeseries(report.folder / engine.RUNS / runs[col], SNAPSHOT_SERIES) for col in cfgs}
    data = {col: d for col, d in data.items() if len(d["t"])}
    panels = {col: _panels(d, _snapshot_times(cfgs[col])) for col, d in data.items()}
    width = max([len(p) for p in panels.values()] or [1])
    seen = np.concatenate([d["q"].reshape(-1, 2) for d in data.values()] or [np.zeros((1, 2))])
    seen = seen[np.all(np.isfinite(seen), axis=1)]
    lo, hi = seen.min(axis=0), seen.max(axis=0)
    centre, half = (lo + hi) / 2, 0.55 * float(np.max(hi - lo)) + 1e-3
    size = (2.7 * width + 0.6, 2.7 * len(runs) + 0.7)
    fig = Figure(figsize=size)  # margins in inches: a layout engine doubles the drawing time
    fig.suptitle(f"{report.plan.name}: team polygon (robots in order, closed; square: robot 0) and fitted "
                 "desired shape H c_io + q_o (grey), first seed; red: self-intersecting", fontsize=10,
                 y=1 - 0.12 / size[1])
    cells = fig.add_gridspec(len(runs), width, left=0.75 / size[0], right=1 - 0.1 / size[0],
                             top=1 - 0.55 / size[1], bottom=0.35 / size[1], wspace=0.12, hspace=0.3)
    for r, col in enumerate(runs):
        for k, (index, first_crossing) in enumerate(panels.get(col, [])):
            ax = fig.add_subplot(cells[r, k])
            _snapshot(ax, data[col], cfgs[col].team.shape.c, index, first_crossing)
            ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half))
            if k == 0:
                count = int(data[col]["team_self_intersects"].sum())
                ax.set_ylabel(f"{col}\n{count} self-intersecting samples", fontsize=9)
        if col not in data:
            ax = fig.add_subplot(cells[r, 0])
            ax.text(0.5, 0.5, "no finished run", ha="center", transform=ax.transAxes)
            ax.set(xticks=[], yticks=[], ylabel=col)
    return fig


def _snapshot(ax, data: dict[str, np.ndarray], c: np.ndarray, k: int, first_crossing: bool) -> None:
    """One panel: robot paths up to sample k, the team polygon, robots (robot 0 a square) and the
    desired points c (N, 2) fitted to the team, red where the polygon self-intersects."""
    q = data["q"]
    crossed = bool(data["team_self_intersects"][k])
    color = "C3" if crossed else "C0"
    for i in range(q.shape[1]):
        ax.plot(q[:k + 1, i, 0], q[:k + 1, i, 1], "-", color="0.15", lw=0.6, alpha=0.6)
    ax.plot(*figures.outline(figures.fitted(c, data["H"][k], data["centroid"][k])).T, "-", color="0.6", lw=1.2)
    ax.plot(*figures.outline(q[k]).T, "--", color=color, lw=1.4)
    ax.scatter(q[k, 1:, 0], q[k, 1:, 1], s=22, color=color, zorder=3, edgecolors="k", linewidths=0.5)
    ax.scatter(q[k, :1, 0], q[k, :1, 1], s=34, marker="s", color=color, zorder=4, edgecolors="k", linewidths=0.5)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    title = f"t = {data['t'][k]:.3g} s" + (": first self-intersection" if first_crossing else
                                            ", self-intersecting" if crossed else "")
    ax.set_title(title, fontsize=8, color="C3" if crossed else "black")
