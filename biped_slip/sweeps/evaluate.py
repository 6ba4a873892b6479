"""One case of a sweep: its robot, gait and simulation, and the row it gives.

Each worker keeps the robots, gaits and robot gaits it built (``lru_cache``) for the cases that
need the same ones. Per-motor columns are named by the robot's motors (``peak_torque_hip``, ...);
the row's ``motors`` column lists them in order.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import asdict

import numpy as np

from .. import defaults
from ..errors import BipedSlipError, ParameterError
from ..robot.model import build_biped
from ..running import find_robot_gait, run, simulate_step
from ..template.gait import find_periodic_gait
from .cases import CaseSpec

#: The conventional springs of a kneed biped that a sweep's stiffness fields set (series_stiffness:
#: every spring of a series robot; other robots ignore it).
SPRING_FIELDS = {
    "hip_stiffness": "hip_spring",
    "knee_stiffness_stance": "stance_knee_spring",
    "knee_stiffness_swing": "swing_knee_spring",
}
#: The per-motor quantities of a row, with their units.
PER_MOTOR = {
    "peak_torque": "N m",
    "peak_power": "W",
    "positive_work": "J",
    "saturated_time": "s",
    "peak_rotor_speed": "rad/s",
}
#: The columns of a row beyond the spec's fields and the per-motor ones, with their units.
COLUMNS = {
    "key": "",
    "end": "",
    "reason": "",
    "motors": "",
    "cost_of_transport": "1",
    "sync_error": "m, rad",
    "steps_completed": "1",
    "peak_utilization": "1",
    "wall_time": "s",
}


def spring_overrides(biped, fields: dict) -> dict:
    """{spring name: stiffness [N m/rad]} from a case's stiffness fields (NaN: the description's)."""
    out = {}
    if biped.is_series:
        k = fields["series_stiffness"]
        return {} if math.isnan(k) else dict.fromkeys(biped.spring_names, float(k))
    for name, spring in SPRING_FIELDS.items():
        value = fields[name]
        if math.isnan(value):
            continue
        if spring not in biped.spring_names:
            raise ParameterError(
                f"{name} sets {spring!r}, which {biped.variant} has not; its springs: {', '.join(biped.spring_names)}"
            )
        out[spring] = float(value)
    return out


@functools.lru_cache(maxsize=16)
def _model(variant, gear_ratio, rotor_inertia, hip, knee_st, knee_sw, series, urdf="", limits=None):
    base = build_biped(variant, urdf_path=urdf or None)
    fields = dict(zip((*SPRING_FIELDS, "series_stiffness"), (hip, knee_st, knee_sw, series)))
    stiffness = spring_overrides(base, fields)
    return build_biped(
        variant,
        rotor_inertia=rotor_inertia,
        gear_ratio=gear_ratio,
        stiffness=stiffness or None,
        urdf_path=urdf or None,
        limits=limits if limits is not None and limits.limited else None,
    )


@functools.lru_cache(maxsize=64)
def _gait(speed, touchdown_angle):
    return find_periodic_gait(speed, touchdown_angle=touchdown_angle, with_stability=False)


@functools.lru_cache(maxsize=16)
def _robot_gait(model_key: tuple, gait_key: tuple):
    """The robot's periodic gait of a model and a SLIP gait (the same whatever the model error or
    the number of steps, so a sweep over those searches it once per worker)."""
    return find_robot_gait(_model(*model_key), _gait(*gait_key))


def _model_key(spec: CaseSpec) -> tuple:
    return (
        spec.variant,
        spec.gear_ratio,
        spec.rotor_inertia,
        spec.hip_stiffness,
        spec.knee_stiffness_stance,
        spec.knee_stiffness_swing,
        spec.series_stiffness,
        spec.urdf,
        spec.limits if spec.enforce_limits else None,
    )


def _summarize(spec: CaseSpec, biped) -> dict:
    gait = _gait(spec.speed, spec.touchdown_angle)
    weight = biped.total_mass * defaults.GRAVITY
    if spec.controller == "run":
        r = run(
            biped,
            gait,
            steps=spec.steps,
            model_error=spec.model_error,
            robot_gait=_robot_gait(_model_key(spec), (spec.speed, spec.touchdown_angle)),
            law=spec.law,
        )
        steps = r.completed_steps
        if not steps:
            return {"end": r.end}
        share = r.utilization([spec.limits] * biped.n_motors)
        length = sum(s.step_length for s in steps)
        u, p = np.abs(r.arrays["u"]), r.arrays["power"]
        work = np.trapezoid(np.clip(p, 0, None), r.arrays["t"], axis=0) / len(steps)
        return {
            "end": r.end,
            "peak_torque": np.max(u, axis=0),
            "peak_power": np.max(np.abs(p), axis=0),
            "positive_work": work,
            "cost_of_transport": float(np.sum(work) * len(steps) / (weight * length)),
            "sync_error": max(s.largest_sync_error for s in steps),
            "steps_completed": len(steps),
            "saturated_time": np.sum([s.saturated_time for s in r.steps], axis=0),
            "peak_utilization": float(np.max(share)) if spec.limits.torque_limited else math.nan,
            "peak_rotor_speed": np.max(np.abs(r.arrays["rotor_speed"]), axis=0),
        }
    law = "dynamic-extension" if spec.controller == "dynamic-extension" else spec.law
    result = simulate_step(biped, gait, law=law, with_flight=False)
    s = result.steps[0]
    # the step's length on the SLIP: the CoM's travel over stance + flight (the foot lands there)
    length = gait.stride_length
    work = np.array(s.positive_work)
    return {
        "end": s.stance_end,
        "peak_torque": s.peak_torque,
        "peak_power": s.peak_power,
        "positive_work": work,
        "cost_of_transport": float(np.sum(work) / (weight * length)),
        "sync_error": s.largest_sync_error,
        "steps_completed": 1 if s.stance_end == "takeoff" else 0,
        "saturated_time": s.saturated_time,
        "peak_utilization": float(np.max(result.utilization([spec.limits] * biped.n_motors)))
        if spec.limits.torque_limited
        else math.nan,
        "peak_rotor_speed": np.max(np.abs(result.arrays["rotor_speed"]), axis=0),
    }


def evaluate_case(spec: CaseSpec) -> dict:
    """The row of one case: its fields, ``key``, the results (NaN where the case failed), ``end``
    (the event that ended it, or "error") and ``reason`` (empty, or why it failed)."""
    t0 = time.perf_counter()
    row = {**asdict(spec), "key": spec.key(), "reason": "", "motors": ""}
    out = {
        "end": "error",
        "cost_of_transport": math.nan,
        "sync_error": math.nan,
        "steps_completed": 0,
        "peak_utilization": math.nan,
    }
    motors: tuple = ()
    try:
        biped = _model(*_model_key(spec))
        motors = biped.motor_names
        out.update(_summarize(spec, biped))
    except BipedSlipError as exc:  # no gait, unreachable posture, B' = 0 ...: a row with its reason
        row["reason"] = f"{type(exc).__name__}: {exc}"
    row["motors"] = ",".join(motors)
    for what in PER_MOTOR:
        values = out.get(what, [math.nan] * len(motors))
        for motor, value in zip(motors, values):
            row[f"{what}_{motor}"] = float(value)
    row.update(
        end=str(out["end"]),
        cost_of_transport=float(out["cost_of_transport"]),
        sync_error=float(out["sync_error"]),
        steps_completed=int(out["steps_completed"]),
        peak_utilization=float(out["peak_utilization"]),
        wall_time=time.perf_counter() - t0,
    )
    if row["end"] not in ("takeoff", "completed", "error") and not row["reason"]:
        row["reason"] = f"ended by {row['end']}"
    return row


def evaluate_chunk(specs) -> list[dict]:
    """The rows of several cases (one task on a cluster)."""
    return [evaluate_case(s) for s in specs]


def motor_values(row: dict, what: str) -> list[float]:
    """A row's per-motor values of ``what`` ("peak_torque", ...), in its motors' order (NaN when
    the case failed before its robot was built)."""
    motors = [m for m in str(row.get("motors") or "").split(",") if m]
    return [float(row[f"{what}_{m}"]) for m in motors] or [math.nan]
