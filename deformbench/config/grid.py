"""Parameter grids: `--grid key.path=v1,v2` and `seed=0:20` expanded into named points.

An axis is ``(key path, values)``; the file's ``sweep.grid`` section and the CLI's ``--grid``
both end in :func:`axis`, so they obey the same rules. :func:`expand` takes the product of the
axes into :class:`Point` s, each with a stable, file-name-safe name.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import yaml

from deformbench.config.errors import show
from deformbench.config.yamlio import Loader

__all__ = ["MAX_POINTS", "Point", "axis", "check_size", "expand", "int_range", "parse_axis", "point_name",
           "repeated_key", "yaml_text"]

_RANGE = re.compile(r"^\s*(-?\d{1,20})\s*:\s*(-?\d{1,20})\s*(?::\s*(-?\d{1,20})\s*)?$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?)*$")


#: Most points a sweep (or a comparison) may have. Planning validates every point (2 to 5 ms
#: each: minutes for 100 000, with a progress bar), each gets a run folder and a row of
#: results.csv (rewritten whole: 2.5 s at 100 000 rows).
MAX_POINTS = 100_000


def int_range(start: int, stop: int, step: int = 1) -> list[int]:
    """start, start + step, ... below stop; ValueError unless start < stop, step > 0 and the
    range has at most MAX_POINTS values (counted before any is made)."""
    if step <= 0 or stop <= start:
        raise ValueError(f"a range start:stop[:step] needs start < stop and step > 0, got {start}:{stop}:{step}")
    count = -(-(stop - start) // step)  # len(range(...)) without its limit to sys.maxsize
    if count > MAX_POINTS:
        raise ValueError(f"the range {start}:{stop}:{step} has {count} values, more than the "
                         f"{MAX_POINTS} points a sweep may have: raise the step or split the sweep")
    return list(range(start, stop, step))


def check_size(axes: Sequence[tuple[str, list]]) -> int:
    """The number of points of the axes' product; ValueError if it passes MAX_POINTS."""
    count = math.prod(len(v) for _, v in axes)
    if count > MAX_POINTS:
        key, values = max(axes, key=lambda a: len(a[1]))
        sizes = " x ".join(str(len(v)) for _, v in axes)
        raise ValueError(f"the grid has {count} points ({sizes}), more than the {MAX_POINTS} a sweep "
                         f"may have: split {key} ({len(values)} values) over several sweeps, each with "
                         "its own --out")
    return count


def axis(key: str, values: Sequence) -> tuple[str, list]:
    """A checked grid axis: ``key`` a key path like ``controller.gain`` or ``phases[0].size``,
    ``values`` a non-empty list without repeats. ValueError saying what is wrong otherwise.
    """
    if not _KEY.match(key):
        raise ValueError(f"{show(key)} is not a key path like controller.gain or phases[0].size")
    if key == "sweep" or key.startswith(("sweep.", "sweep[")):
        raise ValueError(f"{show(key)}: a sweep cannot vary its own grid")
    values = list(values)
    if not values:
        raise ValueError(f"{show(key)} has no values")
    if len(set(map(repr, values))) != len(values):
        raise ValueError(f"{show(key)} repeats a value")
    return key, values


def parse_axis(expr: str) -> tuple[str, list]:
    """Parse one grid axis ``key.path=v1,v2,...`` or ``key=start:stop[:step]`` (stop excluded).

    Values are YAML-parsed with the config files' loader (``1e-3`` is a number, ``true``,
    ``[0.1, 0.0]``); a comma inside brackets does not split. Raises ValueError with what is
    wrong and an example of the right form.
    """
    key, sep, values = expr.partition("=")
    key = key.strip()
    if not sep or not key or not values.strip():
        raise ValueError(f"grid axis {expr!r} must look like key.path=v1,v2 or seed=0:20")
    m = _RANGE.match(values)
    try:
        if m:
            return axis(key, int_range(int(m[1]), int(m[2]), int(m[3] or 1)))
        return axis(key, [_value(item) for item in _split(values)])
    except ValueError as exc:  # every rule's reason, said of the axis as typed
        raise ValueError(f"grid axis {expr!r}: {exc}") from None


def _split(values: str) -> list[str]:
    """Split at the commas outside brackets, braces and YAML quotes ('...' or "...", opened where
    YAML opens them: at the start of a value or after [ { , or :)."""
    items, depth, cur, quote, closed = [], 0, "", None, None
    for ch in values:
        if quote is not None:
            escaped = quote == '"' and (len(cur) - len(cur.rstrip("\\"))) % 2 == 1
            if ch == quote and not escaped:
                quote, closed = None, ch
                cur += ch
                continue
        elif ch == "'" and closed == "'":  # '' inside a single-quoted scalar: a quote, still inside
            quote = ch
        elif ch in "'\"" and cur.rstrip()[-1:] in ("", "[", "{", ",", ":"):
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(cur)
            cur, closed = "", None
            continue
        closed = None
        cur += ch
    items.append(cur)
    return items


def _value(item: str):
    """One YAML value of an axis; ValueError saying why it is not one (parse_axis names the axis)."""
    if not item.strip():
        raise ValueError("it holds an empty value (two commas in a row?)")
    try:
        return yaml.load(item, Loader=Loader)
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or "unreadable"
        raise ValueError(f"{show(item.strip())} is not a valid YAML value ({problem})") from None


@dataclass(frozen=True)
class Point:
    """One run of a sweep: its parameters (key path -> value) and a stable folder name."""

    params: Mapping[str, object]
    name: str

    @property
    def overrides(self) -> list[str]:
        """The parameters as ``--set`` expressions."""
        return [f"{k}={yaml_text(v)}" for k, v in self.params.items()]


def yaml_text(value) -> str:
    """A value as one line of YAML flow style."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _slug(value) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", yaml_text(value)).strip("_") or "_"


def point_name(params: Mapping[str, object]) -> str:
    """A stable, file-name-safe name: ``gain-0.5_seed-3`` (key and value per parameter).

    Keys are shortened to their last component (``controller.gain`` -> ``gain``) unless two
    keys share it. Names longer than 80 characters are cut and given a hash of the full
    parameters, so they stay unique and stable.
    """
    last = [k.split(".")[-1] for k in params]
    keys = last if len(set(last)) == len(last) else list(params)
    parts = [f"{re.sub(r'[^A-Za-z0-9]+', '-', k).strip('-')}-{_slug(v)}" for k, v in zip(keys, params.values())]
    name = "_".join(parts) or "base"
    if len(name) > 80:
        digest = hashlib.sha1(repr(sorted(params.items())).encode()).hexdigest()[:10]
        name = f"{name[:64]}_{digest}"
    return name


def repeated_key(axes: Sequence[tuple[str, list]]) -> str | None:
    """The first key path that more than one axis varies, or None."""
    keys = [k for k, _ in axes]
    return next((k for k in keys if keys.count(k) > 1), None)


def expand(axes: Sequence[tuple[str, list]]) -> list[Point]:
    """The Cartesian product of the axes, in order (the last axis varies fastest).

    Raises ValueError if an axis key repeats, the grid has more than MAX_POINTS points or two
    points would share a folder name.
    """
    dup = repeated_key(axes)
    if dup is not None:
        raise ValueError(f"grid axis {dup!r} is given twice: merge its values into one axis")
    keys = [k for k, _ in axes]
    check_size(axes)
    combos = [dict(zip(keys, combo)) for combo in itertools.product(*(v for _, v in axes))]
    named = [Point(params, point_name(params)) for params in combos]
    names = [p.name for p in named]
    if len(set(names)) != len(names):
        clash = next(n for n in names if names.count(n) > 1)
        raise ValueError(f"two grid points share the folder name {clash!r}: their values differ only in "
                         "characters a folder name cannot hold")
    return named
