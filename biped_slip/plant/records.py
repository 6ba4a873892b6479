"""A sampled run's records: each step's :class:`~biped_slip.running.summary.StepSummary` and the
run's trajectory and SLIP track, from the rows the tick loop
(:class:`~biped_slip.plant.sampled.SampledRun`) gathered at the ticks."""

from __future__ import annotations

import math

import numpy as np

from ..running.result import SLIP_TRACK, TRAJECTORY
from ..running.summary import StepSummary, limit_quantities, normal_force_quantities, peaks, per_motor, work
from ..sim.events import Event
from ..template.coordinates import polar_arrays


def _phase_quantities(robot, arr: dict, st, fl) -> tuple:
    """(the per-phase peaks, works and limit times, total positive and negative work, saturated
    and over-speed time per motor) from the sampled rows."""
    q: dict = {}
    t, limits = arr["t"], robot.motor_limits
    for name, sel in (("stance", st), ("flight", fl)):
        if not np.any(sel):
            continue
        u, p, ts = arr["u"][sel], arr["power"][sel], t[sel]
        pk_u, pk_p = peaks(u, p)
        pos, neg = work(ts, p)
        q[f"peak_torque_{name}"], q[f"peak_power_{name}"] = pk_u, pk_p
        q[f"positive_work_{name}"], q[f"negative_work_{name}"] = pos, neg
        q.update(limit_quantities(limits, ts, u, arr["rotor_speed"][sel], name))
    zero = np.zeros(robot.n_motors)
    total_pos = np.sum([q.get(f"positive_work_{k}", zero) for k in ("stance", "flight")], axis=0)
    total_neg = np.sum([q.get(f"negative_work_{k}", zero) for k in ("stance", "flight")], axis=0)
    for k in ("positive_work_stance", "negative_work_stance", "positive_work_flight", "negative_work_flight"):
        q.pop(k, None)
    sat = np.sum([q.get(f"saturated_time_{k}", zero) for k in ("stance", "flight")], axis=0)
    over = np.sum([q.pop(f"over_speed_time_{k}", zero) for k in ("stance", "flight")], axis=0)
    return q, total_pos, total_neg, sat, over


def step_summary(run, step, completed: bool) -> StepSummary:
    """The :class:`~biped_slip.running.summary.StepSummary` of one sampled step."""
    rows, robot = step.rows, run.robot
    K = len(rows)
    if not K:
        return StepSummary(index=step.index, law=run.controller.law_name, completed=False, end=step.end)
    arr = {
        k: np.array([r[k] for r in rows])
        for k in ("t", "phase", "u", "power", "grf", "com", "stance_foot", "slip_state", "rotor_speed", "com_velocity")
    }
    st, fl = arr["phase"] == 0, arr["phase"] == 1
    t = arr["t"]
    rel = arr["com"][st] - step.foot_xy
    rho, gamma = polar_arrays(rel[:, 0], rel[:, 1], 0.0, 0.0, 0.0, 0.0)[:2]
    ref = arr["slip_state"][st]
    q, total_pos, total_neg, sat, over = _phase_quantities(robot, arr, st, fl)
    gears = np.array([m.gear_ratio for m in robot.motors])
    peak_u = np.max(np.abs(arr["u"]), axis=0)
    force_peak, pen_peak, impact_peak = step.peaks
    travel = np.linalg.norm(arr["stance_foot"][st] - arr["stance_foot"][st][0], axis=1) if np.any(st) else np.zeros(1)
    flight_rows = np.flatnonzero(fl)
    apex = apex_speed = None
    if flight_rows.size:
        c0, v0 = arr["com"][flight_rows[0]], arr["com_velocity"][flight_rows[0]]
        g = run.controller.slip.gravity
        rise = max(v0[1], 0.0) / g  # [s] to the apex; its height above the ground under it
        apex = float(c0[1] + max(v0[1], 0.0) ** 2 / (2 * g) - run.ground.height(float(c0[0] + v0[0] * rise)))
        apex_speed = float(v0[0])
    td = step.touchdown
    events = [Event("stance", step.t0, "stance")]
    if step.takeoff_time is not None:
        events.append(Event("takeoff", step.takeoff_time, "stance"))
    if td:
        events.append(Event("robot_touchdown", td["time"], "flight"))
    plan = step.plan
    grf = arr["grf"][st]
    return StepSummary(
        index=step.index,
        law=run.controller.law_name,
        completed=completed,
        end="touchdown" if completed else step.end,
        stance_end="takeoff" if step.takeoff_time is not None else step.end,
        stance_time=(step.takeoff_time or t[-1]) - step.t0,
        slip_stance_time=step.slip_takeoff_time if math.isfinite(step.slip_takeoff_time) else None,
        takeoff_time_difference=(
            abs(step.takeoff_time - step.t0 - step.slip_takeoff_time)
            if step.takeoff_time is not None and math.isfinite(step.slip_takeoff_time)
            else None
        ),
        sync_error_rho=float(np.max(np.abs(rho - ref[:, 0]))) if np.any(st) else math.nan,
        sync_error_gamma=float(np.max(np.abs(gamma - ref[:, 1]))) if np.any(st) else math.nan,
        q0=per_motor(step.q0[robot.link_coordinates]),
        qd0=per_motor(step.qd0[robot.link_coordinates]),
        peak_torque=per_motor(peak_u),
        peak_joint_torque=per_motor(peak_u * gears),
        peak_power=per_motor(np.max(np.abs(arr["power"]), axis=0)),
        positive_work=per_motor(total_pos),
        negative_work=per_motor(total_neg),
        saturated_time=per_motor(sat),
        over_speed_time=per_motor(over),
        **(normal_force_quantities(grf) if grf.size else {}),
        flight_end="robot_touchdown" if td else (None if not np.any(fl) else step.end),
        flight_time=(td["time"] - step.takeoff_time) if td and step.takeoff_time is not None else None,
        planned_flight_time=None if plan is None else plan.duration,
        apex_height=apex,
        apex_speed=apex_speed,
        touchdown_angle=float(step.alpha) if math.isfinite(step.alpha) else run.controller.touchdown_angle,
        ground_height=float(step.foot_xy[1]),
        pushes_felt=tuple(float(p) for p in step.pushes_felt),
        orientation_miss=None if plan is None else plan.orientation_miss,
        plan_bump=None if plan is None else float(np.max(np.abs(plan.shape.bump))),
        swing_fold=None if plan is None else plan.swing_fold,
        swing_shaped=None if plan is None else plan.swing_shaped,
        landing_foot_speed=td.get("foot_speed") if td else None,
        impulse=float(np.linalg.norm(td["impulse"])) if td and td.get("impulse") is not None else None,
        impulse_vector=tuple(td["impulse"].tolist()) if td and td.get("impulse") is not None else None,
        step_length=float(td["foot"][0] - step.foot_xy[0]) if td else None,
        landing_foot_height=float(td["foot"][1]) if td else None,
        foot_slip=float(np.max(travel)),
        penetration_peak=float(np.max(pen_peak))
        if pen_peak is not None
        else float(max(r["penetration"] for r in rows)),
        contact_force_peak=float(max(np.max(force_peak), np.max(impact_peak)))
        if force_peak is not None
        else float(np.max(grf[:, 1]))
        if grf.size
        else None,
        stance_force_peak=float(force_peak[step.foot - 1])
        if force_peak is not None
        else (float(np.max(grf[:, 1])) if grf.size else None),
        landing_impact_peak=float(impact_peak[step.foot - 1]) if impact_peak is not None else None,
        angular_momentum_about_com=step.angular_momentum[0],
        angular_momentum_change_in_stance=(
            step.angular_momentum[1] - step.angular_momentum[0] if len(step.angular_momentum) > 1 else None
        ),
        events=tuple(events),
        # the plant's count over this step (a step the run ended in has no end count: the plant's now)
        rhs_evaluations=int((step.rhs_evaluations[1:] or [run.plant.nfev])[0] - step.rhs_evaluations[0]),
        **{k: v for k, v in q.items() if k in StepSummary.__dataclass_fields__},
    )


def run_arrays(run) -> dict:
    """The trajectory and the SLIP's track, sampled at the ticks."""
    rows = [r for st in run.steps for r in st.rows]
    n, nu = run.robot.n, run.robot.n_motors
    shapes = {"q": (n,), "qd": (n,), "u": (nu,), "power": (nu,), "rotor_speed": (nu,)}
    out = {}
    for k in TRAJECTORY:
        values = [r[k] for r in rows]
        shape = shapes.get(k, (2,) if k not in ("t", "phase", "step") else ())
        out[k] = np.array(values, float).reshape((len(rows), *shape)) if values else np.zeros((0, *shape))
    out["phase"] = out["phase"].astype(np.int8)
    out["step"] = out["step"].astype(int)
    alpha, l0 = run.controller.touchdown_angle, run.controller.slip.leg_length
    leg = np.array([math.sin(alpha), -math.cos(alpha)]) * l0
    slip = np.array([r["slip"] for r in rows], float).reshape(len(rows), 4)
    phase = np.array([r["slip_phase"] for r in rows], np.int8)
    foot = np.array([st.foot_xy for st in run.steps for _ in st.rows], float).reshape(len(rows), 2)
    foot = np.where(phase[:, None] == 0, foot, slip[:, :2] + leg)
    track = {"slip_t": out["t"], "slip": slip, "slip_foot": foot, "slip_phase": phase}
    return {**out, **{k: track[k] for k in SLIP_TRACK}}
