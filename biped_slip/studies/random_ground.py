"""How rough a ground the robot runs over: ``biped-slip study random-ground``.

For each robot, a ladder of amplitudes H and a set of seeds: a run of ``steps`` steps over the
random ground of ``--ground-random H --seed S`` (a new height, uniform in [-H, H], every stride
length from 1.5 strides on; neighbouring cells differ by up to 2 H), blind, at the issue's gait
(10 m/s, 0.33 rad). A run survives when it completes its steps. The largest amplitude survived
is the highest rung below the first one where any seed's run fails ("for any seed"); each row
keeps how many steps its run completed, how it ended and its largest impact, so the figure shows
how far short a failing amplitude falls.
"""

from __future__ import annotations

import math

from .. import defaults
from ..errors import ParameterError
from ..parallel import pool_map, process_pool
from ..running import run
from ..template.gait import find_periodic_gait
from ..terrain.ground import random_ground
from .robots import STUDY_ROBOTS, study_robot, torque_fields

#: [m] the amplitudes H of the study's ladder.
AMPLITUDES = (0.001, 0.0025, 0.005, 0.01, 0.02, 0.05)
#: The seeds of each amplitude's grounds.
SEEDS = (0, 1, 2, 3, 4, 5)
#: The steps each run asks for (the issue's must-show).
STEPS = 100


def random_ground_run(variant: str, amplitude: float, seed: int, steps: int, speed: float, angle: float, motor=None):
    """The run of ``variant`` over the random ground of ``amplitude`` [m] and ``seed``, ``steps``
    steps at the gait of ``speed`` [m/s] and ``angle`` [rad], blind (the ground as
    ``biped-slip run --ground-random`` builds it); ``motor``: every motor's
    :class:`~biped_slip.robot.records.ActuatorLimits` (None: no limits). Returns the
    :class:`~biped_slip.running.result.Result`."""
    gait = find_periodic_gait(speed, angle)
    stride = gait.stride_length
    ground = random_ground(amplitude, seed, stride, stride * (steps + 2), start=1.5 * stride)
    return run(study_robot(variant, motor), gait, steps=steps, ground=ground)


def random_ground_case(
    variant: str, amplitude: float, seed: int, steps: int, speed: float, angle: float, motor=None
) -> dict:
    """One row of the study: what the run of :func:`random_ground_run` reached."""
    r = random_ground_run(variant, amplitude, seed, steps, speed, angle, motor)
    done = [s for s in r.steps if s.completed]
    return {
        "variant": variant,
        "amplitude": amplitude,
        "seed": seed,
        "end": r.end,
        "steps_completed": r.steps_completed,
        "survived": r.end == "completed",
        "swing": r.inputs["options"]["swing"],
        "largest_impulse": max((s.impulse or 0.0) for s in r.steps),
        "largest_kinetic_energy_lost": max((s.kinetic_energy_lost or 0.0) for s in r.steps),
        "last_apex_height": done[-1].apex_height if done else None,
        **torque_fields(r, motor),
    }


def _case(args) -> dict:
    return random_ground_case(*args)


def random_ground_study(
    amplitudes=AMPLITUDES,
    seeds=SEEDS,
    variants=("parallel", "nospring"),
    steps: int = STEPS,
    speed: float = defaults.SPEED,
    angle: float = defaults.TOUCHDOWN_ANGLE,
    workers: int | None = defaults.STUDY_WORKERS,
    motor=None,
    tick=None,
) -> dict:
    """Every (robot, amplitude, seed) run's row (``cases``) and, per robot, the largest amplitude
    every seed survives (``largest``: 0 where the first rung fails). ``motor`` as in
    :func:`random_ground_run`, recorded as ``motor``."""
    amplitudes = check_amplitudes(amplitudes)
    seeds = tuple(seeds)
    if not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ParameterError(f"seeds = {seeds!r}: one or more integers >= 0")
    if not (isinstance(steps, int) and steps >= 1):
        raise ParameterError(f"steps = {steps!r}: an integer >= 1")
    unknown = [v for v in variants if v not in STUDY_ROBOTS]
    if unknown or not variants:
        raise ParameterError(f"variants {', '.join(map(repr, unknown)) or '(none)'}: from {', '.join(STUDY_ROBOTS)}")
    cases = [(v, a, s, steps, float(speed), float(angle), motor) for v in variants for a in amplitudes for s in seeds]
    with process_pool(workers) as pool:
        rows = pool_map(pool, _case, cases, tick=tick)
    return {
        "speed": float(speed),
        "touchdown_angle": float(angle),
        "amplitudes": list(amplitudes),
        "seeds": list(seeds),
        "steps": steps,
        "motor": None if motor is None else motor.to_dict(),
        "largest": largest_amplitude(rows),
        "cases": rows,
    }


def largest_amplitude(rows) -> list:
    """Per robot: the highest amplitude [m] below the first one at which any seed's run fails (0:
    the lowest fails), and per amplitude how many seeds survive and the fewest steps completed."""
    by_variant: dict = {}
    for r in rows:
        by_variant.setdefault(r["variant"], {}).setdefault(r["amplitude"], []).append(r)
    out = []
    for variant, by_amplitude in by_variant.items():
        best = 0.0
        for a in sorted(by_amplitude):
            if not all(r["survived"] for r in by_amplitude[a]):
                break
            best = a
        ladder = [
            {
                "amplitude": a,
                "survived": sum(r["survived"] for r in by_amplitude[a]),
                "seeds": len(by_amplitude[a]),
                "fewest_steps": min(r["steps_completed"] for r in by_amplitude[a]),
            }
            for a in sorted(by_amplitude)
        ]
        out.append({"variant": variant, "largest": best, "ladder": ladder})
    return out


def describe(d: dict) -> str:
    """One line: per robot the largest amplitude every seed survives, and the seeds surviving each."""
    parts = []
    for r in d["largest"]:
        rungs = ", ".join(f"{100 * x['amplitude']:g} cm {x['survived']}/{x['seeds']}" for x in r["ladder"])
        parts.append(f"{r['variant']}: every seed to +-{100 * r['largest']:g} cm ({rungs})")
    return "; ".join(parts) if parts else "no cases"


def check_amplitudes(amplitudes) -> tuple:
    """``amplitudes`` [m] as a tuple of finite floats in (0, 0.3]."""
    out = tuple(float(a) for a in amplitudes)
    if not out or not all(math.isfinite(a) and 0 < a <= 0.3 for a in out):
        raise ParameterError(f"random-ground amplitudes {amplitudes!r} m: finite, in (0, 0.3]")
    return out
