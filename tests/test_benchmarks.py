"""The benchmark script stays alive: a shrunk run writes every entry (timings are not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "run.py"


def test_benchmark_quick_run(tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--out", str(out)], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    d = json.loads(out.read_text())
    assert {"pinocchio_us", "symbolic_us", "ratio"} <= set(d["rhs"])
    assert d["rhs"]["ratio"] == d["rhs"]["symbolic_us"] / d["rhs"]["pinocchio_us"]
    for key in ("stance_ms", "full_step_ms", "find_periodic_gait_ms", "stability_map_12x12_s", "reproduce_s"):
        assert {"median", "min", "max"} <= set(d[key])
        assert d[key]["min"] <= d[key]["median"] <= d[key]["max"]
    assert d["machine"]["cores"] >= 1 and "| benchmark |" in proc.stdout
