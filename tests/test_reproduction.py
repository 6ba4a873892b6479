"""The paper's study is reproduced: every number of docs/results/results.json again, at the spread
that honest rounding gives on another CPU.

The committed file was written on one machine. ``benchmarks/rounding_spread.py`` measures how far
other rounding moves each number: it reruns the study on this machine with other OpenBLAS kernels
(Haswell, Zen, Sandybridge, Nehalem), with numpy's SIMD loops limited to AVX2, and with the SLIP
gait's touchdown state shifted by 1 and 4 ulp. RK45's step control turns such last-bit differences
into different sample times, so the classes differ by orders of magnitude (worst measured
deviation, relative unless said):

* ``smooth`` (the gait, the touchdown state, stance and flight times, spring pre-loads,
  eigenvalues): 5.1e-12 -> tolerance 1e-10 relative; ``time`` (event times): 1.9e-12 s -> 1e-10 s;
* ``sampled`` (extremes and trapezoid integrals over the solver's samples: peak torque and power,
  over the step and per phase, the smallest trailing-foot height and swing-foot clearance, positive
  and negative work, peak deflection and energy, the SLIP's peak force, the comparison's
  derived percentages): 3.8e-7 -> tolerance 4e-6 relative;
* ``edge`` (taken where the normal force falls steeply to zero): the smallest interior normal
  force moved by 0.065 N (49 N, on a peak normal force of 4690 N) -> 2e-4 of the step's peak normal
  force (0.94 N); the friction coefficient needed by 7.9e-6 -> 1e-4 relative;
* ``noise`` (synchronization errors ~1e-15, the gait residual ~1e-12, take-off time differences
  ~1e-13): absolute 1e-10 and below 1e-9.

Numbers that are zero in exact arithmetic (a torso pitch held at 0, H_G's change in a synchronized
stance, ~1e-9) are compared absolutely at 1e-12 (``ZERO_ATOL``); the peak friction ratio is in
the edge class with the friction coefficient needed (the same quantity). The torso cases were not
in the rounding-spread measurement; their keys fall in the classes above by what they are.
The per-phase peaks and the sampled minima were classed smooth by omission until a CPU other than
the committed file's moved them by 3e-10 to 4e-8 relative (as sampled peaks move). The tolerances are
about ten times the worst measured spread (``python benchmarks/rounding_spread.py``). What is bit-exact (the same process and
inputs, a Dask cluster against local processes) is tested bit for bit elsewhere.
"""

import dataclasses
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "results.json"
# wall-clock times; the solver's evaluation count; the paper's claim (16 bounded runs of 20 steps:
# reproduce's, too slow for the suite; tests/test_study.py checks it shrunk to one speed)
NOT_COMPARED = {"seconds", "rhs_evaluations", "paper_claim"}
NOISE = {
    "sync_error",
    "rho",
    "gamma",
    "residual",
    "takeoff_time_difference",
    "torso_pitch_peak_error",
    "landing_foot_height",
}
#: A smooth or sampled number this close to zero is rounding (a torso pitch that is 0 in exact
#: arithmetic comes out 0 or -2.2e-16): compared absolutely, not relative to itself.
ZERO_ATOL = 1e-12
SAMPLED = {
    "peak_torque",
    "peak_torque_stance",
    "peak_torque_flight",
    "peak_joint_torque",
    "peak_power",
    "peak_power_stance",
    "peak_power_flight",
    "min_trailing_foot_height",
    "min_swing_clearance",
    "positive_work",
    "negative_work",
    "spring_deflection_peak",
    "spring_energy_peak",
    "peak_normal_force",
    "peak_force",
    "value",
    "torso_share",
    "torso_pitch_range",
}
EDGE = {"min_normal_force_interior", "friction_coefficient_needed", "friction_ratio_peak"}
TIMES = {"time"}
#: Tolerances per class (see the module docstring for the measured spread behind each).
SMOOTH_RTOL, SAMPLED_RTOL, TIME_ATOL = 1e-10, 4e-6, 1e-10
#: the edge class: the smallest interior normal force against the step's peak normal force, the
#: friction coefficient against itself
EDGE_FORCE_RTOL, EDGE_RTOL = 2e-4, 1e-4


def classify(key: str) -> str:
    """The class of a quantity by its key: smooth, sampled, edge, time or noise."""
    if key in NOISE:
        return "noise"
    if key in SAMPLED:
        return "sampled"
    if key in EDGE:
        return "edge"
    return "time" if key in TIMES else "smooth"


def _compare(ours, ref, path, bad, kind="smooth", scale=None):
    """Append (path, ours, ref, class) to ``bad`` for every number outside its class's tolerance; a
    key of a special class sets it for everything under it, others inherit their parent's."""
    if isinstance(ref, dict):
        assert isinstance(ours, dict), path
        scale = ref.get("peak_normal_force", scale)  # the edge class's scale within one step
        for k, v in ref.items():
            if k in NOT_COMPARED:
                continue
            assert k in ours, f"{path}.{k} missing"
            sub = classify(k)
            _compare(ours[k], v, f"{path}.{k}", bad, kind if sub == "smooth" else sub, scale)
    elif isinstance(ref, list):
        assert isinstance(ours, list) and len(ours) == len(ref), path
        for i, (a, b) in enumerate(zip(ours, ref)):
            _compare(a, b, f"{path}[{i}]", bad, kind, scale)
    elif isinstance(ref, bool) or ref is None or isinstance(ref, str):
        assert ours == ref, f"{path}: {ours!r} != {ref!r}"
    else:
        diff = abs(ours - ref)
        force = path.endswith("min_normal_force_interior") and scale is not None
        edge_tol = EDGE_FORCE_RTOL * scale if force else EDGE_RTOL * abs(ref)
        ok = {
            "noise": diff <= 1e-10 and abs(ours) <= 1e-9,
            "sampled": diff <= max(SAMPLED_RTOL * abs(ref), ZERO_ATOL),
            "edge": diff <= edge_tol,
            "time": diff <= TIME_ATOL,  # [s]
            "smooth": diff <= max(SMOOTH_RTOL * abs(ref), ZERO_ATOL),
        }[kind]
        if not ok:
            bad.append((path, ours, ref, kind))


def _ours(study):
    from biped_slip.studies.paper import ASSUMPTIONS, PAPER
    from biped_slip.studies.torso import run_torso_cases

    return json.loads(
        json.dumps(
            {
                "config": {**asdict(study.config), "options": asdict(study.config.options)},
                "gait": study.gait.to_dict(),
                "cases": study.summaries(),
                "comparison": study.comparison(),
                "paper": PAPER,
                "assumptions": list(ASSUMPTIONS),
                "beyond_the_paper": {name: study.beyond[name].step_summary() for name in study.beyond},
                "series_stiffness_study": study.stiffness_study,
                "torso": run_torso_cases(study.gait, study.config.rotor_inertia, study.config.gear_ratio),
            },
            default=float,
        )
    )


def test_study_reproduces_results_json():
    from biped_slip.studies.paper import StudyConfig, run_beyond, run_study

    ref = json.loads(RESULTS.read_text())
    bad = []
    study = run_study(StudyConfig())
    run_beyond(study)
    _compare(_ours(study), ref, "results", bad)
    assert not bad, "\n".join(f"{p}: {a!r} vs {b!r} ({k})" for p, a, b, k in bad[:20])


def test_stance_is_exact_from_the_reference_touchdown_state():
    from biped_slip.studies.paper import CASES, StudyConfig, run_case
    from biped_slip.template.gait import find_periodic_gait

    ref = json.loads(RESULTS.read_text())
    td = ref["gait"]["touchdown"]
    gait = dataclasses.replace(
        find_periodic_gait(), section_state=np.array([td["alpha"], td["l_dot"], td["alpha_dot"]])
    )
    stance_keys = (
        "stance_time",
        "peak_torque",
        "peak_joint_torque",
        "peak_power",
        "positive_work",
        "negative_work",
        "min_normal_force_interior",
        "peak_normal_force",
        "friction_coefficient_needed",
        "sync_error",
        "q0",
        "qd0",
        "takeoff_time_difference",
    )
    bad = []
    for case in CASES:
        if case.variant == "series":
            continue
        s = run_case(case, StudyConfig(), gait)[1].step_summary()
        _compare({k: s[k] for k in stance_keys}, {k: ref["cases"][case.name][k] for k in stance_keys}, case.name, bad)
        # the stance's path is the same: as many right-hand side evaluations within the flight's change
        assert abs(s["rhs_evaluations"] - ref["cases"][case.name]["rhs_evaluations"]) < 40
    assert not bad, bad
