"""``--set key.path=value`` overrides: parsed, then applied to the raw YAML mapping.

A key path is names joined by dots with ``[i]`` for list items (``phases[0].size``); the value
is parsed as YAML (``3``, ``0.5``, ``[0.1, 0]``, ``null``, ``fix_size``). Missing mappings on
the way are created; list items must exist.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

import yaml

from deformbench.config.errors import ConfigError, format_path, show
from deformbench.config.grid import yaml_text
from deformbench.config.yamlio import LimitError, Loader

__all__ = ["Override", "apply", "at", "parse", "path_of"]

_PATH = re.compile(r"[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*")
_PART = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")
_EXAMPLE = "e.g. --set noise.measurement_std=0.01 or --set phases[0].size=0.5"


@dataclass(frozen=True)
class Override:
    """One override: the expression as typed, its key path, its parsed value and its option."""

    expr: str
    path: tuple[str | int, ...]
    value: Any
    option: str = "--set"

    def __str__(self) -> str:
        return f"{self.option} {self.expr}"


def parse(expr: str) -> Override:
    """Parse ``key.path=value``; ConfigError saying what is wrong otherwise."""
    key, sep, text = expr.partition("=")
    key = key.strip()
    if not sep:
        raise ConfigError(f"--set {expr}: missing '=': write --set key.path=value, {_EXAMPLE}")
    path = path_of(key)
    if path is None:
        raise ConfigError(f"--set {expr}: {key!r} is not a key path: use names joined by dots and "
                          f"[index] for list items, {_EXAMPLE}")
    try:
        value = yaml.load(text, Loader=Loader)
    except LimitError as exc:
        raise ConfigError(f"--set {expr}: the value is refused ({exc.problem})") from None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"--set {expr}: the value {show(text)} is not valid YAML ({problem}); "
                          "quote text that holds ':', '#', '[' or '{'") from None
    return Override(expr, path, value)


def path_of(key: str) -> tuple[str | int, ...] | None:
    """The parts of a key path (``phases[0].size`` -> ('phases', 0, 'size')), None if ``key`` is not one."""
    if not _PATH.fullmatch(key):
        return None
    return tuple(int(i) if i else name for name, i in _PART.findall(key))


def at(key: str, value: Any, option: str) -> Override:
    """The override setting the key path ``key`` (valid: see :func:`path_of`) to ``value``, a
    value already read from YAML, named ``option`` in errors (e.g. ``compare.arms.fast``)."""
    path = path_of(key)
    if path is None:
        raise ValueError(f"{key!r} is not a key path")
    return Override(f"{key}={yaml_text(value)}", path, value, option)


def apply(raw: dict, overrides: list[Override], source: str = "the config") -> dict:
    """A deep copy of the mapping ``raw`` (read from ``source``) with every override applied."""
    raw = copy.deepcopy(raw)
    for o in overrides:
        node: Any = raw
        for depth, part in enumerate(o.path):
            where = format_path(o.path[:depth]) or "the top level"
            last = depth == len(o.path) - 1
            if isinstance(part, str):
                if not isinstance(node, dict):
                    raise _refused(o, depth, f"{where} is {_kind(node)}, not a mapping, so it has no key {part!r}")
                if last:
                    node[part] = o.value
                else:
                    if node.get(part) is None:
                        node[part] = {} if isinstance(o.path[depth + 1], str) else []
                    node = node[part]
            else:
                if not isinstance(node, list):
                    raise _refused(o, depth, f"{where} is {_kind(node)}, not a list, so it has no item [{part}]")
                if part >= len(node):
                    have = f"items 0..{len(node) - 1}" if node else "no items"
                    raise _refused(o, depth, f"{where}[{part}] does not exist in {source}: {where} has {have}")
                if last:
                    node[part] = o.value
                else:
                    node = node[part]
    return raw


def _refused(o: Override, depth: int, reason: str) -> ConfigError:
    """The ConfigError "OVERRIDE: reason" of the override ``o``, at its key path's first ``depth`` + 1 parts."""
    return ConfigError(f"{o}: {reason}", source=str(o), at=o.path[:depth + 1], reason=reason, detail=reason)


def _kind(value) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"the value {show(value)}"
