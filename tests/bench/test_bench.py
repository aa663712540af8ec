"""`deformbench bench --quick` produces a complete table (its shape is checked, never a speed)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_quick_bench_table_is_complete(tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run([sys.executable, "-m", "deformbench", "bench", "--quick", "--json", str(out)],
                          capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"}, timeout=600)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert doc["quick"] is True and doc["cpus"] >= 1
    rows = doc["rows"]
    sections = [r["section"] for r in rows]
    counts = {s: sections.count(s) for s in dict.fromkeys(sections)}
    assert counts == {"1 physics-loop overhead": 8, "2 kinematic throughput": 8, "3 rendering": 1,
                      "4 sweep scaling": 1, "5 object resolution": 5}
    for r in rows:
        assert r["value"] is not None and math.isfinite(r["value"]) and r["value"] > 0, r
        if r["target"]:
            assert isinstance(r["met"], bool) and r["ratio"] > 0, r
    exponent = rows[-1]
    assert exponent["case"].startswith("fitted exponent") and 0.2 < exponent["value"] < 3.0
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("| section | case | value") and len(lines) == 2 + len(rows)
