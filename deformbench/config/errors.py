"""Config errors: one line that names the file, the key path, what is wrong and what is allowed."""

from __future__ import annotations

import datetime
import math
import numbers

from pydantic import ValidationError

from deformbench.errors import ConfigError
from deformbench.registry import did_you_mean

__all__ = ["SHOWN", "ConfigError", "format_path", "from_validation", "located", "show"]

_OPS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
_CTX_KEY = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt", "less_than_equal": "le"}
_EXPECTED = {
    "float_type": "a number", "float_parsing": "a number",
    "int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
    "string_type": "text", "list_type": "a list [...]", "bool_type": "true or false",
    "model_type": "a mapping of keys (key: value)", "dict_type": "a mapping of keys (key: value)",
    "model_attributes_type": "a mapping of keys (key: value)",
}
_PATTERNS = {
    "name": "letters, digits, '-', '_' and '.', starting with a letter or digit",
    "description": "a single line",
}


#: Characters of a value (or of one key) shown in a message.
SHOWN = 60
#: Longest integer whose digits are counted exactly (checking costs a power of ten that long).
_EXACT_DIGITS = 100_000


def format_path(loc) -> str:
    """A key path ('phases', 1, 'size') written as phases[1].size (long keys shortened)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{_integer(part)}]"
        else:
            name = _cut(str(part)[:SHOWN + 1])
            out += f".{name}" if out else name
    return out


def show(value) -> str:
    """A value as the user wrote it in YAML, shortened to SHOWN characters.

    Only what is shown is looked at, so a value of any size or nesting (a string of a million
    characters, the billions of items of aliased lists, an integer too long for Python's str)
    costs a few hundred characters of work.
    """
    return _cut(_text(value, SHOWN + 1))


def _cut(text: str) -> str:
    return text if len(text) <= SHOWN else text[:SHOWN - 3] + "..."


def _text(value, room: int) -> str:
    """``value`` written out in YAML-like flow style, stopping once ``room`` characters are used
    (each list level takes at least one, so nesting ends too)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return _integer(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(value[:room])
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, datetime.date):
        return value.isoformat()
    if isinstance(value, numbers.Number):
        return str(value)
    if isinstance(value, (list, tuple)):
        parts, used = [], 1
        for item in value:
            if used >= room:
                parts.append("...")
                break
            parts.append(_text(item, room - used))
            used += len(parts[-1]) + 2
        return "[" + ", ".join(parts) + "]"
    return f"a {type(value).__name__}"


def _integer(value: int) -> str:
    """An integer's digits, or its length for one too long to write (or for Python's str)."""
    if value.bit_length() <= 4 * SHOWN:
        return repr(value)
    digits = int(math.log10(abs(value))) + 1
    if digits <= _EXACT_DIGITS and abs(value) < 10 ** (digits - 1):  # log10 rounded up to a power of 10
        digits -= 1
    return f"an integer of {digits} digits"


def _describe(err: dict) -> tuple[tuple, str]:
    """(key path, message) of one pydantic error, without union tags in the path."""
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and ":" in p))
    ctx = err.get("ctx") or {}
    kind, value = err["type"], err.get("input")
    loc += tuple(ctx.get("at", ()))
    if kind == "unknown_key":
        key, allowed = ctx["key"], ctx["allowed"]
        return loc + (key,), f"unknown key{did_you_mean(key, allowed)}; allowed here: {', '.join(allowed)}"
    if kind == "strategy":
        names = ", ".join(ctx["allowed"])
        if not isinstance(value, dict):
            return loc, f"expected a phase mapping (until: ..., strategy: ...), got {show(value)}"
        if "strategy" not in value:
            return loc + ("strategy",), f"missing: every phase needs a strategy, one of {names}"
        name = value["strategy"]
        hint = did_you_mean(name, ctx["allowed"])
        return loc + ("strategy",), f"unknown strategy {show(name)}{hint}; allowed: {names}"
    if kind == "missing":
        return loc, "missing: this key is required"
    if kind in _EXPECTED:
        return loc, f"expected {_EXPECTED[kind]}, got {show(value)}"
    if kind in _OPS:
        return loc, f"must be {_OPS[kind]} {ctx[_CTX_KEY[kind]]:g}, got {show(value)}"
    if kind == "finite_number":
        return loc, f"must be a finite number, got {show(value)}"
    if kind == "too_short":
        least = ctx["min_length"]
        return loc, f"needs at least {least} item{'s' * (least != 1)}, got {ctx['actual_length']}"
    if kind == "too_long":
        return loc, f"takes at most {ctx['max_length']} items, got {ctx['actual_length']}"
    if kind == "literal_error":
        return loc, f"must be {ctx['expected']}, got {show(value)}"
    if kind == "string_pattern_mismatch":
        what = _PATTERNS.get(loc[-1] if loc else "", f"text matching {ctx['pattern']}")
        return loc, f"must be {what}, got {show(value)}"
    if kind == "string_too_long":
        return loc, f"takes at most {ctx['max_length']} characters"
    if kind == "config":
        return loc, err["msg"]
    return loc, f"{err['msg']}, got {show(value)}"


def from_validation(exc: ValidationError, source: str, origins: dict[tuple, str] | None = None) -> ConfigError:
    """One ConfigError for a pydantic ValidationError on the file ``source``.

    The first problem is described in full, the others are listed by path. ``origins`` maps
    key paths set on the command line to the option that set them, named when they are at fault.
    """
    problems = [_describe(e) for e in exc.errors()]
    loc, message = problems[0]
    matches = [at for at in (origins or {}) if loc[: len(at)] == at]
    if matches:
        message += f" (set by {origins[max(matches, key=len)]})"
    others = list(dict.fromkeys(format_path(p) or "(top level)" for p, _ in problems[1:]))
    if others:
        message += f" [and {len(others)} more: {', '.join(others)}]"
    return located(source, loc, message)


def located(source: str, at: tuple[str | int, ...], reason: str) -> ConfigError:
    """The ConfigError "source: key.path: reason" of the value at key path ``at`` of ``source``
    (the file or option), carrying both as data (:class:`~deformbench.errors.ConfigError`)."""
    detail = f"{format_path(at)}: {reason}" if at else reason
    return ConfigError(f"{source}: {detail}", source=source, at=at, reason=reason, detail=detail)
