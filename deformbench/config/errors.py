"""Config errors: one line that names the file, the key path, what is wrong and what is allowed."""

from __future__ import annotations

from pydantic import ValidationError

from deformbench.errors import ConfigError
from deformbench.registry import did_you_mean

__all__ = ["ConfigError", "format_path", "from_validation", "show"]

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


def format_path(loc) -> str:
    """A key path ('phases', 1, 'size') written as phases[1].size."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def show(value) -> str:
    """A value as the user wrote it in YAML, shortened."""
    if value is None:
        text = "null"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, dict):
        text = "a mapping"
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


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
        return loc, f"needs at least {ctx['min_length']} items, got {ctx['actual_length']}"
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
    text = f"{source}: {format_path(loc)}: {message}" if loc else f"{source}: {message}"
    others = list(dict.fromkeys(format_path(p) or "(top level)" for p, _ in problems[1:]))
    if others:
        text += f" [and {len(others)} more: {', '.join(others)}]"
    return ConfigError(text)
