"""The schema reference (docs/schema.md), generated from the models: ``deformbench schema``."""

from __future__ import annotations

import inspect
import types
import typing
from dataclasses import dataclass, field

import annotated_types as at
from pydantic.fields import FieldInfo

from deformbench.config.models import SIMULATORS, PhaseBase, Section

__all__ = ["schema_markdown"]

_INTRO = """\
# Experiment file reference

Generated from `deformbench/config/models.py` by `deformbench schema > docs/schema.md`: do not
edit by hand (a test checks that it is up to date).

An experiment is one YAML mapping. Conventions:

- Units are SI: metres, seconds, m/s. Sizes are team sizes s_d in metres (the RMS distance of
  the robots to their centroid, eq. 7 of the paper); angles are in degrees. Both are converted
  once at load (s_h = s_d / sqrt(c_s / N), radians).
- Robots are numbered from 0; robot 0 is the paper's special robot (S1, S2, track).
- Every key below is checked: an unknown key, a wrong type or a number out of its range is an
  error naming the key path (e.g. `phases[1].size`) and what is allowed.
- Intervals: `(0, 10]` means 0 < x <= 10. "null" is YAML's empty value.
- Any key can be overridden on the command line: `--set 'phases[0].size=0.5'` (the value is YAML).
"""


@dataclass
class _Type:
    """How one annotation reads in the reference."""

    text: str
    allowed: list[str] = field(default_factory=list)
    sections: list[tuple[str, type[Section]]] = field(default_factory=list)


def _num(x) -> str:
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e7:
        return str(int(x))
    return f"{x:g}" if isinstance(x, float) else str(x)


def _bounds(meta) -> list[str]:
    """Range, item count and pattern constraints in annotated-types metadata, as text."""
    lo = hi = n_min = n_max = None
    out = []
    for m in meta:
        if isinstance(m, at.Gt):
            lo = f"({_num(m.gt)}"
        elif isinstance(m, at.Ge):
            lo = f"[{_num(m.ge)}"
        elif isinstance(m, at.Lt):
            hi = f"{_num(m.lt)})"
        elif isinstance(m, at.Le):
            hi = f"{_num(m.le)}]"
        elif isinstance(m, at.MinLen):
            n_min = m.min_length
        elif isinstance(m, at.MaxLen):
            n_max = m.max_length
        elif getattr(m, "pattern", None):
            out.append(f"pattern `{m.pattern}`")
    if lo or hi:
        out.insert(0, f"{lo or '(-inf'}, {hi or 'inf)'}")
    if n_min is not None and n_min == n_max:
        out.append(f"{n_min} items")
    elif n_max is not None:
        out.append(f"{n_min or 0} to {n_max} items")
    elif n_min is not None:
        out.append(f"at least {n_min} item" + ("s" if n_min > 1 else ""))
    return out


def _unwrap(tp) -> tuple[object, list]:
    meta = []
    while typing.get_origin(tp) is typing.Annotated:
        tp, *extra = typing.get_args(tp)
        for e in extra:
            meta.extend(e.metadata if isinstance(e, FieldInfo) else [e])
    return tp, meta


def _read(tp, meta, path: str) -> _Type:
    tp, inner = _unwrap(tp)
    meta = [*meta, *inner]
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        parts = [_read(a, meta if len(args) == 1 else [], path) for a in args]
        sections = [s for p in parts for s in p.sections]
        if sections and all(issubclass(cls, PhaseBase) for _, cls in sections):
            return _Type("mapping, by `strategy`", [], [(path, PhaseBase), *sections])
        text = " or ".join(p.text for p in parts)
        if len(args) < len(typing.get_args(tp)):
            text += " or null"
        allowed = [a for p in parts for a in p.allowed]
        return _Type(text, list(dict.fromkeys(allowed)), sections)
    if origin is list:
        item = _read(typing.get_args(tp)[0], [], path + "[i]")
        pair = {"number": "[x, y]", "integer": "[i, j]"}
        if item.text in pair and _bounds(meta) == ["2 items"]:
            return _Type(pair[item.text], [f"each in {a}" for a in item.allowed])
        if item.text in pair.values():
            return _Type(f"list of {item.text}", [*_bounds(meta), *item.allowed])
        return _Type(f"list of {item.text}", [*_bounds(meta), *(f"each in {a}" for a in item.allowed)],
                     item.sections)
    if origin is dict:
        value = _read(typing.get_args(tp)[1], [], path + ".KEY")
        return _Type(f"mapping of key path to {value.text}",
                     [*_bounds(meta), *(f"each value: {a}" for a in value.allowed)], value.sections)
    if tp is typing.Any:
        return _Type("value")
    if origin is typing.Literal:
        return _Type("text", [" or ".join(f"`{v}`" for v in typing.get_args(tp))])
    if inspect.isclass(tp) and issubclass(tp, Section):
        return _Type("mapping", [], [(path, tp)])
    if tp is str:
        lengths = [f"at most {m.max_length} characters" for m in meta if isinstance(m, at.MaxLen)]
        return _Type("text", [b for b in _bounds(meta) if not b.endswith("items")] + lengths)
    names = {float: "number", int: "integer", bool: "true/false"}
    return _Type(names.get(tp, getattr(tp, "__name__", str(tp))), _bounds(meta))


def _default(info: FieldInfo) -> str:
    if info.is_required():
        return "**required**"
    if info.default_factory is not None:
        value = info.default_factory()
        return "`[]`" if value == [] else "see below"
    value = info.default
    if value is None:
        return "null"
    if value == "":
        return '`""`'
    if isinstance(value, list):
        return "`[" + ", ".join(_num(v) for v in value) + "]`"
    return f"`{_num(value)}`"


def _table(cls: type[Section], path: str, skip=()) -> tuple[list[str], list[tuple[str, type[Section]]]]:
    rows = ["| key | type | default | allowed | meaning |", "|---|---|---|---|---|"]
    nested = []
    for key, info in cls.model_fields.items():
        if key in skip:
            continue
        sub = f"{path}.{key}" if path else key
        t = _read(info.annotation, info.metadata, sub)
        nested.extend(t.sections)
        allowed = "; ".join(a for a in t.allowed if a)
        text = (info.description or "").replace("|", "\\|")
        rows.append(f"| `{key}` | {t.text} | {_default(info)} | {allowed} | {text} |")
    return rows, nested


def _doc(cls) -> str:
    return inspect.cleandoc(cls.__doc__ or "").replace("\n", " ")


def _sections(path: str, cls: type[Section], out: list[str]) -> None:
    """Append the table of ``cls`` at key ``path``, then those of its nested sections."""
    if issubclass(cls, PhaseBase) and cls is not PhaseBase:
        strategy = typing.get_args(cls.model_fields["strategy"].annotation)[0]
        rows, nested = _table(cls, path, skip=PhaseBase.model_fields)
        out.append(f"#### `strategy: {strategy}`\n\n{_doc(cls)}\n")
        out.extend(rows if len(rows) > 2 else ["No other keys."])
    else:
        rows, nested = _table(cls, path)
        out.append(f"### `{path}`\n\n{_doc(cls)}\n" if path else "### Top level\n")
        out.extend(rows)
    out.append("")
    for sub, sub_cls in nested:
        _sections(sub, sub_cls, out)


def schema_markdown() -> str:
    """The full reference as markdown, one table per section, for every simulator."""
    out = [_INTRO]
    for name, model in SIMULATORS.items():
        out.append(f"## `simulator: {name}`\n\n{_doc(model)}\n")
        _sections("", model, out)
    return "\n".join(out).rstrip() + "\n"
