#!/usr/bin/env python
"""How far honest rounding moves the paper's claim: the steps each bounded run completes.

    python benchmarks/claim_spread.py                 # a table: steps completed per robot and speed
    python benchmarks/claim_spread.py --json F        # also write it (docs/results/claim_spread.json)

``biped-slip reproduce`` runs both robots 20 steps at 4 to 10 m/s with the paper's motor (the
claim). A run that completes its steps does so under any rounding; a run that falls is chaotic:
how many steps it runs before it falls, and by which event, changes with the last bits. This
reruns the claim in a fresh process under each of ``benchmarks/rounding_spread.py``'s rounding
variants (other OpenBLAS kernels, numpy's SIMD loops limited to AVX2, the SLIP gait's touchdown
state shifted by 1 and 4 ulp) and reports, per robot and speed, the range of steps completed and
the events that ended the falling runs. The claim's table says what is robust from this.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rounding_spread import VARIANTS, probe_runs

ROOT = Path(__file__).resolve().parents[1]

PROBE = r"""
import json, sys
import numpy as np
shift = int(sys.argv[2])
import biped_slip.studies.motors as motors
if shift:
    import dataclasses
    from biped_slip.template import gait as gait_module
    original = gait_module.find_periodic_gait
    def shifted(*a, **k):
        g = original(*a, **k)
        s = np.array(g.section_state, float)
        for _ in range(abs(shift)):
            s = np.nextafter(s, np.inf if shift > 0 else -np.inf)
        return dataclasses.replace(g, section_state=s)
    gait_module.find_periodic_gait = shifted
    import biped_slip.sweeps.evaluate as evaluate
    evaluate.find_periodic_gait = shifted
from biped_slip.studies.claim import paper_claim
d = paper_claim()
json.dump({v: {"speeds": d["speeds"], "steps": r["steps_completed"], "end": r["end"]}
           for v, r in d["variants"].items()}, open(sys.argv[1], "w"))
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the spread here")
    args = parser.parse_args(argv)
    runs = dict(probe_runs(PROBE))
    first = next(iter(runs.values()))
    spread = {}
    print("| robot | speed [m/s] | steps completed of 20: min - max | events that ended the runs that fell |")
    print("|---|---|---|---|")
    for robot, r in first.items():
        for i, speed in enumerate(r["speeds"]):
            steps = [runs[n][robot]["steps"][i] for n in runs]
            ends = sorted({runs[n][robot]["end"][i] for n in runs} - {"completed"})
            spread.setdefault(robot, []).append(
                {"speed": speed, "steps_min": min(steps), "steps_max": max(steps), "steps": steps, "ends": ends}
            )
            print(f"| {robot} | {speed:g} | {min(steps)} - {max(steps)} | {', '.join(ends) or '-'} |")
    if args.json:
        doc = {"variants": [n for n, _, _ in VARIANTS], "spread": spread}
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
