"""The generated parts of README.md and docs/*.md (``make docs``: ``python -m deformbench.docs``).

A generated part sits between two markers, ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``,
and is rewritten from what it documents, so that it cannot go stale:

- ``experiments``: the shipped experiments and their descriptions (``deformbench list``);
- ``check-physics`` and ``check-physics-count``: the table of ``docs/check-physics.json``,
  written by ``deformbench check-physics --json docs/check-physics.json`` (``make
  docs-physics``); the JSON is rendered, never re-measured;
- ``bench`` and ``bench-summary``: the table of ``docs/bench.json`` (written by ``deformbench
  bench --json docs/bench.json``, ``make docs-bench``, with the machine it ran on) and the
  README's short table of its rows with a target.

``docs/schema.md`` is the whole output of ``deformbench schema``, and ``docs/outputs.md``'s
``timeseries`` part is written by ``deformbench.timeseries.write_markdown`` when that module
exists. A marker pair on one line holds one line of text (a count); any other holds a block.
``make docs-check`` regenerates and fails on a difference, naming the stale file.

Nothing heavy is imported at module level: each renderer imports what it renders.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path

__all__ = ["BLOCKS", "fill", "marked", "regenerate", "render", "stale"]

#: The repository's root (this file is deformbench/docs.py).
ROOT = Path(__file__).resolve().parents[1]


_MARK = re.compile(r"<!-- (?P<name>[a-z-]+):begin -->(?P<body>.*?)<!-- (?P=name):end -->", re.DOTALL)


def _experiments(root: Path) -> str:
    """The shipped experiments as a markdown table: name, simulator, robots, duration, description."""
    from deformbench import catalog, config

    lines = ["| experiment | simulator | robots | duration | what it does |", "|---|---|---|---|---|"]
    for name, path in catalog.shipped().items():
        cfg = config.load(path)
        lines.append(f"| `{name}` | {cfg.simulator} | {cfg.N} | {cfg.duration:g} s | {cfg.description} |")
    return "\n".join(lines)


def _committed(root: Path, name: str, target: str) -> dict:
    """The committed JSON docs/``name``; ValueError naming the make target that writes it."""
    path = root / "docs" / name
    if not path.is_file():
        raise ValueError(f"docs/{name} is missing: write it with `make {target}`")
    return json.loads(path.read_text())


def _physics_json(root: Path) -> dict:
    return _committed(root, "check-physics.json", "docs-physics")


def _physics_results(doc: dict) -> list:
    """The ``results`` of a check-physics JSON as validation.Result rows (null: NaN)."""
    from deformbench.physics.validation import Result

    return [Result(**{k: (float("nan") if v is None and k in ("measured", "theory") else v)
                      for k, v in r.items() if k not in ("ratio", "ok")}) for r in doc["results"]]


def _check_physics(root: Path) -> str:
    """The committed check-physics results as its own table, with the version that measured them."""
    from deformbench.physics.validation import format_table

    doc = _physics_json(root)
    rows = _physics_results(doc)
    ok = sum(r.ok for r in rows)
    return (f"{ok} of {len(rows)} rows within tolerance, measured by deformbench {doc['version']} "
            f"(`make docs-physics` remeasures; this table renders docs/check-physics.json):\n\n"
            + format_table(rows))


def _check_physics_count(root: Path) -> str:
    return str(len(_physics_json(root)["results"]))


def _bench_doc(root: Path) -> tuple[dict, list]:
    """(meta, rows) of the committed docs/bench.json."""
    from deformbench import bench

    _committed(root, "bench.json", "docs-bench")
    meta, rows = bench.read(root / "docs" / "bench.json")
    missing = [k for k in ("quick", "repeat", "budget", "machine", "versions", "commit") if k not in meta]
    if missing:
        raise ValueError(f"docs/bench.json has no {', '.join(missing)} (an older deformbench bench wrote it): "
                         "rewrite it with `make docs-bench`")
    return meta, rows


def _bench_kind(meta: dict) -> str:
    return "`deformbench bench --quick`" if meta["quick"] else "`deformbench bench`"


def _bench(root: Path) -> str:
    """The committed bench results as deformbench bench's table, under the machine they came from."""
    from deformbench.bench import format_table

    meta, rows = _bench_doc(root)
    m, v, c = meta["machine"], meta["versions"], meta["commit"]
    kind = _bench_kind(meta)
    where = (f"{m['cpu']}, {m['cores']} cores, {m['os']}, load average {m['load_start']:g} at the start and "
             f"{m['load_end']:g} at the end" + _speed(m))
    made = ", ".join(f"{k} {x}" for k, x in v.items())
    commit = "not a git checkout" if c is None else f"commit {c['sha'][:12]}" + (" (modified)" if c["dirty"] else "")
    return (f"{kind} (at least {meta['repeat']} rounds a row, budget {meta['budget']:g} s), {made}, {commit}, "
            f"on: {where} (`make docs-bench` remeasures; this table renders docs/bench.json):\n\n"
            + format_table(rows))


def _speed(machine: dict) -> str:
    """", yardstick A s at the start and B s at the end" of a bench JSON's machine (bench.machine.
    yardstick), or "" for a JSON written before it was recorded."""
    if machine.get("yardstick_start") is None:
        return ""
    return (f", yardstick (a fixed pure-Python loop, `bench.machine.yardstick`) {machine['yardstick_start']:g} s "
            f"at the start and {machine['yardstick_end']:g} s at the end")


def _bench_summary(root: Path) -> str:
    """The rows of docs/bench.json with a target, as the README's short table."""
    from deformbench.bench import summary_table

    meta, rows = _bench_doc(root)
    m = meta["machine"]
    return (f"Medians of interleaved rounds with their min-max range, {_bench_kind(meta)} on {m['cpu']}, "
            f"{m['cores']} cores, load average {m['load_start']:g}; every row and the machine: "
            "[docs/performance.md](docs/performance.md).\n\n"
            + summary_table(rows))


#: Block name -> renderer of its text from the repository root (the experiments come from the
#: installed package's catalog wherever the root is).
BLOCKS: dict[str, Callable[[Path], str]] = {
    "experiments": _experiments,
    "check-physics": _check_physics,
    "check-physics-count": _check_physics_count,
    "bench": _bench,
    "bench-summary": _bench_summary,
}


def fill(text: str, root: Path, where: str = "text") -> str:
    """``text`` with every marked block rewritten by its renderer; ValueError naming ``where``
    and the block for a name that has none (the generated parts of another module, such as
    ``timeseries``, are left as they are)."""

    def one(match: re.Match) -> str:
        name = match["name"]
        if name not in BLOCKS:
            if name == "timeseries":
                return match[0]
            raise ValueError(f"{where}: unknown generated block <!-- {name}:begin -->; known: "
                             f"{', '.join(BLOCKS)}, timeseries")
        body = BLOCKS[name](root)
        inline = "\n" not in match["body"]
        if inline and "\n" in body:
            raise ValueError(f"{where}: block {name} is a table: put its markers on lines of their own")
        body = body if inline else f"\n{body}\n"
        return f"<!-- {name}:begin -->{body}<!-- {name}:end -->"

    return _MARK.sub(one, text)


def marked(root: Path) -> list[Path]:
    """The files whose marked blocks are generated: README.md and every page of docs/ but
    schema.md (generated whole)."""
    return [root / "README.md", *(p for p in sorted((root / "docs").glob("*.md")) if p.name != "schema.md")]


def render(root: Path = ROOT) -> dict[Path, str]:
    """Every generated file's text as ``make docs`` writes it: path -> text."""
    from deformbench import config

    out = {root / "docs" / "schema.md": config.schema_markdown()}
    for path in marked(root):
        out[path] = fill(path.read_text(), root, str(path.relative_to(root)))
    return out


def _timeseries(root: Path) -> None:
    """docs/outputs.md's table of recorded arrays, when deformbench.timeseries can write it."""
    if importlib.util.find_spec("deformbench.timeseries") is not None:
        importlib.import_module("deformbench.timeseries").write_markdown(root / "docs" / "outputs.md")


def regenerate(root: Path = ROOT) -> list[Path]:
    """Rewrite every generated file under ``root``; the files whose text changed."""
    changed = []
    for path, text in render(root).items():
        if path.read_text() != text:
            path.write_text(text)
            changed.append(path)
    _timeseries(root)
    return changed


def stale(root: Path = ROOT) -> list[Path]:
    """The generated files whose committed text differs from what ``make docs`` writes (the
    ``timeseries`` part, written by its own module, is left to ``make docs-check``'s diff)."""
    return [path for path, text in render(root).items() if path.read_text() != text]


def main(argv: list[str] | None = None) -> int:
    """``python -m deformbench.docs``: regenerate (default) or ``--check``."""
    p = argparse.ArgumentParser(prog="python -m deformbench.docs", description=__doc__.split("\n")[0])
    p.add_argument("--check", action="store_true", help="only report stale files; exit 1 if any")
    args = p.parse_args(argv)
    try:
        files = stale() if args.check else regenerate()
    except ValueError as exc:
        print(f"python -m deformbench.docs: error: {exc}", file=sys.stderr)
        return 2
    for path in files:
        verb = "is stale: run `make docs` and commit it" if args.check else "rewritten"
        print(f"{path.relative_to(ROOT)} {verb}")
    return 1 if args.check and files else 0


if __name__ == "__main__":
    sys.exit(main())
