"""Beyond the paper: the robot with a torso beside the paper's point-mass robot.

The paper's step (10 m/s, 0.33 rad, one stance synchronized with the SLIP) for the torso robot, with
and without parallel springs and rotor inertia, in the paper's torque and power table beside the
point-mass robot. Which motor pays for holding the torso: each motor's peak of the torso task's
share of its torque, u - u0, where u0 is the CoM task's least-norm torque alone at the same state
(the law without the torso's PD, :mod:`biped_slip.control.torso`).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..control.pinv import SynchronizationLaw
from ..json_tools import plain
from ..robot.model import build_biped
from ..running import simulate_step

#: (name, variant, with rotor inertia, label) of the torso cases.
TORSO_CASES = (
    ("torso_rotor", "torso", True, "torso, parallel springs, with rotor inertia"),
    ("torso_norotor", "torso", False, "torso, parallel springs, without rotor inertia"),
    ("torso_nospring_rotor", "torso_nospring", True, "torso, no springs, with rotor inertia"),
    ("torso_nospring_norotor", "torso_nospring", False, "torso, no springs, without rotor inertia"),
)
#: The paper's point-mass cases shown beside them (names of :data:`biped_slip.studies.paper.CASES`).
POINT_MASS_CASES = ("parallel_rotor", "parallel_norotor", "nospring_rotor", "nospring_norotor")


def torso_share(biped, result, slip) -> list[float]:
    """Each motor's peak ``abs(u - u0)`` [N m] over the stance: the torque the torso task adds to the CoM
    task's least-norm torque u0 at the same state."""
    stance = result.phase(0, 0)
    law = SynchronizationLaw(biped.model, biped.data, biped.B, biped.springs.torque, slip)
    share = np.zeros(biped.n_motors)
    for q, qd, u in zip(stance["q"], stance["qd"], stance["u"]):
        law(*biped.to_pinocchio(q, qd))
        share = np.maximum(share, np.abs(np.asarray(u) - law.u))
    return share.tolist()


def run_torso_cases(gait, rotor_inertia: float, gear_ratio: float, options=None, progress=None) -> dict:
    """Simulate the torso cases on ``gait``: {name: {label, motors, summary fields, torso_share}}."""
    out = {}
    for name, variant, with_rotor, label in TORSO_CASES:
        t = time.perf_counter()
        biped = build_biped(variant, rotor_inertia=rotor_inertia if with_rotor else 0.0, gear_ratio=gear_ratio)
        kwargs = {} if options is None else {"options": options}
        result = simulate_step(biped, gait, **kwargs)
        s = result.step_summary()
        out[name] = {"label": label, **s, "torso_share": torso_share(biped, result, gait.params)}
        if progress:
            progress(
                f"{label}: sync error {max(s['sync_error'].values()):.1e}, peak torque {max(s['peak_torque']):.1f} N m, "
                f"torso pitch error {np.degrees(s['torso_pitch_peak_error']):.1e} deg  [{time.perf_counter() - t:.2f} s]"
            )
    return out


def _per_motor(names, values, scale=1.0, fmt=".1f") -> str:
    return ", ".join(f"{n} {v * scale:{fmt}}" for n, v in zip(names, values))


def torso_table(point_mass: dict, torso: dict) -> str:
    """The Markdown table: peak torque and power per motor, point-mass robot beside the torso robot,
    and the torso task's share of each torso motor's torque."""
    lines = [
        "| Robot | Peak motor torque [N m] | Peak motor power [kW] | Torso task's share [N m] |",
        "|---|---|---|---|",
    ]
    rows = [(f"point mass, {d['label']}", d) for d in point_mass.values()] + [(d["label"], d) for d in torso.values()]
    for label, d in rows:
        share = _per_motor(d["motors"], d["torso_share"]) if "torso_share" in d else "-"
        lines.append(
            f"| {label} | {_per_motor(d['motors'], d['peak_torque'])} | "
            f"{_per_motor(d['motors'], d['peak_power'], 1e-3)} | {share} |"
        )
    return "\n".join(lines)


def add_torso(study, out: Path, say=None) -> dict:
    """Run the torso cases beside ``study``'s point-mass ones; add their table to ``results.md`` and
    their summaries to ``results.json`` in ``out`` (written by the study before); print the table."""
    t = time.perf_counter()
    c = study.config
    torso = run_torso_cases(study.gait, c.rotor_inertia, c.gear_ratio, c.options, say)
    seconds = time.perf_counter() - t
    summaries = study.summaries()
    point_mass = {name: summaries[name] for name in POINT_MASS_CASES if name in summaries}
    table = torso_table(point_mass, torso)
    md = out / "results.md"
    md.write_text(
        md.read_text()
        + "\n## Beyond the paper: a robot with a torso (four motors, the torso upright in the null space)\n\n"
        + "The torso task's share: each motor's peak of the torque the torso's PD adds to the CoM task's "
        + "least-norm torque at the same state.\n\n"
        + f"{table}\n"
    )
    doc = json.loads((out / "results.json").read_text())
    doc["torso"] = plain(torso)
    doc["seconds"]["torso"] = seconds
    (out / "results.json").write_text(json.dumps(doc, indent=2))
    if say:
        print(table)
    return torso
