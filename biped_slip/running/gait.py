"""The robot's periodic running gait on a SLIP gait, and the robot's step-to-step map.

The touchdown posture puts the CoM at (l0, alpha_td), nearest an SRDF posture; the rates are the
least kinetic energy with the SLIP's CoM velocity and H_G; H_G is the root of the orientation miss
of the pure quintic flight plan, so one step maps the state to itself with no bump.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from ..control.laws import biped_law
from ..control.orientation import flight_orientation
from ..defaults import ROBOT_GAIT_TOLERANCE
from ..errors import SlipFallError
from ..robot.initial_state import InitialStateOptions, solve_touchdown_posture, touchdown_velocity
from ..robot.model import Biped
from ..robot.variations import without_limits
from ..sim.stance import simulate_robot_stance
from ..template.coordinates import polar_to_cartesian
from ..template.gait import PeriodicGait, central_jacobian, find_periodic_gait
from .controller import Controller
from .options import RunOptions
from .plan import RunPlan, resolve_plan
from .planning import PlanSettings, flight_shape, plan_flight
from .series.parts import SeriesParts, motor_state
from .state import StepState
from .step import StepOutcome, run_step


def _touchdown(gait: PeriodicGait):
    """The SLIP's touchdown: [l0, alpha, l_dot, alpha_dot] and the CoM velocity [m/s]."""
    x = np.array([gait.params.leg_length, *gait.section_state])
    return x, polar_to_cartesian(*x)[2:]


def gait_plan(
    biped: Biped, gait: PeriodicGait, options: RunOptions, tolerance: float | None = None, series: bool = False
):
    """(the flat world's plan of ``options`` on the continuous engine, its stored swing shape); with
    ``tolerance``, the periodic gait's: the pure shape plan (no foot guidance, whose path is the
    same) integrated at rtol = atol = ``tolerance``; ``series``: ``biped`` is a series robot's link side."""
    plan, shape = resolve_plan(options, biped, gait, engine="continuous", rough=False, series=series)
    if tolerance is not None:
        simulation = replace(plan.simulation, rtol=tolerance, atol=tolerance)
        plan = replace(plan, guide_foot="never", simulation=simulation)
    return plan, shape


def running_controller(
    biped: Biped, gait: PeriodicGait, target_posture, plan: RunPlan, shape=None, series: SeriesParts | None = None
) -> Controller:
    """The exact-model running controller on ``gait`` under ``plan``, planning its flights toward
    ``target_posture`` (flying the stored swing shape ``shape``, where the plan has one); a series
    robot's (``series``, its parts: ``biped`` is then ``series.links``, and ``target_posture`` the
    link side's)."""
    law = "dynamic-extension" if series is not None else "paper"
    controller = Controller(
        biped,
        gait.params,
        gait.touchdown_angle,
        plan,
        law=law,
        target_posture=np.asarray(target_posture),
        series=series,
    )
    controller.memory.swing = shape
    return controller


def orientation_miss(biped: Biped, gait: PeriodicGait, posture, H: float, plan: RunPlan):
    """The orientation miss [rad] at the next touchdown of the pure quintic plan (no bump), from
    the touchdown state (posture, least-kinetic-energy rates with H_G = ``H``): what H must zero."""
    x, v = _touchdown(gait)
    qd = touchdown_velocity(biped, posture, v, angular_momentum=H)
    stance = simulate_robot_stance(biped, posture, qd, x, gait.params, plan.simulation)
    if stance.end != "takeoff":
        raise SlipFallError(f"the stance from H_G = {H:.4g} kg m^2/s ends by {stance.end}")
    n = biped.n
    qe, ve = stance.y[:n, -1], stance.y[n : 2 * n, -1]
    law = biped_law(biped, gait.params)
    a = biped.stance_to_flight(qe, law(qe, ve))[1]
    qf, vf = biped.stance_to_flight(qe, ve)
    settings = PlanSettings(plan.orientation_motor, plan.swing_fold, fit_to_limits=False)
    flight = plan_flight(biped, qf, vf, gait.params, gait.touchdown_angle, posture, a, settings)
    bump = np.array(flight.shape.bump)
    bump[biped.shape_index(plan.orientation_motor)] = 0.0  # the pure plan: only the fold, if any
    theta1 = flight_shape(biped, *(biped.T @ biped.relabel(z) for z in (flight.target_q, flight.target_qd)))[3]
    return flight_orientation(biped, flight.shape.with_bump(bump), float(qf[2]), flight.angular_momentum) - theta1


@dataclass
class RobotGait:
    """The robot's periodic running gait on a SLIP gait: touchdown posture and rates (paper
    coordinates), H_G [kg m^2/s], the one-step residual and the step map's eigenvalues."""

    gait: PeriodicGait
    posture: np.ndarray
    rates: np.ndarray
    angular_momentum: float
    residual: float = float("nan")
    eigenvalues: np.ndarray | None = None
    step: dict | None = None

    def to_dict(self) -> dict:
        eig = [] if self.eigenvalues is None else sorted(self.eigenvalues, key=lambda z: -abs(z))
        return {
            "speed": self.gait.speed,
            "touchdown_angle": self.gait.touchdown_angle,
            "slip": self.gait.to_dict()["slip"],
            "slip_apex_height": self.gait.apex_height,
            "posture": self.posture.tolist(),
            "rates": self.rates.tolist(),
            "angular_momentum_about_com": self.angular_momentum,
            "periodic_residual": self.residual,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "eigenvalue_magnitudes": [float(abs(z)) for z in eig],
            "step": self.step,
        }


def find_robot_gait(
    biped: Biped,
    gait: PeriodicGait | None = None,
    options: RunOptions = RunOptions(),
    with_stability: bool = False,
    tolerance: float = ROBOT_GAIT_TOLERANCE,
) -> RobotGait:
    """The robot's periodic gait on ``gait`` (default: 10 m/s, 0.33 rad).

    The touchdown posture puts the CoM at (l0, alpha_td), nearest the SRDF posture
    ``options.posture``; the rates are the least kinetic energy with the SLIP's CoM velocity and
    H_G; H_G is the root of the orientation miss of the pure quintic flight plan (Brent), so one
    step maps the state to itself with no bump. ``with_stability`` adds the eigenvalues of the
    step-to-step map (central differences of one simulated step, 16 steps). The search integrates
    at rtol = atol = ``tolerance``.

    The gait is the robot's with unbounded motors (a robot with motor limits runs from it: its
    bounds clip a stance that the search needs synchronized, and reshape flights whose end states
    are the gait's anyway).

    Raises
    ------
    SlipFallError : no H_G within +-40 kg m^2/s of the least-kinetic-energy one closes the orientation.
    """
    biped = without_limits(biped)
    gait = gait or find_periodic_gait()
    if biped.is_series:
        return _series_robot_gait(biped, gait, options, with_stability, tolerance)
    # the gait is the pure shape plan's fixed point (the foot guidance follows the same path)
    plan, shape = gait_plan(biped, gait, options, tolerance)
    out = _fixed_point(biped, gait, plan)
    step = run_step(biped, running_controller(biped, gait, out.posture, plan, shape), StepState(out.posture, out.rates))
    if step.touchdown is not None:
        out.residual = float(np.max(np.abs(np.r_[step.touchdown.q - out.posture, step.touchdown.qd - out.rates])))
    out.step = step.summary.to_dict()
    if with_stability:
        out.eigenvalues = step_map_eigenvalues(biped, out, plan, shape)
    return out


def _series_robot_gait(biped: Biped, gait: PeriodicGait, options: RunOptions, with_stability: bool, tolerance: float):
    """A series robot's periodic gait: its link side's (the link robot's fixed point under the series
    plan: a stance's link motion is the link robot's, and a flight ends in the posture and rates
    the plan chooses whatever its jerks), with the motors where the stance's plan starts them;
    the residual and the step are the series robot's own, the eigenvalues the link side's step map's."""
    parts = SeriesParts.of(biped)
    links = parts.links
    plan, shape = gait_plan(links, gait, options, tolerance, series=True)
    link = _fixed_point(links, gait, plan)
    motors = parts.stance_plan(gait.params, link.posture, link.rates)
    posture, rates = parts.with_motors(link.posture, link.rates, *motor_state(motors, 0.0))
    out = RobotGait(gait, posture, rates, link.angular_momentum)
    controller = running_controller(links, gait, link.posture, plan, shape, series=parts)
    step = run_step(biped, controller, StepState(posture, rates))
    if step.touchdown is not None:
        out.residual = float(np.max(np.abs(np.r_[step.touchdown.q - posture, step.touchdown.qd - rates])))
    out.step = step.summary.to_dict()
    if with_stability:
        out.eigenvalues = step_map_eigenvalues(links, link, plan, shape)
    return out


def _fixed_point(biped: Biped, gait: PeriodicGait, plan: RunPlan) -> RobotGait:
    """The robot's touchdown posture and rates of the gait under ``plan``: H_G the root of the pure
    plan's orientation miss (see :func:`find_robot_gait`)."""
    from scipy.optimize import brentq

    x, v = _touchdown(gait)
    posture = solve_touchdown_posture(biped, x[0], x[1], InitialStateOptions(posture=plan.posture))
    H0 = float(
        pin.computeCentroidalMomentum(
            biped.model, biped.data, *biped.to_pinocchio(posture, touchdown_velocity(biped, posture, v))
        ).angular[2]
    )

    def miss(H):
        return orientation_miss(biped, gait, posture, H, plan)

    # bracket the root from the least-kinetic-energy H_G outwards
    lo, hi, f_lo = H0, None, miss(H0)
    for width in (5.0, 10.0, 20.0, 40.0):
        for H in (H0 - width, H0 + width):
            try:
                fH = miss(H)
            except SlipFallError:
                continue
            if np.sign(fH) != np.sign(f_lo):
                lo, hi = (H, H0) if H < H0 else (H0, H)
                break
        if hi is not None:
            break
    if hi is None:
        raise SlipFallError(
            f"no H_G within {H0 - 40:.1f} .. {H0 + 40:.1f} kg m^2/s closes the orientation "
            f"of the flight at {gait.speed} m/s, {gait.touchdown_angle} rad"
        )
    H = brentq(miss, lo, hi, xtol=1e-12, rtol=1e-14)
    rates = touchdown_velocity(biped, posture, v, angular_momentum=H)
    return RobotGait(gait, posture, rates, float(H))


def step_map(biped: Biped, robot_gait: RobotGait, state, plan: RunPlan | None = None, shape=None) -> np.ndarray:
    """The robot's step-to-step map: touchdown state [q, qd] (paper coordinates) -> the next
    touchdown state (relabelled), with the running controller of ``plan`` (default: the default
    options' flat plan; ``shape`` its swing shape) retargeting to the gait's posture."""
    n = biped.n
    if plan is None:
        plan, shape = gait_plan(biped, robot_gait.gait, RunOptions())
    controller = running_controller(biped, robot_gait.gait, robot_gait.posture, plan, shape)
    s: StepOutcome = run_step(biped, controller, StepState(state[:n], state[n:]))
    if s.touchdown is None:
        raise SlipFallError(f"the step from the perturbed state ended by {s.summary.end}")
    return np.r_[s.touchdown.q, s.touchdown.qd]


def step_map_eigenvalues(
    biped: Biped, robot_gait: RobotGait, plan: RunPlan | None = None, shape=None, step: float = 1e-6
) -> np.ndarray:
    """Eigenvalues of the step map's Jacobian at the gait (central differences, 2 n steps) under
    ``plan`` (default: as :func:`step_map`)."""
    J = central_jacobian(
        lambda x: step_map(biped, robot_gait, x, plan, shape), np.r_[robot_gait.posture, robot_gait.rates], step
    )
    return np.linalg.eigvals(J)
