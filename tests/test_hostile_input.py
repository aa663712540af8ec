"""Hostile input (the issue "Installs anywhere, survives anything"): a user's mistake is one line
on stderr naming the file or the key, exit status 2, nothing written, and it comes back at once;
what is accepted finishes (bounded steps, sheet sizes and recordings)."""

from __future__ import annotations

import os
import sys
import time
import tracemalloc

import pytest

from conftest import EXPERIMENTS, write
from deformbench import cli, config, runner
from deformbench.config import ConfigError, yamlio
from deformbench.config.errors import SHOWN, show
from deformbench.recorder import Recorder
from deformbench.sweep import grid

BASE = """\
duration: 2.0
dt: 0.01
team:
  shape: {polygon: {sides: 5}}
  initial: {random: {spread: 2.0}}
"""
ROD = EXPERIMENTS / "paper_fig2_rod.yaml"
#: Options that make a command write: its folder is under tmp_path / "out".
WRITERS = {"validate": [], "run": ["--out"], "sweep": ["--grid", "seed=0,1", "--out"]}


def bomb(levels: int = 9) -> str:
    """A YAML flow list of nested anchors, each level nine aliases of the one before: 360
    characters that expand to 9**9 values."""
    names = "abcdefghijklmnop"
    items = ["&a [" + ", ".join(["x"] * 9) + "]"]
    items += [f"&{names[i]} [" + ", ".join([f"*{names[i - 1]}"] * 9) + "]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def refused(capsys, *argv, fragments=()) -> str:
    """Run the CLI: exit 2 and one line on stderr without a traceback, holding ``fragments``."""
    status = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("deformbench: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def command(name: str, path, tmp_path) -> list:
    """argv of ``name`` on the file ``path``, writing (if it writes) into tmp_path / "out"."""
    extra = WRITERS[name] + ([tmp_path / "out"] if WRITERS[name] else [])
    return [name, path, *extra]


def test_show_looks_only_at_what_it_shows():
    shared = ["x"] * 9
    for _ in range(12):  # 9**13 items, all one list object: repr() would never end
        shared = [shared] * 9
    deep = []
    for _ in range(3000):
        deep = [deep]
    cyclic = [1]
    cyclic.append(cyclic)
    values = [shared, deep, cyclic, "y" * 10**7, 10**5000, [10**5000], -(10**400)]
    start = time.perf_counter()
    texts = [show(v) for v in values]
    assert time.perf_counter() - start < 0.1
    assert all(len(t) <= SHOWN for t in texts)
    assert texts[0].startswith("[[[[[[[[[[[[['x', 'x', ") and texts[0].endswith("...")
    assert texts[4] == "an integer of 5001 digits" and texts[6] == "an integer of 401 digits"
    assert show(10**4000 - 1) == "an integer of 4000 digits"
    assert show([1, None, True, "a"]) == "[1, null, true, 'a']" and show({"a": 1}) == "a mapping"


