"""Statistics over the runs of a sweep: means with Student-t confidence intervals, text tables.

Both the table `deformbench sweep` prints and compare's table.md are built from these, over the
rows of :mod:`deformbench.sweep.engine` (one dict per run: parameters, ``status``, metrics).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Estimate", "format_number", "group", "mean_ci", "text_table"]


@dataclass(frozen=True)
class Estimate:
    """The mean of n values and the half-width of its confidence interval (None when n < 2)."""

    mean: float | None
    half_width: float | None
    n: int

    def format(self) -> str:
        """``mean ± half-width``, ``mean`` alone for one value, ``–`` for none."""
        if self.mean is None:
            return "–"
        if self.half_width is None:
            return format_number(self.mean)
        return f"{format_number(self.mean)} ± {format_number(self.half_width)}"


def mean_ci(values: Iterable[float | None], level: float = 0.95) -> Estimate:
    """Mean and confidence interval of the finite values (None and NaN are left out).

    With n values x_k, mean m and sample standard deviation s (ddof = 1), the interval is
    m ± t_{(1 + level) / 2, n - 1} s / sqrt(n), t the Student quantile with n - 1 degrees of
    freedom: exact for normal samples, and what a comparison of a few seeds can claim.
    """
    x = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(x)
    if n == 0:
        return Estimate(None, None, 0)
    m = math.fsum(x) / n
    if n == 1:
        return Estimate(m, None, 1)
    from scipy.special import stdtrit  # here, not at import: sweep workers never need it

    s = math.sqrt(math.fsum((v - m) ** 2 for v in x) / (n - 1))
    t = float(stdtrit(n - 1, 0.5 + level / 2.0))  # the Student quantile (scipy.stats.t.ppf, without its 1 s import)
    return Estimate(m, t * s / math.sqrt(n), n)


def format_number(x: float) -> str:
    """Three significant digits, no exponent for moderate magnitudes."""
    if x == 0:
        return "0"
    return f"{x:.3g}"


def group(rows: Sequence[Mapping], keys: Sequence[str]) -> dict[tuple, list[Mapping]]:
    """Rows grouped by their values of ``keys`` (in first-seen order)."""
    out: dict[tuple, list[Mapping]] = {}
    for row in rows:
        out.setdefault(tuple(str(row[k]) for k in keys), []).append(row)
    return out


def text_table(header: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """A plain text table with columns padded to their widest cell."""
    widths = [max(len(str(r[i])) for r in [header, *body]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header, *body]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
