"""How big a step the robot survives: ``biped-slip study robustness``.

For each robot, speed and knowledge of the ground (blind, or the planner reading it), a ladder of
step heights, down and up, in shares of the leg length l0: each rung a run over a single step of
the ground, ``steps_after`` steps past it, with the step's edge at each of ``edges`` (in stride
lengths from the first stance foot: under the second flight, at three places, because where the
edge falls in the stride decides how the foot meets it: blind at 7 m/s, a 4.8 cm step up 1.5 or
1.7 strides out is survived and one 1.9 strides out is not). A rung is survived when every
edge's run completes and its last 5 steps are back on the gait: the apex within 1 cm of the
gait's, the speed within 2 %. The largest survived step is the highest rung below the first
failed one; a speed whose flat run fails is reported as no gait, and its rungs are not run (under
the paper's motor at 10 m/s they took an hour to fail).
The anchors: ATRIAS's 15 cm blind height changes, MABEL's 18.5 cm blind step-down (about 20 % of
its leg), Wu & Geyer's deadbeat spring-mass model, 30 % of the leg length at 5 m/s.
"""

from __future__ import annotations

import math

from .. import defaults
from ..errors import ParameterError
from ..parallel import pool_map, process_pool
from ..running import run
from ..template.gait import find_periodic_gait, most_stable_touchdown_angle
from ..terrain.ground import Ground
from .random_ground import random_ground_study
from .robots import STUDY_ROBOTS, study_robot, torque_fields

#: The ladder of step heights, as shares of the leg length.
RUNGS = (0.0015, 0.003, 0.01, 0.03, 0.07, 0.1, 0.15, 0.2, 0.3)
#: Where the step's edge is, in stride lengths from the first stance foot (under the second flight).
EDGES = (1.5, 1.7, 1.9)
#: Back on the gait: the last steps' apex [m] and relative speed tolerances, over this many steps.
APEX_TOLERANCE, SPEED_TOLERANCE, LAST_STEPS = 0.01, 0.02, 5
#: The anchors the figure draws, as (label, share of the leg length).
ANCHORS = (
    ("ATRIAS, 15 cm blind (of ~0.9 m)", 0.15 / 0.9),
    ("MABEL, 18.5 cm blind step-down", 0.2),
    ("Wu & Geyer deadbeat SLIP, 5 m/s", 0.3),
)


def robustness_case(
    variant: str,
    speed: float,
    angle: float,
    height: float,
    known: bool,
    steps_after: int,
    edge_strides: float = 1.7,
    motor=None,
) -> dict:
    """One rung: the run over a step of ``height`` [m] (negative: down) at ``edge_strides`` stride
    lengths from the first stance foot, and what it reached; ``motor``: every motor's
    :class:`~biped_slip.robot.records.ActuatorLimits` (None: the description's, no limits)."""
    gait = find_periodic_gait(speed, angle)
    stride = gait.stride_length
    edge = edge_strides * stride
    ground = Ground((edge,), (height,)) if height else Ground()
    r = run(study_robot(variant, motor), gait, steps=steps_after + 3, ground=ground, ground_known=known)
    last = [s for s in r.steps if s.completed][-LAST_STEPS:]
    back = (
        r.end == "completed"
        and len(last) == LAST_STEPS
        and all(
            abs(s.apex_height - gait.apex_height) <= APEX_TOLERANCE
            and abs(s.apex_speed - gait.vx) <= SPEED_TOLERANCE * gait.vx
            for s in last
        )
    )
    return {
        "variant": variant,
        "speed": speed,
        "height": height,
        "edge_strides": edge_strides,
        "known": known,
        "end": r.end,
        "steps": len(r.steps),
        "survived": bool(back),
        "swing": r.inputs["options"]["swing"],
        "largest_impulse": max((s.impulse or 0.0) for s in r.steps),
        **torque_fields(r, motor),
    }


def _case(args) -> dict:
    return robustness_case(*args)


def robustness_study(
    speeds=(5.0, 7.0, 10.0, 12.0),
    variants=("parallel", "nospring"),
    rungs=RUNGS,
    steps_after: int = defaults.STEPS,
    workers: int | None = defaults.STUDY_WORKERS,
    edges=EDGES,
    motor=None,
    tick=None,
) -> dict:
    """The largest step down and up survived, blind and sighted, per robot and speed (the touchdown
    angle per speed by :func:`~biped_slip.template.gait.most_stable_touchdown_angle`; 0.33 rad at
    10 m/s, the paper's); every rung's row is kept (``cases``). ``motor``: every motor's
    :class:`~biped_slip.robot.records.ActuatorLimits` (None: no limits), recorded as ``motor``."""
    if not (isinstance(steps_after, int) and steps_after >= LAST_STEPS):
        raise ParameterError(f"steps_after = {steps_after!r}: an integer >= {LAST_STEPS}")
    unknown = [v for v in variants if v not in STUDY_ROBOTS]
    if unknown or not variants:
        raise ParameterError(f"variants {', '.join(map(repr, unknown)) or '(none)'}: from {', '.join(STUDY_ROBOTS)}")
    l0 = defaults.SLIP_LEG_LENGTH
    angles = {v: (defaults.TOUCHDOWN_ANGLE if v == defaults.SPEED else most_stable_touchdown_angle(v)) for v in speeds}
    flat = [
        (variant, float(v), angles[v], 0.0, False, steps_after, 1.7, motor)
        for variant in variants
        for v in speeds
        if angles[v]
    ]
    with process_pool(workers) as pool:
        flat_rows = pool_map(pool, _case, flat, tick=tick)
        gaits = [(r["variant"], r["speed"]) for r in flat_rows if r["survived"]]  # the rest: no gait, no rungs to run
        rows = pool_map(
            pool,
            _case,
            [
                (variant, float(v), angles[v], sign * share * l0, known, steps_after, float(e), motor)
                for variant, v in gaits
                for known in (False, True)
                for sign in (-1.0, 1.0)
                for share in rungs
                for e in edges
            ],
            tick=tick,
        )
    out = {"speeds": list(speeds), "touchdown_angles": angles, "leg_length": l0, "rungs": list(rungs)}
    out["variants"] = list(variants)
    out["apex_clearance"] = {v: apex_clearance(v, angles[v]) for v in speeds if angles[v]}
    out["steps_after"], out["edge_strides"] = steps_after, list(edges)
    out["motor"] = None if motor is None else motor.to_dict()
    out["flat"] = [{"variant": r["variant"], "speed": r["speed"], "survived": r["survived"]} for r in flat_rows]
    out["anchors"] = [{"label": a, "share": s} for a, s in ANCHORS]
    out["largest"] = largest_survived(rows, l0, out["flat"])
    out["cases"] = rows
    return out


def apex_clearance(speed: float, angle: float) -> float:
    """[m] the gait's apex height above its touchdown height (the CoM's at touchdown, l0 cos
    alpha): how far a blind fixed-length leg may step up (the template's own limit)."""
    gait = find_periodic_gait(speed, angle)
    return float(gait.apex_height - gait.params.leg_length * math.cos(angle))


def largest_survived(rows, leg_length: float, flat=()) -> list:
    """Per (robot, speed, blind or sighted, down or up): the highest rung [m] and share of the leg
    length below the first failure (0: the first rung failed; None: the flat run fails, no gait),
    a rung survived where it was at every edge position."""
    groups: dict = {}
    for r in rows:
        key = (r["variant"], r["speed"], r["known"], "down" if r["height"] < 0 else "up")
        groups.setdefault(key, {}).setdefault(abs(r["height"]), []).append(r["survived"])
    no_gait = {(f["variant"], f["speed"]) for f in flat if not f["survived"]}
    for variant, speed in no_gait:  # their rungs are not run
        for key in [(variant, speed, known, d) for known in (False, True) for d in ("down", "up")]:
            groups.setdefault(key, {})
    out = []
    for (variant, speed, known, direction), by_height in sorted(groups.items()):
        best = None if (variant, speed) in no_gait else 0.0
        for height in sorted(by_height) if best is not None else ():
            if not all(by_height[height]):
                break
            best = height
        out.append(
            {
                "variant": variant,
                "speed": speed,
                "ground": "known" if known else "blind",
                "direction": direction,
                "largest": best,
                "share_of_leg": None if best is None else best / leg_length,
            }
        )
    return out


def describe(d: dict) -> str:
    """One line: the largest steps survived at each speed."""
    parts = []
    for r in d["largest"]:
        head = f"{r['variant']} {r['speed']:g} m/s {r['ground']} {r['direction']}"
        if r["largest"] is None:
            parts.append(f"{head}: no gait (the flat run fails)")
        else:
            parts.append(f"{head}: {100 * r['largest']:.1f} cm ({100 * r['share_of_leg']:.1f} % of l0)")
    return "; ".join(parts) if parts else "no cases"


def terrain_study(name: str, small: bool, workers, motor, speeds, tick=None, variants=None) -> dict:
    """``biped-slip study robustness`` or ``random-ground`` (``name``): ``small`` shrinks it (the
    robustness study to one rung, 1.5 mm, at one edge position, 5 steps past it; the random-ground
    study to one amplitude, 5 mm, one seed, the parallel robot, 5 steps); ``motor`` every run's
    (None: no limits); ``speeds`` the robustness study's (None: its own); ``variants`` the robots
    (None: the study's own; the small random-ground study's: the parallel robot)."""
    robots = {} if variants is None else {"variants": tuple(variants)}
    if name == "random-ground":
        small_args = {"amplitudes": (0.005,), "seeds": (0,), "variants": ("parallel",), "steps": 5} if small else {}
        return random_ground_study(**{**small_args, **robots}, workers=workers, motor=motor, tick=tick)
    chosen = {"speeds": speeds, **robots} if speeds else robots
    if small:
        return robustness_study(
            **{"speeds": (10.0,), **chosen},
            rungs=RUNGS[:1],
            steps_after=5,
            workers=workers,
            edges=(1.7,),
            motor=motor,
            tick=tick,
        )
    return robustness_study(**chosen, workers=workers, motor=motor, tick=tick)


def check_speeds(speeds, study: str = "robustness") -> tuple:
    """``speeds`` [m/s] as a tuple of finite positive floats (``study``: whose, for the message)."""
    out = tuple(float(v) for v in speeds)
    if not out or not all(math.isfinite(v) and v > 0 for v in out):
        raise ParameterError(
            f"--speeds {', '.join(f'{v:g}' for v in out)}: the {study} study's speeds [m/s] must be finite and > 0"
        )
    return out
