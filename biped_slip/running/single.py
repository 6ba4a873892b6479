"""One step from a SLIP gait's touchdown (section IV, Fig. 3a): the paper's study, and the series robot.

The touchdown state is the IK posture with the minimum-kinetic-energy rates (or a given posture);
the stance is synchronized by the paper's law, or, for series springs, by its dynamic extension
(:mod:`biped_slip.control.series`); the flight has its motors off ("passive"), as in the paper.
The result is a :class:`~biped_slip.running.result.Result` with one step.
"""

from __future__ import annotations

import math
from dataclasses import asdict, replace

import numpy as np
import pinocchio as pin

from .. import defaults
from ..control.series import link_model, plan_motor_angles
from ..errors import ParameterError, UnreachableError
from ..robot.com_polar import com_polar
from ..robot.dynamics import least_kinetic_energy_rates
from ..robot.initial_state import InitialStateOptions, initial_state, solve_touchdown_posture
from ..robot.model import Biped
from ..sim.options import SimulationOptions
from ..template.coordinates import polar_to_cartesian
from ..template.gait import PeriodicGait, find_periodic_gait
from .controller import LAWS, Controller
from .inputs import gait_inputs, robot_inputs
from .options import RunOptions
from .plan import resolve_plan
from .result import Result
from .state import StepState
from .step import run_step


def simulate_step(
    biped: Biped,
    gait: PeriodicGait | None = None,
    q0=None,
    law=defaults.LAW,
    options: SimulationOptions = SimulationOptions(),
    initial: InitialStateOptions = InitialStateOptions(),
    with_flight: bool = True,
    motor_offset: float = defaults.MOTOR_OFFSET,
    allocation: str = defaults.ALLOCATION,
    friction: float = defaults.FRICTION,
    feedback_frequency: float | None = None,
) -> Result:
    """Simulate one step of ``biped`` synchronized with the SLIP gait ``gait``.

    Parameters
    ----------
    gait : the periodic SLIP gait (default: :func:`~biped_slip.template.gait.find_periodic_gait` at 10 m/s,
        0.33 rad).
    q0 : explicit touchdown posture (paper coordinates) instead of the IK; the SLIP then starts
        from the robot's own CoM state (paper's law only).
    law : "paper" (the pseudo-inverse law, eq. 21; its torques clipped to the motors' bounds),
        "qp" (that law as a QP within the bounds and the friction cone), "dynamic-extension"
        (series springs), or any :class:`~biped_slip.control.ControlLaw` on ``biped``'s stance
        model (run as it is). The motors' bounds are ``biped``'s (``build_biped(limits=...)``).
    options : integration and event options (default: the paper's ode45 settings).
    initial : the touchdown-state search's options.
    with_flight : also simulate the flight (motors off); False stops at the take-off.
    motor_offset : [rad] dynamic extension: the motors start this far off their target theta*(0).
    allocation : the null space of B': "min-norm" (the paper's) or "minimax".
    friction : the ground's friction coefficient the "qp" law keeps within (inf: none).
    feedback_frequency : [rad/s] the stance's PD toward the SLIP beside the robot (None: 0, the
        paper's law alone, except for "qp" where a motor limit or the friction can bind:
        :data:`~biped_slip.defaults.FEEDBACK_FREQUENCY`, so the CoM returns to the SLIP once the
        bounds release; where nothing can bind, "qp" is then the paper's law, bit for bit).

    Notes
    -----
    Where a limit or the friction can bind, the robot lags its SLIP, and its normal force vanishes
    millimetres from l0: the take-off is then accepted within
    :data:`~biped_slip.defaults.RUN_TAKEOFF_TOLERANCE` of l0 (as in a run; a tighter
    ``options.takeoff_tolerance`` is raised to it).

    Raises
    ------
    SynchronizationImpossible : the paper's law on the series variant (B' = 0).
    UnreachableError : no posture reaches the SLIP's CoM at touchdown.
    ParameterError : an unknown law, a law that does not fit the robot, a bad option.
    """
    if isinstance(law, str) and law not in LAWS:
        raise ParameterError(f"law = {law!r}: one of {', '.join(LAWS)}, or a ControlLaw")
    if motor_offset and law != "dynamic-extension":
        raise ParameterError("motor_offset applies to the dynamic-extension law (law='dynamic-extension')")
    if not math.isfinite(motor_offset):
        raise ParameterError(f"motor_offset = {motor_offset!r} rad: it must be finite")
    gait = gait or find_periodic_gait()
    slip = gait.params
    slip_td = np.array([slip.leg_length, *gait.section_state])
    bounded = biped.limited or math.isfinite(friction)
    if feedback_frequency is None:
        feedback_frequency = defaults.FEEDBACK_FREQUENCY if (law == "qp" and bounded) else 0.0
    if bounded and options.takeoff_tolerance < defaults.RUN_TAKEOFF_TOLERANCE:
        # a bounded robot lags its SLIP: its normal force vanishes mm from l0, as with a model error
        options = replace(options, takeoff_tolerance=defaults.RUN_TAKEOFF_TOLERANCE)
    run_options = RunOptions(
        feedback_frequency=feedback_frequency, allocation=allocation, friction=friction, simulation=options
    )
    extra, plan = {"allocation": allocation, "friction": friction if math.isfinite(friction) else None}, None
    if law == "dynamic-extension":
        q, qd, slip_td, plan = _series_touchdown(biped, gait, initial, motor_offset)
        extra["series_stiffness"] = [float(k) for k in biped.springs.k]
    else:
        explicit = q0 is not None
        q, qd = initial_state(biped, slip_td, slip, q0, initial)
        if explicit:  # the SLIP starts from the robot's own CoM state, so both start together
            p = com_polar(biped.model, biped.model.createData(), *biped.to_pinocchio(q, qd))
            slip_td = np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])
    flight = "passive" if with_flight else "none"
    run_plan, _ = resolve_plan(run_options, biped, gait)
    controller = Controller(biped, slip, gait.touchdown_angle, run_plan, law=law, flight=flight, motor_plan=plan)
    outcome = run_step(biped, controller, StepState(q, qd), slip_start=slip_td)
    arrays = {**outcome.samples, **outcome.slip_track}
    inputs = {
        "kind": "step",
        "robot": robot_inputs(biped),
        "gait": gait_inputs(gait),
        "law": controller.law_name,
        "q0": None if q0 is None else np.asarray(q0, float).tolist(),
        "motor_offset": motor_offset,
        "with_flight": with_flight,
        "allocation": allocation,
        "friction": friction,
        "feedback_frequency": feedback_frequency,
        "initial": asdict(initial),
        "options": asdict(options),
    }
    end = "completed" if outcome.summary.completed else outcome.summary.end
    return Result("step", biped.summary(), inputs, gait.to_dict(), [outcome.summary], 1, end, arrays, None, extra)


def link_touchdown_state(biped: Biped, gait: PeriodicGait, initial: InitialStateOptions = InitialStateOptions()):
    """(q_link, v_link) in the series robot's link model's coordinates: the IK posture and the
    least-kinetic-energy link rates with the SLIP's CoM velocity, without rotor inertia (what the
    series robot's links are; the motors sit beyond the springs)."""
    links, _ = link_model(biped)
    slip = gait.params
    x = np.array([slip.leg_length, *gait.section_state])
    posture = solve_touchdown_posture(biped, x[0], x[1], initial)
    q = biped.to_pinocchio(posture)[_link_rows(biped, links)]
    d = links.createData()
    M = pin.crba(links, d, q)
    J = pin.jacobianCenterOfMass(links, d, q)[:2]
    v, _ = least_kinetic_energy_rates(M, J, polar_to_cartesian(*x)[2:])
    if v is None:
        raise UnreachableError(f"no link rates give the SLIP's CoM velocity at the posture {posture} rad (singular)")
    return q, v


def _link_rows(biped: Biped, links) -> np.ndarray:
    """The series model's coordinates of its link model's joints (the same joints, same order)."""
    return np.array([biped.model.joints[biped.model.getJointId(links.names[j])].idx_q for j in range(1, links.njoints)])


def _series_touchdown(biped: Biped, gait: PeriodicGait, initial: InitialStateOptions, motor_offset: float):
    """The series robot's touchdown for the dynamic extension: the link state of the other variants,
    the motors on theta*(0), theta*'(0) (plus ``motor_offset``), so the springs carry, at touchdown,
    the pre-load tau_s*(0) that the paper's law asks of the no-spring robot's motors. Returns
    (q, qd, the SLIP's start state from the robot's CoM, the motor plan)."""
    links, _ = link_model(biped)  # raises the clear error for a robot without series springs
    if np.any(biped.springs.k <= 0):
        raise ParameterError(
            f"series stiffness {np.asarray(biped.springs.k).tolist()} N m/rad: every spring needs K > 0 "
            "(a slack spring leaves its link unactuated)"
        )
    q_link, v_link = link_touchdown_state(biped, gait, initial)
    plan = plan_motor_angles(biped, gait.params, q_link, v_link, duration=max(3.0 * gait.stance_time, 0.06))
    theta, theta_dot, _ = plan(0.0)
    rows = _link_rows(biped, links)
    q, v = np.zeros(biped.n), np.zeros(biped.n)
    q[rows], v[rows] = q_link, v_link
    q[biped.springs.motor_q] = theta + motor_offset
    v[biped.springs.motor_v] = theta_dot
    p = com_polar(biped.model, biped.model.createData(), q, v)
    q0, qd0 = biped.to_paper(q, v)
    return q0, qd0, np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot]), plan
