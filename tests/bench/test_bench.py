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
    assert (doc["quick"], doc["repeat"], doc["budget"]) == (True, 2, 0.0)
    assert doc["machine"]["cores"] >= 1 and set(doc["machine"]) == {"cpu", "cores", "os", "load_start", "load_end",
                                                                    "yardstick_start", "yardstick_end"}
    assert all(0 < doc["machine"][k] < 60 for k in ("yardstick_start", "yardstick_end"))
    assert set(doc["versions"]) == {"deformbench", "mujoco", "numpy", "python"}
    assert doc["commit"] is None or len(doc["commit"]["sha"]) == 40
    rows = doc["rows"]
    sections = [r["section"] for r in rows]
    counts = {s: sections.count(s) for s in dict.fromkeys(sections)}
    assert counts == {"1 physics-loop overhead": 9, "2 kinematic throughput": 8, "3 rendering": 1,
                      "4 sweep scaling": 1, "5 object resolution": 5, "6 where users wait": 6,
                      "7 safety and next issues": 16}
    for r in rows:
        if r["issue"] is not None:
            assert r["samples"] == [] and r["value_stats"] is None and r["met"] is None, r
            continue
        assert len(r["samples"]) == 2 and all(math.isfinite(x) and x > 0 for s in r["samples"] for x in s), r
        if r["target"]:
            assert isinstance(r["met"], bool) and isinstance(r["straddles"], bool), r
    exponent = rows[23]  # the last of section 5
    assert exponent["case"].startswith("fitted exponent") and 0.2 < exponent["value_stats"]["median"] < 3.0
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("| section | case | value") and len(lines) == 2 + len(rows)
    assert not any("not yet measured (issue" in line for line in lines)  # issues 23 and 24 filled theirs
