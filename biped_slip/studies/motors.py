"""The motor studies: the paper's claims about gear ratio and speed, each a function that returns a
JSON-ready dict.

* :func:`gear_ratio_study` - "lowering the gear ratio reduces the rotor inertia's effect but it
  reduces the output torque as well": peak motor torque and power against Kg, per variant;
* :func:`speed_study` - "impossible ... to run with human running high speeds using available
  electric motors": what running needs against speed, and how far a motor
  (:class:`~biped_slip.robot.records.ActuatorLimits`, default :func:`paper_motor`) runs it.

Every study runs its cases through :mod:`biped_slip.sweeps` (one row per case, failures as rows).
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from .. import defaults
from ..parallel import pool_map, process_pool
from ..robot.records import ActuatorLimits
from ..sweeps.cases import LIMIT_FIELDS, CaseSpec
from ..sweeps.evaluate import evaluate_case, motor_values
from ..template.gait import most_stable_touchdown_angle


def _peaks(row: dict):
    """(largest peak torque [N m], largest peak power [W], total positive work [J]) of a row."""
    return (
        max(motor_values(row, "peak_torque")),
        max(motor_values(row, "peak_power")),
        sum(motor_values(row, "positive_work")),
    )


def _run(specs, workers: int | None, chunksize: int = 4, tick=None):
    """Rows of ``specs`` in their order (local processes when there are many); ``tick()`` after each."""
    if workers in (None, 1) or len(specs) < 8:
        pool_context = contextlib.nullcontext(None)
    else:
        pool_context = process_pool(workers)
    with pool_context as pool:
        return pool_map(pool, evaluate_case, specs, chunksize, tick=tick)


# ---------------------------------------------------------------------------- the motor
def paper_motor() -> ActuatorLimits:
    """The studies' motor: a DC motor whose torque-speed line peaks at the paper's 50 kW, stall
    torque :data:`~biped_slip.defaults.MOTOR_STALL_TORQUE` (assumed; the paper gives none) and
    no-load speed 4 P / stall torque (:data:`~biped_slip.defaults.MOTOR_NO_LOAD_SPEED`)."""
    return ActuatorLimits(stall_torque=defaults.MOTOR_STALL_TORQUE, no_load_speed=defaults.MOTOR_NO_LOAD_SPEED)


def _limit_fields(motor: ActuatorLimits | None) -> dict:
    """The CaseSpec fields of a motor (every motor the same)."""
    if motor is None:
        return {}
    return {case: getattr(motor, lim) for case, lim in LIMIT_FIELDS.items()}


def _motor_dict(motor: ActuatorLimits) -> dict:
    return {**motor.to_dict(), "largest_power": _line_power(motor)}


def _line_power(motor: ActuatorLimits) -> float | None:
    """[W] the largest u omega the motor gives (its power bound, or its line's peak, stall x w0 / 4)."""
    line = motor.stall_torque * motor.no_load_speed / 4 if math.isfinite(motor.no_load_speed) else math.inf
    p = min(motor.peak_power, line)
    return p if math.isfinite(p) else None


# ---------------------------------------------------------------------------- gear ratio
def gear_ratio_study(
    ratios=None,
    variants=("parallel", "nospring", "series"),
    speed: float = defaults.SPEED,
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE,
    rotor_inertia: float = defaults.ROTOR_INERTIA,
    workers: int | None = 2,
    motor: ActuatorLimits | None = None,
    tick=None,
) -> dict:
    """Peak motor torque [N m] and power [W] against the gear ratio, per variant (the series robot
    with the dynamic extension, 3000 N m/rad); the torque-optimal ratio per variant.

    With a ``motor``: how much of the motor the synchronized stance needs at each ratio
    (``peak_utilization``, the torques against the motor's bounds at their rotor speeds; the robot
    runs unbounded so values above 1 say by how much it would not fit) and the ratios where it
    fits (``feasible_gear_ratios``, their range ``feasible_range``): a high Kg spins the rotor
    into the no-load speed, a low one asks more torque than the stall torque."""
    ratios = np.geomspace(5, 200, 24) if ratios is None else np.asarray(ratios, float)
    out = {
        "speed": speed,
        "touchdown_angle": touchdown_angle,
        "rotor_inertia": rotor_inertia,
        "gear_ratios": ratios.tolist(),
        "motor": None if motor is None else _motor_dict(motor),
        "variants": {},
    }
    for variant in variants:
        extra = dict(controller="dynamic-extension", series_stiffness=3000.0) if variant == "series" else {}
        specs = [
            CaseSpec(
                variant=variant,
                gear_ratio=float(k),
                speed=speed,
                touchdown_angle=touchdown_angle,
                rotor_inertia=rotor_inertia,
                enforce_limits=False,
                **_limit_fields(motor),
                **extra,
            )
            for k in ratios
        ]
        rows = _run(specs, workers, tick=tick)
        torque = [_peaks(r)[0] for r in rows]
        power = [_peaks(r)[1] for r in rows]
        finite = np.isfinite(torque)
        best = int(np.nanargmin(np.where(finite, torque, np.nan))) if finite.any() else None
        entry = {
            "peak_torque": torque,
            "peak_power": power,
            "peak_rotor_speed": [max(motor_values(r, "peak_rotor_speed")) for r in rows],
            "end": [r["end"] for r in rows],
            "optimal_gear_ratio": None if best is None else float(ratios[best]),
            "optimal_peak_torque": None if best is None else float(torque[best]),
            "peak_power_at_optimum": None if best is None else float(power[best]),
        }
        if motor is not None:
            share = [r["peak_utilization"] if r["end"] in ("takeoff", "completed") else math.nan for r in rows]
            fits = [float(k) for k, u in zip(ratios, share) if u <= 1.0]
            entry.update(
                peak_utilization=share,
                feasible_gear_ratios=fits,
                feasible_range=[min(fits), max(fits)] if fits else None,
                feasible_range_interpolated=_crossings(ratios, share) if fits else None,
            )
        out["variants"][variant] = entry
    return out


def _crossings(ratios, share) -> list:
    """[lowest, highest] Kg where the share of the motor crosses 1, interpolated linearly in
    log(Kg) between the grid's ratios on either side (a grid end where it does not cross)."""
    k, u = np.log(np.asarray(ratios, float)), np.asarray(share, float)
    inside = np.flatnonzero(u <= 1.0)
    lo_i, hi_i = int(inside[0]), int(inside[-1])

    def cross(i, j):
        if not (0 <= j < u.size and math.isfinite(u[j])):
            return float(np.exp(k[i]))
        return float(np.exp(k[i] + (1.0 - u[i]) * (k[j] - k[i]) / (u[j] - u[i])))

    return [cross(lo_i, lo_i - 1), cross(hi_i, hi_i + 1)]


def speed_study(
    speeds=None,
    gear_ratios: dict | None = None,
    motor: ActuatorLimits | None = None,
    variants=("parallel", "nospring"),
    steps: int = defaults.STEPS,
    workers: int | None = 2,
    tick=None,
) -> dict:
    """Can it run with these motors? Against speed (3 to 12 m/s; the touchdown angle per speed by
    :func:`most_stable_touchdown_angle`), at the gear ratios ``gear_ratios`` {variant: Kg}
    (default: the description's, ATRIAS's 50; the stance's torque-optimal ratio of
    :func:`gear_ratio_study` is no running gait's: at Kg 25 the parallel robot's periodic-gait
    search lands on a gait that falls), every motor ``motor`` (default :func:`paper_motor`):

    * what running needs: the peak torque and power of an unbounded run (2 steps of the periodic
      gait), and how much of the motor that is (``peak_utilization``; above 1: more than it gives);
    * what the motor does: ``steps`` steps with the motors' bounds (the paper's law clipped to
      them, the flights reshaped to fit; ``steps_completed``, ``end``, the time at a bound);
    * ``fastest_feasible_speed``: the fastest speed at which all ``steps`` complete with the
      motor's bounds; ``fastest_unsaturated_speed``: the fastest whose unbounded run fits the motor.
    """
    motor = motor or paper_motor()
    speeds = np.linspace(3, 12, 10) if speeds is None else np.asarray(speeds, float)
    if gear_ratios is None:
        gear_ratios = dict.fromkeys(variants, defaults.GEAR_RATIO)
    angles = [most_stable_touchdown_angle(v) for v in speeds]
    out = {
        "speeds": speeds.tolist(),
        "touchdown_angles": angles,
        "motor": _motor_dict(motor),
        "gear_ratios": gear_ratios,
        "steps": int(steps),
        "variants": {},
    }
    where = [i for i, a in enumerate(angles) if a is not None]

    def spec(variant, i, **kw):
        return CaseSpec(
            variant=variant,
            speed=float(speeds[i]),
            touchdown_angle=angles[i],
            gear_ratio=float(gear_ratios[variant]),
            controller="run",
            **_limit_fields(motor),
            **kw,
        )

    # every case in one batch, so the workers share them all
    specs = [spec(v, i, steps=2, enforce_limits=False) for v in variants for i in where]
    specs += [spec(v, i, steps=int(steps)) for v in variants for i in where]
    # runs differ in cost: one at a time, the bounded and fast ones first, balances the workers
    order = sorted(range(len(specs)), key=lambda i: (specs[i].enforce_limits, specs[i].speed), reverse=True)
    ordered = _run([specs[i] for i in order], workers, chunksize=1, tick=tick)
    rows: list = [None] * len(specs)
    for i, row in zip(order, ordered):
        rows[i] = row
    k = len(variants) * len(where)
    for j, variant in enumerate(variants):
        needs = rows[j * len(where) : (j + 1) * len(where)]
        runs = rows[k + j * len(where) : k + (j + 1) * len(where)]
        entry: dict = {key: [None] * speeds.size for key in _SPEED_KEYS}
        for i, need, r in zip(where, needs, runs):
            t, p, _ = _peaks(need)
            ok = need["end"] == "completed"
            entry["peak_torque"][i] = t if ok and math.isfinite(t) else None
            entry["peak_power"][i] = p if ok and math.isfinite(p) else None
            entry["peak_utilization"][i] = need["peak_utilization"] if ok else None
            entry["steps_completed"][i] = int(r["steps_completed"])
            entry["end"][i] = r["end"]
            entry["saturated_time"][i] = max(motor_values(r, "saturated_time"))
            entry["peak_torque_bounded"][i] = _peaks(r)[0] if r["steps_completed"] else None
            entry["peak_utilization_bounded"][i] = r["peak_utilization"] if r["steps_completed"] else None
        fits = [v for v, n in zip(speeds, entry["steps_completed"]) if n == steps]
        unsat = [v for v, u in zip(speeds, entry["peak_utilization"]) if u is not None and u <= 1.0]
        entry["fastest_feasible_speed"] = float(max(fits)) if fits else None
        entry["fastest_unsaturated_speed"] = float(max(unsat)) if unsat else None
        out["variants"][variant] = entry
    return out


#: The per-speed lists of a speed study's variant.
_SPEED_KEYS = (
    "peak_torque",
    "peak_power",
    "peak_utilization",
    "steps_completed",
    "end",
    "saturated_time",
    "peak_torque_bounded",
    "peak_utilization_bounded",
)
