"""Planning a flight: where and when the landing foot must arrive, and the shape plan that gets it there.

The CoM is ballistic in flight and the angular momentum about it, H_G, is constant. The plan takes
the shape (the actuated joints) from its take-off state to the next touchdown state in the SLIP's
flight time (closed form from the take-off CoM state); the target is the touchdown posture (the
CoM at (l0, alpha_td) from the landing foot) with the least-kinetic-energy rates that give the
SLIP's CoM velocity at touchdown and the conserved H_G, and the stance law's accelerations there,
so the torques are continuous across touchdown. The bump on one shape coordinate closes the
orientation (:func:`~biped_slip.control.orientation.close_orientation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from .. import defaults
from ..control.laws import biped_law
from ..control.orientation import close_orientation, flight_angular_momentum
from ..control.plans import QuinticPlan
from ..control.prediction import predict_flight_torques
from ..defaults import FOLD_MOTOR, RUN_POSTURE
from ..errors import ParameterError
from ..robot.actuators import utilization
from ..robot.initial_state import InitialStateOptions, solve_touchdown_posture, touchdown_velocity
from ..robot.model import Biped
from ..template.gait import PeriodicGait
from ..template.slip import SlipParams, flight_time_to_height, touchdown_state
from .swing import SwingShape, shape_swing, swing_is_clear


@dataclass(frozen=True)
class FlightPlan:
    """The plan of one flight: duration [s], shape plan, target touchdown state (paper
    coordinates of the next stance), H_G [kg m^2/s], the orientation miss [rad], the landing
    CoM velocity [m/s], and under motor limits the largest share of a bound its torques take
    (``utilization``: 1 at a bound; None without limits) and whether it was reshaped to fit."""

    duration: float
    shape: QuinticPlan
    target_q: np.ndarray
    target_qd: np.ndarray
    angular_momentum: float
    orientation_miss: float
    landing_com_velocity: np.ndarray
    utilization: float | None = None
    reshaped: bool = False
    swing_fold: float = 0.0  # [rad] the landing knee's mid-flight bump the plan used
    swing_shaped: bool = False  # the plan has the run's swing shape (RunOptions.swing "clearance")


@dataclass(frozen=True)
class MotorFit:
    """The motors a flight plan must fit where they are not the planning model's own (a series
    robot's, behind its springs): their limits (one
    :class:`~biped_slip.robot.records.ActuatorLimits` each) and ``predict(plan)`` -> (t (N,) [s],
    u (N, nu) [N m], omega (N, nu) [rad/s]), the torques and rotor speeds flying ``plan`` takes."""

    limits: tuple
    predict: object


def flight_shape(biped: Biped, q_pin, v_pin, a_pin=None):
    """Shape (actuated flight joints), its rate and acceleration, and the base orientation, from
    stance Pinocchio coordinates."""
    s = biped.shape_joints
    qf, vf = biped.stance_to_flight(q_pin, v_pin)
    af = biped.stance_to_flight(q_pin, a_pin)[1] if a_pin is not None else None
    return qf[s], vf[s], (af[s] if af is not None else None), qf[2]


def touchdown_accelerations(biped: Biped, slip: SlipParams, q, qd) -> np.ndarray:
    """The stance law's qdd (Pinocchio stance coordinates) at a touchdown state (paper
    coordinates): what the flight plan ends on, so the torques are continuous across touchdown."""
    law = biped_law(biped, slip)
    return law(*biped.to_pinocchio(q, qd)).copy()


def target_in_flight_labels(model: Biped, slip: SlipParams, q_t, qd_t):
    """The touchdown target (posture, rates, the stance law's accelerations there) as the shape and
    base orientation of the flight that ends in it (the landing leg is the flight model's swing leg)."""
    a_t = touchdown_accelerations(model, slip, q_t, qd_t)
    q_old, qd_old = model.relabel(q_t), model.relabel(qd_t)
    a_old = model.T @ model.relabel(model.T_inv @ a_t)
    return flight_shape(model, model.T @ q_old, model.T @ qd_old, a_old)


def plan_controller_flight(
    controller,
    qf,
    vf,
    accelerations_at_takeoff,
    touchdown_angle=None,
    target_posture=None,
    ground_height=0.0,
    end_jerks=None,
    touchdown_slip=None,
    motors: MotorFit | None = None,
) -> FlightPlan:
    """:func:`plan_flight` with everything else from ``controller`` (a
    :class:`~biped_slip.running.controller.Controller`: its model, SLIP, touchdown angle and
    posture, plan and memory); a policy's ``touchdown_angle`` [rad] and ``target_posture`` replace
    the controller's, and ``ground_height`` [m] is the ground the plan lands on. With
    ``plan.swing`` "clearance", every plan takes the run's swing shape, kept in the controller's
    memory: the one stored for the robot's gait (given at the controller's making, where the plan
    was resolved), or one found on the run's first flight (:func:`run_swing`). ``end_jerks``,
    ``touchdown_slip``, ``motors``: as :func:`plan_flight`'s."""
    o = controller.plan
    settings = PlanSettings.of(o)

    def plan(swing=None) -> FlightPlan:
        return plan_flight(
            controller.model,
            qf,
            vf,
            controller.slip,
            controller.touchdown_angle if touchdown_angle is None else touchdown_angle,
            controller.target_posture if target_posture is None else target_posture,
            accelerations_at_takeoff,
            settings,
            memory=controller.memory,
            ground_height=ground_height,
            swing=swing,
            end_jerks=end_jerks,
            touchdown_slip=touchdown_slip,
            motors=motors,
        )

    if o.swing != "clearance":
        return plan()
    if controller.memory.swing is None:
        controller.memory.swing = run_swing(controller, plan(), qf, vf)
    return plan(controller.memory.swing)


@dataclass(frozen=True)
class PlanSettings:
    """How a flight is planned (SI units, angles in rad).

    orientation_motor : the motor whose shape coordinate's bump closes the orientation ("auto":
    the robot's). swing_fold [rad] : a bump on the landing leg's knee
    (:data:`~biped_slip.defaults.FOLD_MOTOR`; negative: more flexion at mid-flight), so its foot
    clears the ground when the flight is low. fold_limit [rad] : the deepest fold tried where the
    orientation bump alone does not close the orientation (None: the fold as given). limit_margin :
    under motor limits, a plan whose predicted torques take more than this share of a bound is
    reshaped, in at most ``fit_iterations`` Nelder-Mead iterations; ``fit_to_limits`` False keeps
    the plain plan. jerk_window_fraction : where a plan is given its end jerks (a series robot's link
    side), the share of the flight after take-off and before touchdown over which their
    correction acts, in (0, 0.5]."""

    orientation_motor: str = "auto"
    swing_fold: float = 0.0
    fold_limit: float | None = None
    limit_margin: float = defaults.LIMIT_MARGIN
    fit_iterations: int = defaults.PLAN_FIT_ITERATIONS
    fit_to_limits: bool = True
    jerk_window_fraction: float = defaults.JERK_WINDOW_FRACTION

    @classmethod
    def of(cls, plan, fit_to_limits: bool = True) -> "PlanSettings":
        """The settings of a :class:`~biped_slip.running.plan.RunPlan`."""
        return cls(
            plan.orientation_motor,
            plan.swing_fold,
            plan.fold_limit,
            plan.limit_margin,
            plan.plan_fit_iterations,
            fit_to_limits,
            plan.jerk_window_fraction,
        )


def plan_flight(
    model: Biped,
    qf,
    vf,
    slip: SlipParams,
    touchdown_angle: float,
    target_posture,
    accelerations_at_takeoff,
    settings: PlanSettings = PlanSettings(),
    memory=None,
    ground_height: float = 0.0,
    swing=None,
    end_jerks=None,
    touchdown_slip=None,
    motors: MotorFit | None = None,
) -> FlightPlan:
    """Plan the flight from the flight model's take-off state (qf, vf), on the controller's ``model``.

    accelerations_at_takeoff : the flight model's qdd at take-off (the stance's, mapped), the plan's
    start. settings : :class:`PlanSettings`. Where the orientation bump alone cannot
    close the orientation (:func:`~biped_slip.control.orientation.close_orientation` leaves a miss), the
    swing fold deepens in steps of :data:`FOLD_STEP` down to ``settings.fold_limit``, the first
    that closes it kept (where none does, the fold as given): a folded leg turns the body
    differently, and a swing leg left far behind by an impact stance needs it.

    Under motor limits, a plan whose predicted torques take more than ``settings.limit_margin`` of
    a bound is reshaped (:func:`fit_plan_to_limits`; ``memory``, a
    :class:`~biped_slip.running.controller.FlightMemory`, carries the last reshaping to the next
    flight); ``settings.fit_to_limits`` False keeps the plain plan (the periodic gait's search: its
    fixed point is the plain plan's, and a reshaping keeps the end states). ``ground_height`` [m]:
    the ground the landing is planned on (a blind controller: the one it stands on). ``swing``: a
    :class:`~biped_slip.running.swing.SwingShape` each fold's plan takes where it still closes the
    orientation and keeps the feet clear (None: none). ``end_jerks(q_t, qd_t)``: the end jerks and
    snaps every plan takes (:class:`~biped_slip.running.series.jerks.EndJerks`; None: none);
    ``touchdown_slip(q_t, qd_t)``: the next stance's SLIP, whose accelerations the plan ends in
    (None: ``slip``). ``motors``: the motors to fit where they are not the model's (:class:`MotorFit`;
    None: the model's).

    Raises
    ------
    SlipFallError : the CoM's flight never comes down through the touchdown height.
    """
    m = model.flight_model
    d = m.createData()
    pin.centerOfMass(m, d, qf, vf)
    c, vc = d.com[0][:2].copy(), d.vcom[0][:2].copy()
    g, l0 = slip.gravity, slip.leg_length
    T = flight_time_to_height(c[1] - ground_height, vc[1], l0 * math.cos(touchdown_angle), g)
    v_land = np.array([vc[0], vc[1] - g * T])
    H = flight_angular_momentum(model, qf, vf)
    q_t = np.asarray(target_posture, float)
    qd_t = touchdown_velocity(model, q_t, v_land, angular_momentum=H)
    next_slip = slip if touchdown_slip is None else touchdown_slip(q_t, qd_t)
    s1, v1, a1, theta1 = target_in_flight_labels(model, next_slip, q_t, qd_t)
    jerks, snaps = (None, None) if end_jerks is None else end_jerks(q_t, qd_t)
    s = model.shape_joints
    first, nearest = None, None
    k_orient = model.shape_index(settings.orientation_motor)
    for fold in fold_ladder(settings.swing_fold, settings.fold_limit):
        bump = np.zeros(s.size)
        bump[model.shape_index(FOLD_MOTOR)] = fold
        start, window = (qf[s], vf[s], accelerations_at_takeoff[s]), settings.jerk_window_fraction * T
        plan = QuinticPlan.between(T, start, (s1, v1, a1), bump, jerks, window, snaps)
        plan, miss, shaped, near = _closed(model, plan, qf, vf, H, float(theta1), k_orient, swing, ground_height)
        first = first or (plan, miss, fold, shaped)
        if near is not None and (nearest is None or abs(near[1]) < abs(nearest[1])):
            nearest = (*near, fold, True)
        if abs(miss) <= ORIENTATION_CLOSED:
            break
    else:  # no fold closes it: the fold as given (a deeper one that only misses less did worse), or
        # the shaped plan that nearly closes it
        plan, miss, fold, shaped = first if nearest is None else nearest
    planned = FlightPlan(T, plan, q_t, qd_t, H, miss, v_land, swing_fold=fold, swing_shaped=shaped)
    limits = model.motor_limits if motors is None else motors.limits
    if not settings.fit_to_limits or not any(lim.torque_limited for lim in limits):
        return planned
    fit = fit_plan_to_limits(model, plan, miss, qf, vf, float(theta1), H, settings, memory=memory, motors=motors)
    return replace(
        planned,
        shape=fit.plan,
        orientation_miss=fit.orientation_miss,
        utilization=fit.utilization,
        reshaped=fit.reshaped,
    )


def _closed(model: Biped, plan: QuinticPlan, qf, vf, H: float, theta: float, k_orient: int, swing, ground=0.0):
    """(plan, orientation miss [rad], shaped, near): ``plan`` with its orientation closed, with the
    swing shape ``swing`` (:class:`~biped_slip.running.swing.SwingShape`) where that closes too and
    keeps the feet clear of the ``ground`` [m] it lands on
    (:func:`~biped_slip.running.swing.swing_is_clear`), else plain; ``near``: the shaped plan and its
    miss where it keeps the feet clear and misses by at most :data:`SHAPED_NEARLY_CLOSED` (else None)."""
    near = None
    if swing is not None:
        shaped, miss = close_orientation(model, swing.apply(plan, k_orient), float(qf[2]), H, theta, k_orient)
        if abs(miss) <= SHAPED_NEARLY_CLOSED and swing_is_clear(model, shaped, qf, vf, ground):
            if abs(miss) <= ORIENTATION_CLOSED:
                return shaped, miss, True, None
            near = (shaped, miss)
    closed, miss = close_orientation(model, plan, float(qf[2]), H, theta, k_orient)
    return closed, miss, False, near


#: [rad] the steps in which a plan's swing fold deepens toward ``fold_limit`` (:func:`plan_flight`).
FOLD_STEP = 0.2
#: [rad] an orientation miss at most this is closed.
ORIENTATION_CLOSED = 1e-9
#: [rad] where no fold closes the orientation, a shaped plan (the clearance swing) that misses by at
#: most this is flown rather than the plain plan of the given fold: after a bounce on a blind 6.9 cm
#: step up (a 0.54 s flight) the deepest fold's shaped plan missed by 2.4 mrad, the plain one fell.
SHAPED_NEARLY_CLOSED = 0.01


def fold_ladder(swing_fold: float, fold_limit: float | None) -> list[float]:
    """The swing folds [rad] a plan tries in turn: ``swing_fold``, then deeper by :data:`FOLD_STEP`
    down to ``fold_limit`` (none deeper where it is None or not below ``swing_fold``)."""
    folds = [float(swing_fold)]
    if fold_limit is not None:
        k = 1
        while swing_fold - k * FOLD_STEP >= fold_limit - 1e-12:
            folds.append(round(swing_fold - k * FOLD_STEP, 12))
            k += 1
    return folds


@dataclass(frozen=True)
class PlanFit:
    """What :func:`fit_plan_to_limits` found: the plan, its orientation miss [rad], the largest
    share of a bound its torques take (1: at a bound), whether it was reshaped, the evaluations."""

    plan: QuinticPlan
    orientation_miss: float
    utilization: float
    reshaped: bool
    evaluations: int


#: Shape terms per coordinate the limit fit may use (64 tau^3 (1 - tau)^3 (2 tau - 1)^j, j = 1, 2).
FIT_TERMS = 2


def fit_plan_to_limits(
    model: Biped,
    plan: QuinticPlan,
    miss: float,
    qf,
    vf,
    theta_target: float,
    H: float,
    settings: PlanSettings = PlanSettings(),
    memory=None,
    motors: MotorFit | None = None,
) -> PlanFit:
    """Reshape ``plan`` so that its torques stay within the model's motor limits.

    The end states (take-off and touchdown: angles, rates, accelerations) are fixed, so the
    torques are continuous across both; what may change is how the shape moves between them: the
    bump of every coordinate but the orientation motor's, and :data:`FIT_TERMS` shape terms per
    coordinate (:class:`~biped_slip.control.plans.QuinticPlan`'s ``terms``); the orientation
    motor's bump closes the orientation for each candidate. Nelder-Mead minimizes the largest
    share of a bound the predicted torques take
    (:func:`~biped_slip.control.prediction.predict_flight_torques`, :func:`~biped_slip.robot.actuators.utilization`)
    and stops once it is at most ``settings.limit_margin`` (or what the fixed end states already
    take, if more), or after ``settings.fit_iterations`` iterations; ``settings.orientation_motor``
    closes the orientation.

    ``memory`` (a :class:`~biped_slip.running.controller.FlightMemory` the caller keeps across
    flights; None: none) starts the search from the last flight's
    reshaping: a periodic run then fits in one evaluation. Where no reshaping gets below 1 (an end
    state already beyond a bound), the best found is returned: the flight law then saturates.
    """
    from scipy.optimize import minimize

    limits = model.motor_limits if motors is None else motors.limits
    predict = (lambda c: predict_flight_torques(model, c, qf, vf)) if motors is None else motors.predict
    s = model.shape_joints
    m = s.size
    k_orient = model.shape_index(settings.orientation_motor)
    free = [i for i in range(m) if i != k_orient]
    n_terms = FIT_TERMS

    def reshaped(p):
        bump = np.array(plan.bump, float)
        bump[free] += p[: len(free)]
        terms = np.zeros((n_terms, m))
        terms[:, :] = p[len(free) :].reshape(n_terms, m)
        return close_orientation(model, plan.with_bump(bump).with_terms(terms), float(qf[2]), H, theta_target, k_orient)

    def shares(candidate) -> np.ndarray:
        _, u, omega = predict(candidate)
        return np.max(utilization(limits, u, omega), axis=1)

    def share(candidate) -> float:
        return float(np.max(shares(candidate)))

    along = shares(plan)
    base = float(np.max(along))
    # the end states are fixed: what their torques take, no reshaping lowers (the take-off's is
    # the stance's last torque, the touchdown's the stance law's at the next touchdown)
    target = max(settings.limit_margin, float(along[0]), float(along[-1]))
    best = {"p": None, "value": base, "plan": plan, "miss": miss, "n": 1}
    if base <= target:
        return PlanFit(plan, miss, base, False, 1)

    class Done(Exception):
        pass

    def cost(p):
        best["n"] += 1
        candidate, miss = reshaped(p)
        value = share(candidate) + 10.0 * abs(miss)  # a plan that cannot close the orientation is no fit
        if value < best["value"]:
            best.update(p=np.array(p), value=value, plan=candidate, miss=miss)
        if value <= target:
            raise Done
        return value

    n_p = len(free) + n_terms * m
    start = memory.fit if memory is not None else None
    x0 = start if start is not None and len(start) == n_p else np.zeros(n_p)
    try:
        cost(x0)
        minimize(
            cost,
            x0,
            method="Nelder-Mead",
            options={"maxiter": settings.fit_iterations, "initial_simplex": _simplex(x0, 0.1)},
        )
    except Done:
        pass
    if best["p"] is None:  # nothing beat the plan as it was
        return PlanFit(plan, miss, base, False, best["n"])
    if memory is not None:
        memory.fit = best["p"]
    value = share(best["plan"])
    return PlanFit(best["plan"], float(best["miss"]), value, True, best["n"])


def _simplex(x0, step: float) -> np.ndarray:
    return np.vstack([x0] + [x0 + step * e for e in np.eye(x0.size)])


def controller_touchdown_posture(model: Biped, gait: PeriodicGait, posture: str = RUN_POSTURE):
    """The touchdown posture (paper coordinates) a model plans toward: the one that puts *its
    model's* CoM at (l0, alpha_td) from the landing foot, nearest the SRDF posture ``posture``. On
    the exact model it is the robot gait's posture; a model with a 5 % heavier hip aiming at
    the true model's posture would plan its foot 2.8 mm below the ground."""
    return solve_touchdown_posture(
        model, gait.params.leg_length, gait.touchdown_angle, InitialStateOptions(posture=posture)
    )


def perturbed_touchdown(gait: PeriodicGait, apex_rise: float) -> np.ndarray:
    """The SLIP's touchdown [l0, alpha, l_dot, alpha_dot] after an apex ``apex_rise`` [m] higher
    than the gait's at the same total energy (forward speed traded for height)."""
    p = gait.params
    h_apex = gait.apex_height + apex_rise
    kinetic = 0.5 * gait.vx**2 - p.gravity * apex_rise  # per unit mass, at the new apex
    h_td = p.leg_length * math.cos(gait.touchdown_angle)
    if kinetic <= 0 or h_apex <= h_td:
        raise ParameterError(
            f"perturb_apex = {apex_rise} m: the apex must stay above the touchdown height "
            f"{h_td:.3f} m with some forward speed left"
        )
    return touchdown_state(p, gait.touchdown_angle, math.sqrt(2 * kinetic), -math.sqrt(2 * p.gravity * (h_apex - h_td)))


def run_swing(controller, plain, qf, vf) -> SwingShape:
    """The swing shape found on a run's first flight, the closed plain plan ``plain`` (a
    :class:`~biped_slip.running.planning.FlightPlan`) from (qf, vf), where the run was given no
    stored one: :func:`~biped_slip.running.swing.shape_swing` on it at ``plan.swing_clearance``
    (minutes)."""
    o, model = controller.plan, controller.model
    theta = float(target_in_flight_labels(model, controller.slip, plain.target_q, plain.target_qd)[3])
    k_orient = model.shape_index(o.orientation_motor)
    return shape_swing(
        model,
        plain.shape,
        qf,
        vf,
        theta,
        plain.angular_momentum,
        k_orient,
        o.swing_torque_factor,
        o.swing_clearance,
    )
