"""What a flight plan predicts on the controller's model: the feet's world paths (the CoM
ballistic, H_G conserved, the shape the plan's) and the motor torques tracking it takes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..robot.dynamics import (
    orientation_rate,
)
from ..robot.model import Biped
from .orientation import flight_angular_momentum, flight_orientation
from .plans import QuinticPlan
from .tracking import ShapeTracking


class _PredictedFlight:
    """The flight ``plan`` predicts on the controller's model from the take-off state (qf, vf):
    the CoM ballistic, H_G constant, the shape the plan's."""

    def __init__(self, model: Biped, plan: QuinticPlan, qf, vf):
        self.model, self.plan = model, plan
        self.m = m = model.flight_model
        self.d = m.createData()
        self.s = model.shape_joints
        self.H = flight_angular_momentum(model, qf, vf)
        pin.centerOfMass(m, self.d, qf, vf)
        self.c0, self.vc0 = self.d.com[0][:2].copy(), self.d.vcom[0][:2].copy()
        self.g = -m.gravity.linear[1]
        self.theta0 = float(qf[2])
        self.foot = model.frame_id("swing_foot", flight=True)

    def configuration(self, t: float, theta: float) -> np.ndarray:
        """The flight model's q at ``t`` [s] from take-off, base orientation ``theta`` [rad] (its base
        is the trailing foot A, placed so that the CoM is on its parabola)."""
        m, d = self.m, self.d
        qi = pin.neutral(m)
        qi[self.s] = self.plan(t)[0]
        qi[2] = theta
        rel = pin.centerOfMass(m, d, qi)[:2]  # the CoM with the foot A at the origin
        qi[:2] = self.c0 + self.vc0 * t - np.array([0.0, 0.5 * self.g * t * t]) - rel
        return qi

    def foot_at(self, t: float, theta: float) -> np.ndarray:
        """The landing foot's world position [m] at ``t`` [s] from take-off, base orientation ``theta``."""
        pin.framesForwardKinematics(self.m, self.d, self.configuration(t, theta))
        return self.d.oMf[self.foot].translation[:2].copy()

    def orientations(self, fine) -> np.ndarray:
        """The base orientation [rad] on the grid ``fine`` [s] from take-off (starting at 0):
        theta_dot = (H - A_s . s_dot) / A_theta integrated by Simpson."""
        from scipy.integrate import cumulative_simpson

        m, d, s = self.m, self.d, self.s
        q = pin.neutral(m)
        rate = np.empty(len(fine))
        sig, sig_dot, _ = self.plan.at_many(fine)
        for i in range(len(fine)):
            q[s] = sig[i]
            rate[i] = orientation_rate(m, d, q, s, sig_dot[i], self.H)
        return self.theta0 + cumulative_simpson(rate, x=fine, initial=0.0)


def predict_foot_position(model: Biped, plan: QuinticPlan, qf, vf, t: float) -> np.ndarray:
    """The landing foot's world position [m] that ``plan`` predicts at ``t`` [s] from take-off (see
    :func:`predict_foot_path`; the orientation by Gauss-Legendre quadrature)."""
    flight = _PredictedFlight(model, plan, qf, vf)
    theta = flight_orientation(model, plan, flight.theta0, flight.H, until=t)
    return flight.foot_at(t, theta)


def predict_foot_path(model: Biped, plan: QuinticPlan, qf, vf, t_from: float, samples: int = 240):
    """The world path of the landing (swing) foot that ``plan`` predicts on the model's model,
    from the take-off state (qf, vf), for t in [``t_from``, plan.duration] [s] from take-off: the CoM
    ballistic, the orientation from H_G conservation, the shape the plan's. Returns a spline of the
    foot's (x, y) [m] (its derivatives are the velocity and the acceleration)."""
    from scipy.interpolate import make_interp_spline

    flight = _PredictedFlight(model, plan, qf, vf)
    T = plan.duration
    fine = np.linspace(0.0, T, 4 * samples + 1)  # the orientation on a grid four times finer
    theta = make_interp_spline(fine, flight.orientations(fine), k=5)
    grid = np.linspace(t_from, T, samples)
    feet = np.array([flight.foot_at(t, float(theta(t))) for t in grid])
    return make_interp_spline(grid, feet, k=5)


def predict_feet(model: Biped, plan: QuinticPlan, qf, vf, samples: int = 121):
    """Both feet's world paths over the flight that ``plan`` predicts (see :func:`predict_foot_path`),
    at ``samples`` times from take-off to touchdown: (t [s], the landing foot (samples, 2) [m], the
    trailing foot (samples, 2) [m], the flight model's configurations (samples, nq))."""
    flight = _PredictedFlight(model, plan, qf, vf)
    fine = np.linspace(0.0, plan.duration, 4 * (samples - 1) + 1)
    theta = flight.orientations(fine)[::4]
    t = fine[::4]
    qs = np.array([flight.configuration(float(ti), float(th)) for ti, th in zip(t, theta)])
    landing = np.empty((samples, 2))
    for i, qi in enumerate(qs):
        pin.framesForwardKinematics(flight.m, flight.d, qi)
        landing[i] = flight.d.oMf[flight.foot].translation[:2]
    return t, landing, qs[:, :2].copy(), qs


def predict_flight_torques(model: Biped, plan: QuinticPlan, qf, vf, samples: int = 81):
    """The motor torques [N m] that tracking ``plan`` exactly takes on the model's model, from
    the take-off state (qf, vf): (t (samples,) [s] from take-off, u (samples, nu), rotor speeds
    (samples, nu) [rad/s]).

    Along the plan the shape is the plan's and H_G is conserved, so the base orientation follows
    by quadrature (:func:`flight_orientation`'s rate, Simpson on a grid four times finer); the base's
    position and linear velocity do not change the torques (a uniform gravity field and Galilean
    invariance), so the CoM is put at rest. The torques are :class:`ShapeTracking`'s with no
    tracking error (its feedback then does nothing).
    """
    from scipy.integrate import cumulative_simpson

    m = model.flight_model
    d = m.createData()
    s = model.shape_joints
    H = flight_angular_momentum(model, qf, vf)
    T = plan.duration
    fine = np.linspace(0.0, T, 4 * (samples - 1) + 1)
    q = np.array(qf, float)
    rate = np.empty(fine.size)
    sig_fine, sig_dot_fine, _ = plan.at_many(fine)
    for i in range(fine.size):
        q[s] = sig_fine[i]
        rate[i] = orientation_rate(m, d, q, s, sig_dot_fine[i], H)
    theta = float(qf[2]) + cumulative_simpson(rate, x=fine, initial=0.0)
    law = ShapeTracking(model, plan)
    law.limits = ()  # the torques the plan takes, not what the motors would give
    B = model.flight_B
    t_out = fine[::4]
    u = np.empty((t_out.size, B.shape[1]))
    omega = np.empty_like(u)
    v = np.zeros(m.nv)
    for k, t in enumerate(t_out):
        q[s], q[2] = sig_fine[4 * k], theta[4 * k]
        v[:] = 0.0
        v[s], v[2] = sig_dot_fine[4 * k], rate[4 * k]
        J = pin.jacobianCenterOfMass(m, d, q)[:2]
        v[:2] = -J[:, 2:] @ v[2:]  # the CoM at rest (J's base columns are the identity)
        law(q, v, t)
        u[k] = law.u
        omega[k] = B.T @ v
    return t_out, u, omega
