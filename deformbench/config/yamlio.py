"""YAML reading and writing for experiment files.

:class:`Loader` is PyYAML's safe loader with fixes for config files: a key given twice in one
mapping is an error (instead of the last one silently winning) while merge keys (``<<: *base``)
work as YAML specifies (the mapping's own keys override the merged ones); numbers written like
``1e-3`` are floats (YAML 1.1 reads them as text); and input that would exhaust the reader is
refused with a :class:`LimitError` before anything is built: lists and mappings nested more
than :data:`MAX_DEPTH` deep, aliases (``*name``) that repeat more than :data:`MAX_REPEATS`
values (an "alias bomb" of a few hundred bytes expands to billions), and integers too long for
Python to read. :func:`describe` writes any YAML error as one line.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Hashable

import yaml
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode, Node, SequenceNode

from deformbench.config.errors import show

__all__ = ["MAX_DEPTH", "MAX_REPEATS", "LimitError", "Loader", "describe", "dump"]

#: Deepest nesting of lists and mappings, aliases expanded (an experiment needs about 6).
MAX_DEPTH = 50
#: Most values that aliases may add to a file, beyond the ones it writes out.
MAX_REPEATS = 100_000
_MERGE = "tag:yaml.org,2002:merge"


class LimitError(yaml.MarkedYAMLError):
    """Valid YAML that deformbench refuses to build: too deep, too many aliased values."""


class Loader(yaml.SafeLoader):
    """Safe YAML loader: bounded input, no repeated keys, merge keys, 1e-3 as a number."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._checked: set[Node] = set()

    def compose_node(self, parent, index):
        """Compose one node, refusing nesting deeper than MAX_DEPTH (before Python's stack is)."""
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise LimitError(None, None, f"lists and mappings nest more than {MAX_DEPTH} deep",
                                 self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_document(self, node):
        """Build the document once its node graph is known to be small enough."""
        _check_expansion(node)
        return super().construct_document(node)

    def flatten_mapping(self, node):
        """Check a mapping's own keys (once, before merge keys add theirs), then merge."""
        if node not in self._checked:
            self._checked.add(node)
            self._check_keys(node)
        super().flatten_mapping(node)

    def _check_keys(self, node: MappingNode) -> None:
        """Refuse a key that is a list or mapping, or that appears twice among the mapping's own
        keys (merged keys may repeat them: the mapping's own win)."""
        seen: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE:
                continue
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, Hashable):
                raise ConstructorError(None, None, f"a mapping key must be a name or a number, got a "
                                       f"{_kind(key_node)}", key_node.start_mark)
            if key in seen:
                raise ConstructorError(None, None, f"key {show(key)} appears twice in one mapping "
                                       f"(first on line {seen[key]})", key_node.start_mark)
            seen[key] = key_node.start_mark.line + 1

    def construct_yaml_int(self, node):
        """An integer, or a LimitError for one longer than Python reads (sys.get_int_max_str_digits)."""
        try:
            return super().construct_yaml_int(node)
        except ValueError:
            digits = sum(c.isdigit() for c in node.value)
            raise LimitError(None, None, f"an integer of {digits} digits is longer than the "
                             f"{sys.get_int_max_str_digits()} Python reads", node.start_mark) from None


Loader.add_constructor("tag:yaml.org,2002:int", Loader.construct_yaml_int)
Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _kind(node: Node) -> str:
    return {MappingNode: "mapping", SequenceNode: "list"}.get(type(node), "value")


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return node.value
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_expansion(root: Node) -> None:
    """LimitError if the node graph, its aliases expanded, nests deeper than MAX_DEPTH, holds
    more than MAX_REPEATS values beyond its own nodes, or refers to itself.

    Each node is visited once (sizes are memoized), so the check costs what the text does.
    """
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        key = id(node)
        if finished:
            kids = _children(node)
            size[key] = 1 + sum(size[id(k)] for k in kids)
            depth[key] = 1 + max((depth[id(k)] for k in kids), default=0)
            open_nodes.discard(key)
            if depth[key] > MAX_DEPTH:
                raise LimitError(None, None, f"aliases (*name) nest lists and mappings more than "
                                 f"{MAX_DEPTH} deep", node.start_mark)
        elif key in open_nodes:
            raise LimitError(None, None, "an alias (*name) refers to the list or mapping it is in",
                             node.start_mark)
        elif key not in size:
            open_nodes.add(key)
            stack.append((node, True))
            stack.extend((k, False) for k in _children(node) if id(k) not in size)
    repeats = size[id(root)] - len(size)
    if repeats > MAX_REPEATS:
        at, where = _largest(root, size)
        raise LimitError(None, None, f"{where}the aliases (*name) expand the YAML to {size[id(root)]} "
                         f"values, {repeats} of them repeats (at most {MAX_REPEATS}): write the "
                         "values out or use fewer aliases", at.start_mark)


def _largest(root: Node, size: dict[int, int]) -> tuple[Node, str]:
    """The node, and its key path ("description: "), down the mapping keys holding most values."""
    node, path = root, []
    while isinstance(node, MappingNode) and node.value:
        key_node, value = max(node.value, key=lambda pair: size[id(pair[1])])
        if size[id(value)] <= MAX_REPEATS or not isinstance(key_node.value, str):
            break
        node = value
        path.append(key_node.value[:40])
    return node, (".".join(path) + ": ") if path else ""


def describe(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: 'line 3, column 5: invalid YAML: <problem>' (a LimitError
    says what limit it passed instead of 'invalid YAML')."""
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = exc.problem or exc.context or "unreadable"
        return where + (problem if isinstance(exc, LimitError) else f"invalid YAML: {problem}")
    return f"invalid YAML: {str(exc).splitlines()[0]}"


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
