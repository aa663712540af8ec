"""The rows of ``deformbench bench``: their statistics, table, JSON and ``--compare``.

A :class:`Row` keeps its samples: one tuple per round, (subject,) or (subject, reference) in the
row's unit. Everything printed is derived from them (:mod:`deformbench.bench.stats`): the
median value, the median reference, the median of the pairs' ratios with its min-max range and
the number of pairs. A row's target applies to its ratio when it has a reference, else to its
value. A row left for a later issue has no samples and says so instead of a number.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from deformbench.bench.stats import Spread, meets, spread, straddles
from deformbench.errors import Error

__all__ = ["BenchFileError", "Row", "compare", "format_table", "read", "summary_table", "to_json"]


class BenchFileError(Error, ValueError):
    """A file given to ``deformbench bench --compare`` that is not a bench JSON, or two that do
    not hold the same rows."""


@dataclass(frozen=True)
class Row:
    """One figure of the table.

    Attributes:
        samples: one tuple per round: (subject,) or (subject, reference), in ``unit``.
        inverse: the ratio is reference / subject (a fraction of a floor; a speed-up from
            times) instead of subject / reference.
        target: "<= B" or ">= B" on the ratio (on the value when there is no reference).
        issue: the issue that will measure this row; it has no samples until then.
        bound: the physical bound of the ratio ("<= B" or ">= B"; a run cannot beat bare
            replay of its inputs: ">= 1"); a median past it is flagged (:attr:`past_bound`).
    """

    section: str
    case: str
    unit: str
    samples: tuple[tuple[float, ...], ...] = ()
    inverse: bool = False
    target: str = ""
    note: str = ""
    issue: int | None = None
    bound: str = ""

    @classmethod
    def from_dict(cls, raw: dict) -> Row:
        """The row of a JSON object written by :func:`to_json` (its derived keys are ignored)."""
        known = {f.name for f in fields(cls)}
        row = {k: v for k, v in raw.items() if k in known}
        row["samples"] = tuple(tuple(float(x) for x in s) for s in raw["samples"])
        return cls(**row)

    @property
    def value(self) -> Spread | None:
        """The subject's samples; None for a row not yet measured."""
        return spread([s[0] for s in self.samples]) if self.samples else None

    @property
    def reference(self) -> Spread | None:
        """The reference's samples; None without a reference."""
        return spread([s[1] for s in self.samples]) if self.samples and len(self.samples[0]) > 1 else None

    @property
    def ratio(self) -> Spread | None:
        """The ratio of each pair (subject / reference, or its inverse); None without a reference."""
        if self.reference is None:
            return None
        return spread([r / s if self.inverse else s / r for s, r in self.samples])

    @property
    def judged(self) -> Spread | None:
        """What the target applies to: the ratio, else the value."""
        return self.ratio or self.value

    @property
    def met(self) -> bool | None:
        """Whether the median meets the target (never when it is past the row's physical bound:
        no target is met by a figure that cannot be); None without a target or samples."""
        if not (self.target and self.samples):
            return None
        return meets(self.judged.median, self.target) and not self.past_bound

    @property
    def straddles(self) -> bool | None:
        """Whether the range has ends on both sides of the target; None as for :attr:`met`."""
        return straddles(self.judged, self.target) if self.target and self.samples else None


    @property
    def past_bound(self) -> str:
        """"" while the median ratio respects :attr:`bound`; else whether its range says noise."""
        if not self.bound or self.ratio is None or meets(self.ratio.median, self.bound):
            return ""
        if straddles(self.ratio, self.bound):
            return f"median past its physical bound {self.bound}, within the range: noise"
        return f"the whole range past its physical bound {self.bound}: a measurement error"


def _fmt(x: float | None) -> str:
    if x is None:
        return ""
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.3e}"


def _range(s: Spread | None) -> str:
    return "" if s is None else f"{_fmt(s.low)} to {_fmt(s.high)}"


def _met(row: Row) -> str:
    if row.met is None:
        return ""
    return ("yes" if row.met else "NO") + (", range straddles it" if row.straddles else "")


def _unmeasured(row: Row) -> str:
    """What a row without samples shows instead of a number."""
    return "not measured" if row.issue is None else f"not yet measured (issue {row.issue})"


def format_table(rows: list[Row]) -> str:
    """The rows as one markdown table; the range and pairs are of the ratio (else the value)."""
    head = "| section | case | value | unit | reference | ratio | range | pairs | target | met | note |"
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        if not r.samples:
            lines.append(f"| {r.section} | {r.case} | {_unmeasured(r)} | {r.unit} |  |  |  |  | {r.target} |  | "
                         f"{r.note} |")
            continue
        ratio = r.ratio
        lines.append(f"| {r.section} | {r.case} | {_fmt(r.value.median)} | {r.unit} | "
                     f"{_fmt(r.reference.median if r.reference else None)} | "
                     f"{_fmt(ratio.median if ratio else None)} | {_range(r.judged)} | {r.judged.n} | "
                     f"{r.target} | {_met(r)} | {'; '.join(filter(None, (r.past_bound, r.note)))} |")
    return "\n".join(lines)


def summary_table(rows: list[Row]) -> str:
    """The rows with a target (the README's short table): case, median, range, target, met."""
    lines = ["| case | median | range | pairs | target | met |", "|---|---|---|---|---|---|"]
    for r in rows:
        if r.target and r.samples:
            what = "ratio" if r.ratio else r.unit
            lines.append(f"| {r.case} ({what}) | {_fmt(r.judged.median)} | {_range(r.judged)} | {r.judged.n} | "
                         f"{r.target} | {_met(r)} |")
    return "\n".join(lines)


def _stats(s: Spread | None) -> dict | None:
    return None if s is None else asdict(s)


def to_json(rows: list[Row], meta: dict) -> str:
    """``meta`` (effort, machine, versions, commit) and every row with all its samples and the
    statistics derived from them (for readers; :func:`read` derives them again)."""
    out = [asdict(r) | {"value_stats": _stats(r.value), "reference_stats": _stats(r.reference),
                        "ratio_stats": _stats(r.ratio), "met": r.met, "straddles": r.straddles,
                        "past_bound": r.past_bound} for r in rows]
    return json.dumps(meta | {"rows": out}, indent=2) + "\n"


def read(path: Path) -> tuple[dict, list[Row]]:
    """(meta, rows) of a ``deformbench bench --json`` file; BenchFileError naming ``path`` when
    it is missing or not one."""
    path = Path(path)
    fix = f"write one with `deformbench bench --json {path}`"
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise BenchFileError(f"{path}: no such file: {fix}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BenchFileError(f"{path}: cannot be read ({exc}): {fix}") from None
    except json.JSONDecodeError as exc:
        raise BenchFileError(f"{path}: not JSON ({exc.msg} at line {exc.lineno}): {fix}") from None
    try:
        rows = [Row.from_dict(r) for r in doc["rows"]]
        for r in rows:
            if r.samples and len({len(s) for s in r.samples}) != 1:
                raise ValueError("samples of unequal length")
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BenchFileError(f"{path}: not a bench JSON of this version (its rows: {exc}): {fix}") from None
    return {k: v for k, v in doc.items() if k != "rows"}, rows


def _yardstick(meta: dict) -> float | None:
    """The machine's yardstick at the start of a bench JSON's run, None if it holds none (a JSON
    from before it was recorded)."""
    machine = meta.get("machine")
    speed = machine.get("yardstick_start") if isinstance(machine, dict) else None
    return float(speed) if isinstance(speed, int | float) and speed > 0 else None


def _overlap(a: Spread, b: Spread) -> bool:
    return a.low <= b.high and b.low <= a.high


def _cell(row: Row) -> str:
    if not row.samples:
        return _unmeasured(row)
    s = row.judged
    return f"{_fmt(s.median)} ({_range(s)}, {s.n})"


def compare(before: Path, after: Path) -> str:
    """The change of every row that both bench JSONs ``before`` and ``after`` hold (markdown):
    the medians of the ratio (else the value) with their ranges, the change of the median and
    whether the two ranges overlap (when they do, the change may be noise). Rows in one file only
    (a bench --only, or another version's rows) are counted in a line below the table.
    BenchFileError when a file is not a bench JSON or the two share no row."""
    (meta_old, old), (meta_new, new) = read(before), read(after)
    key = {(r.section, r.case): r for r in old}
    other = {(r.section, r.case): r for r in new}
    if not key.keys() & other.keys():
        raise BenchFileError(f"{before} and {after} share no row: compare two runs of deformbench bench "
                             "(with the same --only sections)")
    lines = ["| section | case | before | after | change | ranges overlap |", "|---|---|---|---|---|---|"]
    for k, a in key.items():
        if k not in other:
            continue
        b = other[k]
        change = overlap = ""
        if a.samples and b.samples:
            change = f"{(b.judged.median / a.judged.median - 1) * 100:+.1f} %"
            overlap = "yes" if _overlap(a.judged, b.judged) else "no"
        lines.append(f"| {k[0]} | {k[1]} | {_cell(a)} | {_cell(b)} | {change} | {overlap} |")
    alone = [f"{len(keys)} only in {p}" for p, keys in ((before, key.keys() - other.keys()),
                                                        (after, other.keys() - key.keys())) if keys]
    if alone:
        lines += ["", f"Rows not compared: {'; '.join(alone)}."]
    speeds = [_yardstick(meta) for meta in (meta_old, meta_new)]
    if None not in speeds:
        lines += ["", f"The machine's yardstick (bench.machine.yardstick, at each run's start): {speeds[0]:g} s "
                      f"before, {speeds[1]:g} s after ({(speeds[1] / speeds[0] - 1) * 100:+.1f} %): a row in "
                      "seconds moves with it, a ratio much less."]
    return "\n".join(lines)
