"""YAML reading and writing for experiment files.

:class:`Loader` is PyYAML's safe loader with two fixes for config files: a key given twice in
one mapping is an error (instead of the last one silently winning), and numbers written like
``1e-3`` are floats (YAML 1.1 reads them as text).
"""

from __future__ import annotations

import re

import yaml

__all__ = ["Loader", "dump"]


class Loader(yaml.SafeLoader):
    """Safe YAML loader refusing duplicate keys and reading 1e-3 as a number."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} appears twice in one mapping (first on line {seen[key]})",
                    key_node.start_mark)
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class _Dumper(yaml.SafeDumper):
    """Block style for mappings, flow style for lists of numbers ([x, y] points)."""


def _represent_list(dumper, data):
    flat = all(isinstance(x, (int, float)) or (isinstance(x, list) and
               all(isinstance(y, (int, float)) for y in x)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat and bool(data))


_Dumper.add_representer(list, _represent_list)


def dump(data: dict, header: str = "") -> str:
    """YAML text for a plain mapping, keys in their given order, after ``header`` comment lines."""
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return lines + body
