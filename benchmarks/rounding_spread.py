#!/usr/bin/env python
"""How far honest rounding moves the paper's study: the spread behind the reproduction test's tolerances.

    python benchmarks/rounding_spread.py            # every variant below, a table per quantity class
    python benchmarks/rounding_spread.py --json F   # also write the worst deviation per quantity to F

``docs/results/results.json`` was written on one CPU. Another CPU rounds differently: OpenBLAS picks
its kernels by CPU (``OPENBLAS_CORETYPE``), numpy dispatches its SIMD loops by CPU features
(``NPY_DISABLE_CPU_FEATURES``), and the gait search may land a few ulp away. Each variant here
reruns the study (``run_study`` + ``run_beyond``) in a fresh process under one such difference, on
this machine, and compares every number with the committed file. RK45's step control amplifies a
last-bit difference into different sample times, so quantities taken over the solver's samples
(peaks, trapezoid integrals, the smallest interior normal force) move far more than smooth ones
(the gait, the touchdown state, event times). ``tests/test_reproduction.py`` uses the worst
deviation per class times a margin of ten.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results" / "results.json"
sys.path.insert(0, str(ROOT / "tests"))

#: (name, environment, ulp shift of the SLIP gait's touchdown state)
AVX2_ONLY = "X86_V4 AVX512_ICL AVX512_SPR"
VARIANTS = (
    ("this machine", {}, 0),
    ("OpenBLAS Haswell", {"OPENBLAS_CORETYPE": "Haswell"}, 0),
    ("OpenBLAS Zen", {"OPENBLAS_CORETYPE": "Zen"}, 0),
    ("OpenBLAS Sandybridge", {"OPENBLAS_CORETYPE": "Sandybridge"}, 0),
    ("OpenBLAS Nehalem", {"OPENBLAS_CORETYPE": "Nehalem"}, 0),
    ("numpy AVX2, OpenBLAS Zen", {"OPENBLAS_CORETYPE": "Zen", "NPY_DISABLE_CPU_FEATURES": AVX2_ONLY}, 0),
    ("gait state +1 ulp", {}, 1),
    ("gait state -1 ulp", {}, -1),
    ("gait state +4 ulp", {}, 4),
)

PROBE = r"""
import json, sys
import numpy as np
shift = int(sys.argv[2])
import biped_slip.studies.paper as study_module
from biped_slip.template.gait import find_periodic_gait
if shift:
    import dataclasses
    def shifted(*a, **k):
        g = find_periodic_gait(*a, **k)
        s = np.array(g.section_state, float)
        for _ in range(abs(shift)):
            s = np.nextafter(s, np.inf if shift > 0 else -np.inf)
        return dataclasses.replace(g, section_state=s)
    study_module.find_periodic_gait = shifted
from test_reproduction import _ours
study = study_module.run_study(study_module.StudyConfig())
study_module.run_beyond(study)
json.dump(_ours(study), open(sys.argv[1], "w"), default=float)
"""


def classify(key: str) -> str:
    """The class of a quantity, as ``tests/test_reproduction.py`` compares it."""
    from test_reproduction import classify as test_classify

    return test_classify(key)


def deviations(ours, ref, path="results", out=None):
    """(key, class, relative deviation, absolute deviation, path) of every number."""
    out = [] if out is None else out
    if isinstance(ref, dict):
        for k, v in ref.items():
            if k in ("seconds", "rhs_evaluations") or k not in ours:
                continue
            deviations(ours[k], v, f"{path}.{k}", out)
    elif isinstance(ref, list):
        for i, (a, b) in enumerate(zip(ours, ref)):
            deviations(a, b, f"{path}[{i}]", out)
    elif isinstance(ref, (int, float)) and not isinstance(ref, bool) and ours is not None:
        key = re.sub(r"\[\d+\]", "", path.split(".")[-1])
        d = abs(ours - ref)
        out.append((key, classify(key), d / abs(ref) if ref else d, d, path))
    return out


def probe_runs(probe: str, pythonpath=()):
    """Run the script ``probe`` once per rounding variant (:data:`VARIANTS`), each in a fresh
    process as ``probe OUT SHIFT`` with the variant's environment (``pythonpath`` put first on
    PYTHONPATH); yield (the variant's name, the JSON it wrote to OUT)."""
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "probe.py"
        script.write_text(probe)
        for name, env, shift in VARIANTS:
            out = Path(tmp) / "out.json"
            full_env = {
                k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")
            }
            full_env.update(env)
            if pythonpath:
                full_env["PYTHONPATH"] = os.pathsep.join([*map(str, pythonpath), full_env.get("PYTHONPATH", "")])
            subprocess.run([sys.executable, str(script), str(out), str(shift)], check=True, env=full_env, cwd=ROOT)
            yield name, json.loads(out.read_text())
            print(f"done: {name}", file=sys.stderr, flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the worst deviation per quantity here")
    args = parser.parse_args(argv)
    ref = json.loads(RESULTS.read_text())
    worst = collections.defaultdict(lambda: (0.0, 0.0, "", ""))
    by_class = collections.defaultdict(dict)
    for name, ours in probe_runs(PROBE, pythonpath=(ROOT / "tests",)):
        for key, cls, rel, d, path in deviations(ours, ref):
            if rel > worst[key][0]:
                worst[key] = (rel, d, path, name)
            best = by_class[cls].get(name, (0.0, 0.0, ""))
            if rel > best[0]:
                by_class[cls][name] = (rel, d, path)
    print("| class | variant | worst relative | absolute | where |\n|---|---|---|---|---|")
    for cls, rows in sorted(by_class.items()):
        for name, (rel, d, path) in rows.items():
            print(f"| {cls} | {name} | {rel:.2e} | {d:.2e} | {path} |")
    print("\n| quantity | class | worst relative | absolute | where | variant |\n|---|---|---|---|---|---|")
    for key, (rel, d, path, name) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
        if rel > 0:
            print(f"| {key} | {classify(key)} | {rel:.2e} | {d:.2e} | {path} | {name} |")
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {k: {"relative": v[0], "absolute": v[1], "path": v[2], "variant": v[3]} for k, v in worst.items()},
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
