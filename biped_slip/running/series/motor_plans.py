"""The motor plans of a series robot's flight: theta*(t) from a link plan's predicted torques,
from a link law realized through the springs, or the motors brought to rest and held."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import cumulative_simpson, solve_ivp
from scipy.interpolate import make_interp_spline

from ...control.orientation import flight_angular_momentum
from ...control.plans import quintic_coefficients
from ...control.series import MotorPlan, TorqueBlend
from ...errors import SimulationError
from ...robot.dynamics import orientation_rate
from ...robot.model import Biped
from .jerks import flight_shape_torque
from .parts import BLEND_STEP, SeriesParts

#: Samples of a flight's predicted spring torques (theta*'s spline knots).
FLIGHT_SAMPLES = 401


#: [s] the shortest a realized link law's plan may be (:func:`realize_link_law`).
MIN_REALIZED_SPAN = 1e-3


def predict_shape_torques(links: Biped, plan, qf, vf, samples: int = FLIGHT_SAMPLES, span: float | None = None):
    """Along the link robot's flight plan ``plan`` from (qf, vf): (t (samples,) [s] from take-off,
    the shape (samples, m) [rad] and the torque tracking it exactly takes (samples, m) [N m]) over
    ``span`` [s] (default: the plan's duration; past it the plan holds its final rate); the base
    orientation from H_G conservation (cumulative Simpson), the CoM at rest (the torques do not
    depend on it)."""
    m = links.flight_model
    d = m.createData()
    s = links.shape_joints
    H = flight_angular_momentum(links, qf, vf)
    t = np.linspace(0.0, plan.duration if span is None else span, samples)
    sig, sig_dot, sig_ddot = plan.at_many(t)
    q = np.array(qf, float)
    rate = np.empty(samples)
    for i in range(samples):
        q[s] = sig[i]
        rate[i] = orientation_rate(m, d, q, s, sig_dot[i], H)
    theta = float(qf[2]) + cumulative_simpson(rate, x=t, initial=0.0)
    tau = np.empty((samples, s.size))
    v = np.zeros(m.nv)
    for i in range(samples):
        q[s], q[2] = sig[i], theta[i]
        v[:] = 0.0
        v[s], v[2] = sig_dot[i], rate[i]
        J = pin.jacobianCenterOfMass(m, d, q)[:2]
        v[:2] = -J[:, 2:] @ v[2:]
        tau[i] = flight_shape_torque(links, q, v, sig_ddot[i])[0]
    return t, sig, tau


def flight_motor_plan(
    parts: SeriesParts, plan, qf, vf, samples: int = FLIGHT_SAMPLES, span: float | None = None
) -> MotorPlan:
    """theta*(t) of the series robot's motors in flight (the springs' order) over ``span`` [s]
    (default: the plan's duration): the link plan's spring-joint angles plus the free angles plus
    K^-1 the torques tracking the plan takes."""
    t, sig, tau = predict_shape_torques(parts.links, plan, qf, vf, samples, span)
    k, free = parts.robot.springs.k, parts.robot.springs.free
    cols = parts.flight_shape_of_spring
    theta = sig[:, cols] + free + tau[:, cols] / k
    spline = make_interp_spline(t, theta, k=7)
    return MotorPlan(
        float(plan.duration),
        spline,
        spline.derivative(1),
        spline.derivative(2),
        None,
        make_interp_spline(t, tau[:, cols], k=7),
    )


#: Samples of a flight's predicted motor torques when its plan is fitted to the motors' limits.
FIT_SAMPLES = 161


def predict_motor_torques(parts: SeriesParts, plan, qf, vf, samples: int = FIT_SAMPLES):
    """Along the link plan ``plan`` from the link side's flight state (qf, vf): (t (samples,) [s]
    from take-off, the motor torques u (samples, nu) [N m, rotor side] and the rotor speeds omega
    (samples, nu) [rad/s]) that flying it by its theta*(t) (:func:`flight_motor_plan`) takes: on
    each motor shaft the reflected rotor inertia Ir Kg^2 times theta*'' plus the spring torque it
    holds."""
    motors = flight_motor_plan(parts, plan, qf, vf, samples)
    robot = parts.robot
    sp = robot.flight_springs
    Bm = robot.flight_B[sp.motor_v]
    inertia = robot.flight_model.armature[sp.motor_v]
    t = np.linspace(0.0, motors.duration, samples)
    tau = inertia * motors.acceleration(t) + motors.spring_torque(t)
    return t, np.linalg.solve(Bm, tau.T).T, motors.velocity(t) @ Bm


def flight_torque_blend(parts: SeriesParts, link_law, qf, vf, t: float, duration: float) -> TorqueBlend:
    """The spring torques' offset (and rate) at the series robot's flight state (qf, vf), time ``t``
    [s], from what ``link_law`` (a law on the link robot's flight, with its motor torques ``u``)
    asks there, carried to zero in ``duration`` [s]: the law's torque rate by central differences
    along the flow the springs' torques make."""
    robot, links = parts.robot, parts.links
    sp = robot.flight_springs
    qf, vf = np.asarray(qf, float), np.asarray(vf, float)
    actual, actual_rate = sp.link_torques(qf), sp.k * (vf[sp.motor_v] - vf[sp.link_v])
    rows = links.shape_joints[parts.flight_shape_of_spring]
    B = links.flight_B

    def asked(q, v, time):
        link_law(q, v, time)
        return (B @ np.asarray(link_law.u, float))[rows]

    ql, vl = parts.flight_link_state(qf, vf)
    lm = links.flight_model
    tau = np.zeros(lm.nv)
    tau[rows] = actual
    qdd = pin.aba(lm, lm.createData(), ql, vl, tau)
    h = BLEND_STEP
    rate = (asked(ql + h * vl, vl + h * qdd, t + h) - asked(ql - h * vl, vl - h * qdd, t - h)) / (2 * h)
    return TorqueBlend(actual - asked(ql, vl, t), actual_rate - rate, float(duration))


def realize_link_law(
    parts: SeriesParts, link_law, qf, vf, t0: float, span: float, blend: float, samples: int = FLIGHT_SAMPLES
) -> MotorPlan:
    """theta*(t) (from ``t0`` [s], over ``span`` [s]) that makes the series robot's links move as
    the link robot does under ``link_law`` (a law on its flight model, times absolute), from the
    series robot's flight state (qf, vf): pass one integrates the link robot under the law's torques
    plus the blend from the springs' torques at the start (:func:`flight_torque_blend`, gone in
    ``blend`` [s]); theta* = spring-joint angle + free angle + K^-1 those torques along it."""
    links = parts.links
    lm = links.flight_model
    data = lm.createData()
    rows = links.shape_joints[parts.flight_shape_of_spring]
    B = links.flight_B
    offset = flight_torque_blend(parts, link_law, qf, vf, t0, blend)
    nq = lm.nq

    def torques(t, z):
        link_law(z[:nq], z[nq:], t0 + t)
        tau = B @ np.asarray(link_law.u, float)
        tau[rows] += offset(t)[0]
        return tau

    def rhs(t, z):
        return np.concatenate([z[nq:], pin.aba(lm, data, z[:nq], z[nq:], torques(t, z))])

    ql, vl = parts.flight_link_state(qf, vf)
    sol = solve_ivp(rhs, (0.0, span), np.concatenate([ql, vl]), rtol=1e-10, atol=1e-10, dense_output=True)
    if sol.t[-1] < MIN_REALIZED_SPAN:
        raise SimulationError(f"the link law could not be realized past {sol.t[-1]:.2e} s: {sol.message}")
    grid = np.linspace(0.0, float(sol.t[-1]), samples)
    sp = parts.robot.flight_springs
    theta, torque = np.empty((samples, sp.k.size)), np.empty((samples, sp.k.size))
    for i, t in enumerate(grid):
        z = sol.sol(t)
        torque[i] = torques(t, z)[rows]
        theta[i] = z[:nq][rows_q(lm, rows)] + sp.free + torque[i] / sp.k
    spline = make_interp_spline(grid, theta, k=7)
    return MotorPlan(
        float(grid[-1]),
        spline,
        spline.derivative(1),
        spline.derivative(2),
        sol.sol,
        make_interp_spline(grid, torque, k=7),
        offset,
    )


def rows_q(model: pin.Model, v_rows) -> np.ndarray:
    """The q rows of the revolute joints whose v rows are ``v_rows`` (a planar flight model: the
    base's three coordinates are both)."""
    out = []
    for r in v_rows:
        j = next(
            j
            for j in range(1, model.njoints)
            if model.joints[j].idx_v <= r < model.joints[j].idx_v + model.joints[j].nv
        )
        out.append(model.joints[j].idx_q + (r - model.joints[j].idx_v))
    return np.array(out, int)


def hold_motor_plan(theta, theta_dot, theta_ddot, stop: float, span: float) -> MotorPlan:
    """theta*(t) that brings the motors from (theta, theta_dot, theta_ddot) (the springs' order) to
    rest in ``stop`` [s] (a quintic to the angle its own rest needs: theta + theta_dot stop / 2 +
    theta_ddot stop^2 / 12) and holds them there, over ``span`` [s]: a late landing's "hold"."""
    theta, rate, acc = (np.asarray(x, float) for x in (theta, theta_dot, theta_ddot))
    end = theta + rate * stop / 2 + acc * stop * stop / 12
    c = quintic_coefficients(stop, theta, rate, acc, end, 0 * end, 0 * end)
    grid = np.linspace(0.0, span, FLIGHT_SAMPLES)
    x = np.clip(grid / stop, 0.0, 1.0)
    values = sum(np.multiply.outer(x**k, c[k]) for k in range(6))
    spline = make_interp_spline(grid, values, k=7)
    zero = make_interp_spline(grid, np.zeros_like(values), k=7)
    return MotorPlan(float(span), spline, spline.derivative(1), spline.derivative(2), None, zero)
