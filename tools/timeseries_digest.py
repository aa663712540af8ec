"""Digest every shipped experiment's timeseries, and compare two digests: "bit-identical before
and after" as a command.

    python tools/timeseries_digest.py write before.json [--duration 3] [--only NAME ...]
    ... change the code ...
    python tools/timeseries_digest.py write after.json [--duration 3]
    python tools/timeseries_digest.py compare before.json after.json

``write`` runs each shipped experiment in memory (no folder, no video, no figure), with
``--set duration=T`` when ``--duration`` is given (its phases are cut to it; T is cut down to a
whole number of the experiment's recording periods, for one whose steps do not fit), and stores the
SHA-256 of every recorded array (dtype, shape and bytes). ``compare`` prints, per experiment,
the keys whose arrays differ, the keys only one side has, and exits 1 if any array that both
sides record differs (a key added by a new feature is reported, not a failure).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np


def digest(array: np.ndarray) -> str:
    """SHA-256 of an array's dtype, shape and bytes."""
    h = hashlib.sha256(f"{array.dtype.str}{array.shape}".encode())
    h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


def write(out: Path, duration: float | None, only: list[str]) -> int:
    from deformbench import catalog, config, runner

    table = {}
    for name, path in catalog.shipped().items():
        if only and name not in only:
            continue
        cfg = config.load(path)
        if duration is not None:
            every = cfg.record.every
            cfg = config.load(path, [f"duration={round(max(1, math.floor(duration / every + 1e-9)) * every, 9)!r}"])
        result = runner.execute(cfg)
        table[name] = {"status": str(result.status), "arrays": {k: digest(v) for k, v in sorted(result.data.items())}}
        print(f"{name}: {result.status}, {len(result.data)} arrays", file=sys.stderr)
    out.write_text(json.dumps({"duration": duration, "runs": table}, indent=1) + "\n")
    return 0


def compare(before: Path, after: Path) -> int:
    a, b = (json.loads(p.read_text()) for p in (before, after))
    if a["duration"] != b["duration"]:
        print(f"the digests ran different durations: {a['duration']} and {b['duration']}")
        return 2
    changed = 0
    for name in sorted(set(a["runs"]) | set(b["runs"])):
        if name not in a["runs"] or name not in b["runs"]:
            print(f"{name}: only in {'after' if name in b['runs'] else 'before'}")
            continue
        x, y = a["runs"][name]["arrays"], b["runs"][name]["arrays"]
        differ = [k for k in sorted(set(x) & set(y)) if x[k] != y[k]]
        added, removed = sorted(set(y) - set(x)), sorted(set(x) - set(y))
        changed += bool(differ) or bool(removed)
        verdict = "identical" if not (differ or removed) else "CHANGED"
        notes = [f"differ: {', '.join(differ)}" if differ else "", f"removed: {', '.join(removed)}" if removed else "",
                 f"added: {', '.join(added)}" if added else ""]
        print(f"{name}: {verdict}" + "".join(f"; {n}" for n in notes if n))
    print(f"{changed} of {len(set(a['runs']) | set(b['runs']))} experiments changed")
    return 1 if changed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    w = sub.add_parser("write", help="digest every shipped experiment's timeseries into a JSON file")
    w.add_argument("out", type=Path)
    w.add_argument("--duration", type=float, help="run each for this long (--set duration=T)")
    w.add_argument("--only", nargs="+", default=[], metavar="NAME", help="only these experiments")
    c = sub.add_parser("compare", help="compare two digests; exit 1 if a recorded array changed")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = parser.parse_args(argv)
    if args.command == "write":
        return write(args.out, args.duration, args.only)
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
