"""The engine's refactoring keeps the paper's study: every number of docs/results/results.json again.

Physical quantities are compared at 1e-9 relative. Two kinds are compared otherwise, because they
are not smooth functions of the inputs: the numerical-noise quantities (sync errors ~1e-11, the
gait residual ~1e-12, take-off time differences ~1e-12), which must stay at noise level, and the
extremes taken over the solver's samples (the smallest interior normal force, the friction
coefficient needed, the trapezoid work integrals), which move with the sample times; event times
are compared to 1e-9 s (the flight is now integrated in Pinocchio's coordinates, so RK45 takes
other steps there: the swing foot's touchdown moves by 9e-11 s). The one shared copy of the polar formulas
moves the SLIP gait's touchdown state by a few ulp (5.8e-15 m/s in l_dot) and RK45's step control
amplifies that to 1.7e-10 s in the sample times; started from the reference's own touchdown state,
the stance is reproduced to 1e-11 (second test; results.json was written by a
slightly earlier version of the law, so not bit for bit).
"""

import dataclasses
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "results.json"
NOT_COMPARED = {"seconds", "rhs_evaluations"}  # wall-clock times; the solver's evaluation count
NOISE = {"sync_error", "residual", "takeoff_time_difference"}  # absolute, at noise level
# extremes and trapezoid integrals over the solver's samples
SAMPLED = {"min_normal_force_interior", "friction_coefficient_needed", "positive_work", "negative_work"}
TIMES = {"time"}  # event times [s]: the flight is integrated in Pinocchio's coordinates now


def _compare(ours, ref, path, bad, kind="physics"):
    if isinstance(ref, dict):
        assert isinstance(ours, dict), path
        for k, v in ref.items():
            if k in NOT_COMPARED:
                continue
            assert k in ours, f"{path}.{k} missing"
            sub = "noise" if k in NOISE else "sampled" if k in SAMPLED else "time" if k in TIMES else kind
            _compare(ours[k], v, f"{path}.{k}", bad, sub)
    elif isinstance(ref, list):
        assert isinstance(ours, list) and len(ours) == len(ref), path
        for i, (a, b) in enumerate(zip(ours, ref)):
            _compare(a, b, f"{path}[{i}]", bad, kind)
    elif isinstance(ref, bool) or ref is None or isinstance(ref, str):
        assert ours == ref, f"{path}: {ours!r} != {ref!r}"
    else:
        diff = abs(ours - ref)
        ok = {
            "noise": diff <= 1e-10 and abs(ours) <= 1e-9,
            "sampled": diff <= 1e-5 * abs(ref),
            "time": diff <= 1e-9,  # [s], RK45's tolerance
            "physics": diff <= 1e-9 * abs(ref),
        }[kind]
        if not ok:
            bad.append((path, ours, ref, kind))


def _ours(study):
    from biped_slip.study import ASSUMPTIONS, PAPER

    return json.loads(
        json.dumps(
            {
                "config": {**asdict(study.config), "options": asdict(study.config.options)},
                "gait": study.gait.to_dict(),
                "cases": study.summaries(),
                "comparison": study.comparison(),
                "paper": PAPER,
                "assumptions": list(ASSUMPTIONS),
                "beyond_the_paper": {name: study.beyond[name].summary() for name in study.beyond},
                "series_stiffness_study": study.stiffness_study,
            },
            default=float,
        )
    )


def test_study_reproduces_results_json():
    from biped_slip.study import StudyConfig, run_beyond, run_study

    ref = json.loads(RESULTS.read_text())
    bad = []
    study = run_study(StudyConfig())
    run_beyond(study)
    _compare(_ours(study), ref, "results", bad)
    assert not bad, "\n".join(f"{p}: {a!r} vs {b!r} ({k})" for p, a, b, k in bad[:20])


def test_stance_is_exact_from_the_reference_touchdown_state():
    from biped_slip.gait import find_periodic_gait
    from biped_slip.study import CASES, StudyConfig, run_case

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
        s = run_case(case, StudyConfig(), gait)[1].summary()
        _compare({k: s[k] for k in stance_keys}, {k: ref["cases"][case.name][k] for k in stance_keys}, case.name, bad)
        # the stance's path is the same: as many right-hand side evaluations within the flight's change
        assert abs(s["rhs_evaluations"] - ref["cases"][case.name]["rhs_evaluations"]) < 40
    assert not bad, bad
