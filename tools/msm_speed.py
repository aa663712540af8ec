"""Median of interleaved repeats: whole-run kinematic steps/s of msm_sheet with and without its
MSM sheet (docs/msm.md, "Speed"). Usage: PYTHONPATH=$PWD python tools/msm_speed.py [REPEATS]."""
import statistics
import sys

from deformbench import config, runner

base = ["duration=2.0", "record.every=null", "phases=[]"]
cfgs = {"msm sheet 10x10": config.load("experiments/msm_sheet.yaml", base),
        "no object": config.load("experiments/msm_sheet.yaml", base + ["object=null"])}
rates = {k: [] for k in cfgs}
for _ in range(int(sys.argv[1]) if len(sys.argv) > 1 else 7):
    for name, c in cfgs.items():
        r = runner.execute(c)
        rates[name].append(c.steps / r.summary["wall_time"])
for name, v in rates.items():
    print(f"{name}: median {statistics.median(v):.0f} steps/s over {len(v)} repeats "
          f"(min {min(v):.0f}, max {max(v):.0f})")
