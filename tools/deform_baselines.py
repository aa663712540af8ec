"""The baselines of issue 24 on a local copy of DEFORM's recordings (github.com/roahmlab/DEFORM;
it has no license, so deformbench ships none of it: clone it and give its folder).

    python tools/deform_baselines.py ~/data/DEFORM [--set DLO1] [--split eval]

prints, per recording of data_set/SET/SPLIT/, the free markers' mean Euclidean error (mm) and
DEFORM's L1 over all markers (m) of each baseline in deformbench.recordings.baselines (straight
segment between the ends; frame 0 carried rigidly by the first held end; frame 0 translated
with its outer marker), then their means over the files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from deformbench.errors import Error
from deformbench.recordings import baselines, read

BASELINES = {"straight": baselines.straight, "rigid": baselines.rigid, "translated": baselines.translated}


def scores(path: Path) -> dict[str, tuple[float, float]]:
    """Baseline name -> (free-marker mean error in mm, L1 in m) on the recording at ``path``."""
    rec = read(path)
    out = {}
    for name, predict in BASELINES.items():
        predicted = predict(rec.markers, rec.held)
        out[name] = (baselines.free_error(predicted, rec.markers, rec.free).mean() * 1e3,
                     baselines.l1(predicted, rec.markers))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a clone of github.com/roahmlab/DEFORM")
    parser.add_argument("--set", default="DLO1", help="the data set, data_set/SET (default DLO1)")
    parser.add_argument("--split", default="eval", choices=["train", "eval"], help="default eval")
    args = parser.parse_args(argv)
    files = sorted((args.folder / "data_set" / args.set / args.split).glob("*.pkl"), key=lambda p: int(p.stem))
    if not files:
        print(f"deform_baselines: no .pkl files in {args.folder / 'data_set' / args.set / args.split}", file=sys.stderr)
        return 2
    header = "".join(f"  {name + ' mm':>13} {name + ' L1 m':>14}" for name in BASELINES)
    print(f"{'file':<10}{header}")
    rows = []
    for path in files:
        try:
            row = scores(path)
        except Error as exc:
            print(f"deform_baselines: {exc}", file=sys.stderr)
            return 2
        rows.append(row)
        print(f"{path.name:<10}" + "".join(f"  {mm:13.1f} {l1:14.4f}" for mm, l1 in row.values()))
    means = {name: np.mean([row[name] for row in rows], axis=0) for name in BASELINES}
    print(f"{'mean':<10}" + "".join(f"  {mm:13.1f} {l1:14.4f}" for mm, l1 in means.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
