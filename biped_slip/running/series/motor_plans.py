"""The motor plans of a series robot's flight: theta*(t) from a link plan's predicted torques, or
the motors brought to rest and held; and the motor torques a link plan takes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import cumulative_simpson
from scipy.interpolate import make_interp_spline

from ...control.orientation import flight_angular_momentum
from ...control.plans import quintic_coefficients
from ...control.series import MotorPlan
from ...robot.dynamics import orientation_rate
from ...robot.model import Biped
from .jerks import flight_shape_torque
from .parts import SeriesParts

#: Samples of a flight's predicted spring torques (theta*'s spline knots).
FLIGHT_SAMPLES = 401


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
