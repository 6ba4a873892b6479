"""One step of the robot beside the SLIP: stance, flight, touchdown. The one step engine.

The paper's single step (:func:`~biped_slip.running.single.simulate_step`), the series robot's dynamic
extension and every step of a run (:func:`~biped_slip.running.runs.run`) go through
:func:`run_step`; what differs is the :class:`~biped_slip.running.controller.Controller` (its laws
and its flight) and the state the step starts from.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..robot.model import Biped
from ..sim.touchdown import Touchdown, touch_down
from ..terrain.ground import FLAT, Ground
from ..terrain.pushes import pushed_velocity
from .controller import Controller
from .flight import FlightOutcome, simulate_flight
from .series.flight import flight_class
from .stance import StanceOutcome, simulate_stance
from .state import StepState
from .summary import StepSummary, per_motor

#: The arrays of a trajectory piece, in the order of the trajectory format.
SAMPLE_KEYS = (
    "t",
    "phase",
    "step",
    "q",
    "qd",
    "u",
    "power",
    "grf",
    "com",
    "com_velocity",
    "stance_foot",
    "slip_com",
    "rotor_speed",
)
SLIP_KEYS = ("slip_t", "slip", "slip_foot", "slip_phase")


@dataclass
class StepOutcome:
    """One simulated step: its summary, its samples and the SLIP's track (world frame), the
    touchdown that ended it and the state the next step starts from (None when it failed)."""

    summary: StepSummary
    samples: dict
    slip_track: dict
    touchdown: Touchdown | None
    next_state: StepState | None
    stance: StanceOutcome
    flight: FlightOutcome | None


def run_step(
    robot: Biped, controller: Controller, state: StepState, slip_start=None, ground: Ground = FLAT, pushes=()
) -> StepOutcome:
    """Simulate one step of ``robot`` from the touchdown ``state`` under ``controller``.

    slip_start : [l, alpha, l_dot, alpha_dot] of the SLIP beside the robot (default: the
        controller's estimate of the CoM state).
    ground : the world's ground (:class:`~biped_slip.terrain.ground.Ground`; the controller does not
        see it).

    Raises
    ------
    SynchronizationImpossible : the paper's law at the series robot's touchdown state.
    """
    pushes = [p for p in pushes if p.time >= state.time]
    stop = pushes[0].time - state.time if pushes else None
    stance = simulate_stance(robot, controller, state, slip_start, ground, stop)
    flight = None
    if stance.solution.end == "push":
        return _pushed_in_stance(robot, controller, state, stance, pushes[0])
    if stance.took_off and controller.flight != "none":
        flight = simulate_flight(robot, controller, stance, state, ground, pushes, flight_class(controller))
    touchdown = None
    if flight is not None and flight.landed:
        touchdown = touch_down(robot, *flight.final_state, controller.plan.impact_speed_tolerance)
    summary = _summary(robot, controller, state, stance, flight, touchdown)
    samples = _concatenate(stance.samples, flight.samples if flight is not None else {}, SAMPLE_KEYS)
    slip_track = _concatenate(stance.slip_track, flight.slip_track if flight is not None else {}, SLIP_KEYS)
    next_state = None
    if touchdown is not None:
        next_state = StepState(
            touchdown.q,
            touchdown.qd,
            float(touchdown.foot[0]),
            float(touchdown.foot[1]),
            float(samples["t"][-1]),
            state.index + 1,
        )
    return StepOutcome(summary, samples, slip_track, touchdown, next_state, stance, flight)


def _pushed_in_stance(robot: Biped, controller: Controller, state: StepState, stance, push) -> StepOutcome:
    """A stance that a push ended: its record ends there, and the next step starts from the pushed
    state on the same stance foot (its SLIP from the measured CoM state: the controller measures
    its state, it does not know the push)."""
    n = robot.n
    y = stance.solution.y[:, -1]
    v = pushed_velocity(robot.model, y[:n], y[n : 2 * n], robot.frame_id("hip_mass"), push.impulse)
    q_p, qd_p = robot.to_paper(y[:n], v)
    t = float(stance.solution.t[-1])
    summary = _summary(robot, controller, state, stance, None, None)
    summary = replace(summary, end="push", pushes_felt=(push.impulse,))
    next_state = StepState(q_p, qd_p, state.foot_x, state.foot_y, state.time + t, state.index + 1)
    samples = {k: stance.samples[k] for k in SAMPLE_KEYS}
    return StepOutcome(summary, samples, stance.slip_track, None, next_state, stance, None)


def _concatenate(a: dict, b: dict, keys) -> dict:
    return {k: np.concatenate([a[k], b[k]]) if b and k in b else a[k] for k in keys}


def _torso_quantities(robot, stance, flight) -> dict:
    """The torso pitch's range over the step and its largest error in stance [rad]."""
    row = robot.T.T @ robot.torso_row  # theta_T on the paper coordinates
    pitch = stance.samples["q"] @ row
    task = getattr(stance.law, "torso", None)
    reference = task.task.pitch if task is not None else 0.0
    step = np.concatenate([pitch, flight.samples["q"] @ row]) if flight is not None and flight.samples else pitch
    return {
        "torso_pitch_range": (float(np.min(step)), float(np.max(step))),
        "torso_pitch_peak_error": float(np.max(np.abs(pitch - reference))),
    }


def _summary(robot, controller, state, stance, flight, touchdown) -> StepSummary:
    q = dict(stance.quantities)
    f = dict(flight.quantities) if flight is not None else {}
    events = list(stance.solution.events)
    nfev = stance.solution.nfev
    if flight is not None:
        for piece in flight.pieces:
            events += piece.events
            nfev += piece.nfev
    events.sort(key=lambda e: e.time)
    # a step's totals: the stance's and the flight's phases, each integrated on its own samples
    for what in ("positive_work", "negative_work"):
        total = np.asarray(q.pop(f"{what}_stance"))
        if f.get(f"{what}_flight") is not None:
            total = total + np.asarray(f.pop(f"{what}_flight"))
        q[what] = per_motor(total)
    flight_deflection = f.pop("spring_deflection_peak_flight", None)
    if flight_deflection is not None and q.get("spring_deflection_peak"):
        q["spring_deflection_peak_flight"] = per_motor(flight_deflection)
    joint = np.asarray(q.pop("peak_joint_torque_stance"))
    if f.get("peak_joint_torque_flight") is not None:
        joint = np.maximum(joint, f.pop("peak_joint_torque_flight"))
    q["peak_joint_torque"] = per_motor(joint)
    q["peak_torque"], q["peak_power"] = q["peak_torque_stance"], q["peak_power_stance"]
    if f.get("peak_torque_flight") is not None:
        q["peak_torque"] = per_motor(np.maximum(q["peak_torque"], f["peak_torque_flight"]))
        q["peak_power"] = per_motor(np.maximum(q["peak_power"], f["peak_power_flight"]))
    q["saturated_time"] = q["saturated_time_stance"]
    q["over_speed_time"] = q.pop("over_speed_time_stance")
    if f.get("saturated_time_flight") is not None:
        q["saturated_time"] = per_motor(np.add(q["saturated_time"], f["saturated_time_flight"]))
        q["over_speed_time"] = per_motor(np.add(q["over_speed_time"], f.pop("over_speed_time_flight")))
    q["ground_height"] = state.foot_y
    if robot.has_torso:
        q.update(_torso_quantities(robot, stance, flight))
    if f.get("touchdown_angle") is None:  # a passive flight, or none: the gait's (the header's) angle
        f["touchdown_angle"] = controller.touchdown_angle
    slip_to = q["slip_stance_time"]
    slip_td = next((e.time for e in events if e.name == "slip_touchdown"), None)
    q["slip_flight_time"] = (slip_td - slip_to) if (slip_td is not None and slip_to is not None) else None
    if touchdown is not None:
        q.update(
            {
                "landing_foot_speed": touchdown.landing_foot_speed,
                "impulse": float(np.linalg.norm(touchdown.impulse)),
                "impulse_vector": tuple(touchdown.impulse.tolist()),
                "kinetic_energy_lost": touchdown.kinetic_energy_lost,
                "spring_energy_change": touchdown.spring_energy_change,
                "step_length": float(touchdown.foot[0] - state.foot_x),
                "landing_foot_height": float(touchdown.foot[1]),
            }
        )
    if stance.solution.end != "takeoff":
        end, completed = stance.solution.end, False
    elif controller.flight == "none":
        end, completed = "takeoff", True
    else:
        end = "touchdown" if touchdown is not None else flight.end
        completed = touchdown is not None
    return StepSummary(
        index=state.index,
        completed=completed,
        end=end,
        events=tuple(events),
        rhs_evaluations=int(nfev),
        **q,
        **f,
    )
