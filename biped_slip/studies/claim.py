"""The paper's claim, answered: "it is almost impossible for a human scale biped robot to run with
this speed using available electric motors".

The paper gives one motor number, 50 kW (and 36.3 kg). :func:`paper_claim` runs both synchronizable
variants at :data:`~biped_slip.defaults.CLAIM_SPEEDS` with the studies' motor on every joint
(:func:`~biped_slip.studies.motors.paper_motor`: a DC motor whose torque-speed line peaks at those
50 kW; the stall torque is a stated assumption) through the speed study: what running needs, and
how many of 20 steps the robot runs with the motor's bounds. ``biped-slip reproduce`` adds the
table to ``results.md`` and ``results.json`` and its figure ``fig_claim.png``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .. import defaults
from ..json_tools import plain
from .motors import paper_motor, speed_study


def paper_claim(speeds=defaults.CLAIM_SPEEDS, steps: int = defaults.STEPS, workers: int | None = 2, tick=None) -> dict:
    """The speed study at ``speeds`` [m/s] with the studies' motor, ``steps`` steps per speed
    (``tick()`` after each of its runs)."""
    return speed_study(speeds=list(speeds), motor=paper_motor(), steps=steps, workers=workers, tick=tick)


def verdict(d: dict) -> str:
    """One sentence: the fastest speed each variant runs every step of with the motor (on this
    machine: at a marginal speed another CPU's rounding may decide otherwise)."""
    parts = []
    for v, r in d["variants"].items():
        fast = r["fastest_feasible_speed"]
        parts.append(f"{v} {fast:g} m/s" if fast is not None else f"{v} none")
    speeds = ", ".join(f"{s:g}" for s in d["speeds"])
    return f"the fastest of {speeds} m/s at which all {d['steps']} steps run with the motor: " + ", ".join(parts)


def add_claim(out: Path, say=None, speeds=defaults.CLAIM_SPEEDS, steps: int = defaults.STEPS, tick=None) -> dict:
    """Compute the claim, write ``fig_claim.png``, add its table to ``results.md`` and the study
    to ``results.json`` in ``out`` (written by the paper's study before), print the table."""
    import time

    from .. import plots

    t = time.perf_counter()
    d = paper_claim(speeds, steps, tick=tick)
    seconds = time.perf_counter() - t
    plots.save(
        plots.speed_study(d, title="The paper's claim: can it run with a 50 kW-class motor?"), out / "fig_claim.png"
    )
    table = claim_table(d)
    md = out / "results.md"
    md.write_text(
        md.read_text() + "\n## The paper's claim: running with a 50 kW-class motor\n\n" + f"{verdict(d)}.\n\n{table}\n"
    )
    doc = json.loads((out / "results.json").read_text())
    doc["paper_claim"] = plain(d)
    doc["seconds"]["paper_claim"] = seconds
    (out / "results.json").write_text(json.dumps(doc, indent=2))
    if say:
        say(f"the paper's claim: {verdict(d)}  [{seconds:.1f} s]")
        print(table)
    return d


def claim_table(d: dict) -> str:
    """The speed study ``d`` as the Markdown table of the paper's claim: per variant and speed, what
    running needs (peak torque, power, share of the motor) and whether the motor runs it."""
    m = d["motor"]
    head = (
        f"Motor (every joint): stall torque {m['stall_torque']:g} N m, no-load speed {m['no_load_speed']:g} rad/s "
        f"(its line peaks at {m['largest_power'] / 1e3:g} kW, the paper's figure), {d['steps']} steps per speed.\n\n"
    )
    rows = [
        "| variant (Kg) | speed [m/s] | needs: peak torque [N m] | peak power [kW] | share of the motor | "
        f"with the motor: steps run of {d['steps']} | time at a bound per step [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for v, r in d["variants"].items():
        for i, speed in enumerate(d["speeds"]):
            t, p, u = r["peak_torque"][i], r["peak_power"][i], r["peak_utilization"][i]
            n, end = r["steps_completed"][i], r["end"][i]
            sat = r["saturated_time"][i]
            ran = "no gait" if n is None else (f"{n} (completed)" if end == "completed" else f"{n} (falls)")
            per_step = 1e3 * sat / max(n, 1) if sat is not None and n else None
            rows.append(
                f"| {v} ({d['gear_ratios'][v]:g}) | {speed:g} | {_fmt(t, '.1f')} | {_fmt(p, '.1f', 1e-3)} | "
                f"{_fmt(u, '.2f')} | {ran} | {_fmt(per_step, '.1f')} |"
            )
    note = (
        "\n\nA run that falls is chaotic: how many steps it runs before it falls, and the event that ends "
        "it, change with the last bits another CPU rounds differently (`python benchmarks/claim_spread.py` "
        "measures the spread). What is robust: which runs complete all their steps, except where the spread "
        "says a speed is marginal."
    )
    return head + "\n".join(rows) + note


def _fmt(x, spec: str, scale: float = 1.0) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x * scale, spec)
