"""Flight control: computed torque on the floating robot, so its shape follows a plan.

In flight nothing external acts but gravity: the CoM is ballistic and the angular momentum about
it, H_G, is constant. The three motors control the shape (the actuated joints, Pinocchio's
stance_knee = -q2, hip = q3 - q1, swing_knee = q4); the base (x_A, y_A, shank angle) follows from
the unactuated rows of the dynamics. With the plan's acceleration and a PD term on the shape
error as the actuated accelerations a_s,

    M_bb a_b + M_bs a_s + h_b = 0            (unactuated rows: no torque on the base)
    M_sb a_b + M_ss a_s + h_s = B_s u        (actuated rows)

give the base accelerations a_b and the motor torques u in closed form (h includes the springs).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin

from ..defaults import (
    FOLD_MOTOR,
    LATE_DESCENT_SPEED,
    MAX_ORIENTATION_BUMP,
    ORIENTATION_NODES,
    SHAPE_DAMPING,
    SHAPE_FREQUENCY,
)
from ..errors import ParameterError
from ..robot.actuators import bounds_at
from ..robot.dynamics import (
    angular_momentum_row,
    frame_acceleration_terms,
    minv_and_bias,
    orientation_rate,
)
from ..robot.model import Biped
from .plans import QuinticPlan
from .plant import CoMFromLastEvaluation


def _solve3_floats(A, b) -> list:
    """A x = b for a 3 x 3 A (nested lists of floats), by Cramer's rule in Python floats (several
    times faster than numpy.linalg.solve at this size; A is a well-conditioned mass-matrix block)."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    x, y, z = b
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    return [
        (x * co0 + b_ * (f * z - y * i) + c * (y * h - e * z)) / det,
        (a * (y * i - f * z) + x * co1 + c * (d * z - y * g)) / det,
        (a * (e * z - y * h) + b_ * (y * g - d * z) + x * co2) / det,
    ]


def _solve3(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`_solve3_floats` for numpy arrays."""
    return np.array(_solve3_floats(A.tolist(), b.tolist()))


class ShapeTracking(CoMFromLastEvaluation):
    """A :class:`~biped_slip.control.ControlLaw` on ``biped``'s flight model: the actuated joint
    angles follow ``plan`` (in Pinocchio's joint angles, time from the flight's start ``t0`` [s]).

    The shape's accelerations a_s are the plan's plus a PD on the shape error; the other rows (the
    base: x, y, orientation) carry no torque, so M_bb a_b = -(M_bs a_s + h_b): Pinocchio's RNEA at
    (q, v, [0, a_s]) gives the bracket, CRBA the block, and tau_s = M_sb a_b + M_ss a_s + h_s the
    motors' generalized forces (h includes the springs), all in Python floats.

    Parameters
    ----------
    frequency [rad/s], damping : the PD feedback on the shape error (kp = w^2, kd = 2 zeta w);
        with an exact model the error stays zero and the feedback does nothing.

    Notes
    -----
    With motor limits (``biped``'s), a torque beyond its bound at the rotor speed is clipped to
    it and the accelerations are then the forward dynamics (ABA) under the clipped torques: the
    motor gives what it can, the shape falls behind its plan (:attr:`saturated` says which).
    """

    condition = 1.0

    def __init__(
        self,
        biped: Biped,
        plan: QuinticPlan,
        t0: float = 0.0,
        frequency: float = SHAPE_FREQUENCY,
        damping: float = SHAPE_DAMPING,
    ):
        self.biped, self.plan, self.t0 = biped, plan, float(t0)
        self.model = biped.flight_model
        self.data = self.model.createData()
        B = biped.flight_B
        self.s = biped.shape_joints
        # the shape as a slice where it is contiguous (it is: the joints after the base), so the
        # right-hand side indexes without fancy indexing
        contiguous = np.array_equal(self.s, np.arange(self.s[0], self.s[-1] + 1))
        self._rows = slice(int(self.s[0]), int(self.s[-1]) + 1) if contiguous else self.s
        self.Bs = B[self.s]  # square, invertible (gear ratio times joint sense)
        self._Bs_inv = np.linalg.inv(self.Bs)
        # u = Bs^-1 tau_s: each motor on one shape row, scaled (gear ratio and sense): (row, factor)
        # pairs, or the matrix product where a motor drives several rows
        nonzero = [np.flatnonzero(row) for row in self._Bs_inv]
        single = all(len(nz) == 1 for nz in nonzero)
        self._u_of_tau = [(int(nz[0]), float(row[nz[0]])) for nz, row in zip(nonzero, self._Bs_inv)] if single else None
        self._shape = self.s.tolist()
        self._free = [i for i in range(self.model.nv) if i not in self._shape]  # the rows without torque
        self._acc = np.zeros(self.model.nv)
        self.kp, self.kd = frequency**2, 2.0 * damping * frequency
        self.u = np.zeros(B.shape[1])
        self.qdd = np.zeros(self.model.nv)
        self._state = None
        self._B = B
        self.limits = biped.motor_limits if biped.limited and any(m.torque_limited for m in biped.motor_limits) else ()
        self.saturated = [False] * B.shape[1]

    def _saturate(self, q, v) -> None:
        """Clip u to the motors' bounds at the rotor speeds B^T v; where it clipped, qdd is ABA's."""
        lo, hi = bounds_at(self.limits, (self._B.T @ v).tolist())
        u = self.u.tolist()
        clipped = [min(max(x, a), b) for x, a, b in zip(u, lo, hi)]
        self.saturated = [c != x for c, x in zip(clipped, u)]
        if any(self.saturated):
            self.u = np.array(clipped)
            tau = self._B @ self.u + self.biped.flight_springs.torque(q)
            self.qdd = pin.aba(self.model, self.data, q, v, tau).copy()

    def __call__(self, q, v, t: float = 0.0) -> np.ndarray:
        r = self.plan.vector(t - self.t0).tolist()
        ql, vl = q.tolist(), v.tolist()
        shape, k, kp, kd = self._shape, len(self._shape), self.kp, self.kd
        a_s = [r[2 * k + i] + kp * (r[i] - ql[j]) + kd * (r[k + i] - vl[j]) for i, j in enumerate(shape)]
        self._acc[self._rows] = a_s
        m, d = self.model, self.data
        tau0 = (pin.rnea(m, d, q, v, self._acc) - self.biped.flight_springs.torque(q)).tolist()
        M = pin.crba(m, d, q).tolist()
        if self._free == [0, 1, 2]:  # the floating base's x, y and orientation: Python floats
            a_b = _solve3_floats([M[0][:3], M[1][:3], M[2][:3]], [-tau0[0], -tau0[1], -tau0[2]])
            b0, b1, b2 = a_b
            tau_s = [tau0[i] + M[i][0] * b0 + M[i][1] * b1 + M[i][2] * b2 for i in shape]
            qdd = np.array(a_b + a_s) if shape == list(range(3, 3 + k)) else self._assemble(a_b, a_s)
        else:  # any other split of the rows
            free, Ma = self._free, np.array(M)
            a_b = np.linalg.solve(Ma[np.ix_(free, free)], -np.array(tau0)[free]).tolist()
            tau_s = (np.array(tau0)[shape] + Ma[np.ix_(shape, free)] @ a_b).tolist()
            qdd = self._assemble(a_b, a_s)
        pairs = self._u_of_tau
        self.u = np.array([tau_s[j] * c for j, c in pairs]) if pairs is not None else self._Bs_inv @ tau_s
        self.qdd, self._state = qdd, (q, v)
        if self.limits:
            self._saturate(q, v)
        return self.qdd

    def _assemble(self, a_b, a_s) -> np.ndarray:
        qdd = np.empty(self.model.nv)
        qdd[self._free], qdd[self._shape] = a_b, a_s
        return qdd


# ---------------------------------------------------------------------------- planning
def flight_angular_momentum(biped: Biped, qf, vf) -> float:
    """H_G [kg m^2/s] of the flight model's state (qf, vf)."""
    m = biped.flight_model
    return float(angular_momentum_row(m, m.createData(), qf) @ vf)


@functools.lru_cache(maxsize=8)
def _gauss_legendre(nodes: int):
    return np.polynomial.legendre.leggauss(nodes)


def flight_orientation(
    biped: Biped,
    plan: QuinticPlan,
    theta0: float,
    H: float,
    nodes: int = ORIENTATION_NODES,
    until: float | None = None,
) -> float:
    """The base orientation (stance-shank angle, Pinocchio's root rotation [rad]) at the end of
    ``plan`` (or at ``until`` [s] from take-off), from H_G conservation: theta_dot = (H - A_s .
    sigma_dot) / A_theta along the plan, integrated by Gauss-Legendre quadrature (the integrand
    does not depend on theta itself)."""
    s = biped.shape_joints
    T = plan.duration if until is None else float(until)
    x, w = _gauss_legendre(nodes)
    m = biped.flight_model
    d = m.createData()
    q = pin.neutral(m)
    sig, sig_dot, _ = plan.at_many(0.5 * T * (x + 1.0))
    total = 0.0
    for i, wi in enumerate(w):
        q[s] = sig[i]
        total += wi * orientation_rate(m, d, q, s, sig_dot[i], H)
    return float(theta0 + 0.5 * T * total)


def close_orientation(
    biped: Biped,
    plan: QuinticPlan,
    theta0: float,
    H: float,
    theta_target: float,
    coordinate: int = 1,
    tolerance: float = 1e-12,
    max_bump: float = MAX_ORIENTATION_BUMP,
):
    """The plan with the bump on shape ``coordinate`` (0: stance knee, 1: hip, 2: swing knee) that
    makes the orientation at touchdown ``theta_target`` [rad] (secant iterations).

    Returns (plan, orientation miss [rad]); the miss is not zero where no bump within
    +-``max_bump`` [rad] (:data:`~biped_slip.defaults.MAX_ORIENTATION_BUMP`) closes it (the
    caller then lands with an impact).
    """

    def with_b(b):
        bump = np.array(plan.bump, float)  # the other coordinates' bumps stay as they are
        bump[coordinate] = b
        return plan.with_bump(bump)

    def miss(b):
        return flight_orientation(biped, with_b(b), theta0, H) - theta_target

    b0, b1 = 0.0, 0.05
    f0, f1 = miss(b0), miss(b1)
    for _ in range(30):
        if abs(f1) <= tolerance or f1 == f0:
            break
        b0, b1, f0 = b1, b1 - f1 * (b1 - b0) / (f1 - f0), f1
        b1 = float(np.clip(b1, -max_bump, max_bump))
        f1 = miss(b1)
    if abs(f0) < abs(f1):
        b1, f1 = b0, f0
    return with_b(b1), float(f1)


# ---------------------------------------------------------------------------- the landing foot, guided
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


class FootGuidedTracking(ShapeTracking):
    """:class:`ShapeTracking` until ``t_switch`` [s]; from then on the landing foot follows the world
    path ``foot_path`` (a spline of t - t0) with PD feedback, and every other shape coordinate (the
    trailing knee; with a torso, the trailing hip too) its plan. On an exact model the foot is on that path anyway; on a wrong one the
    foot still lands where and when the plan put it, at rest, and the posture absorbs the error.

    :meth:`anchor` starts the path from the foot's measured state instead: the difference to the
    predicted path (position, velocity, acceleration) at ``t_switch`` is blended to zero at the
    planned touchdown by a quintic, so the feedback starts without an error and the foot ends
    on the predicted touchdown point, at rest.

    descent_speed [m/s] : a foot still above the ground after the planned touchdown (a wrong model
        leaves it a fraction of a mm up) is lowered at this speed; held at the touchdown point, a
        critically damped PD would only creep toward the ground while the body falls (0.13 mm
        took 46 ms, and the next stance started 3.6 cm low).
    landing_speed [m/s] : the anchored path's foot reaches the touchdown point at the planned
        touchdown moving down at this speed (and goes on down at it) instead of at rest: a foot
        that approaches the ground tangentially turns an error of a few hundredths of a mm
        (a controller sampled at 1 kHz) into ms of timing; one that arrives moving down
        lands within error / speed of the planned time. 0 (the default): at rest.
    """

    def __init__(
        self,
        biped: Biped,
        plan: QuinticPlan,
        foot_path,
        t_switch: float,
        t0: float = 0.0,
        frequency: float = SHAPE_FREQUENCY,
        damping: float = SHAPE_DAMPING,
        descent_speed: float = LATE_DESCENT_SPEED,
        landing_speed: float = 0.0,
    ):
        super().__init__(biped, plan, t0, frequency, damping)
        if not (math.isfinite(landing_speed) and landing_speed >= 0.0):
            raise ParameterError(f"landing speed {landing_speed!r} m/s: it must be finite and >= 0")
        self.landing_speed = float(landing_speed)
        self.descent_speed = max(float(descent_speed), self.landing_speed)
        self.foot_path, self.foot_velocity, self.foot_acceleration = (
            foot_path,
            foot_path.derivative(1),
            foot_path.derivative(2),
        )
        self.t_switch = float(t_switch)
        self._foot = biped.frame_id("swing_foot", flight=True)
        # the shape coordinates that keep their plan: all but the landing leg's hip and knee (the
        # trailing knee; with a torso, the trailing hip too), so the system is square
        moving = {biped.shape_index(FOLD_MOTOR), biped.shape_index(biped.orientation_motor)}
        self._kept = [i for i in range(self.s.size) if i not in moving]
        self._kept_rows = self.s[self._kept]
        self._offset = None

    def _foot_kinematics(self, q, v):
        return frame_acceleration_terms(self.model, self.data, self._foot, q, v)

    def anchor(self, q, v, qdd) -> np.ndarray:
        """Start the path at the foot's state at ``t_switch`` from the flight state (q, v) and the
        accelerations ``qdd`` the controller commanded there (Pinocchio flight coordinates).
        Returns the foot's offset from the predicted path there [m]."""
        p, J, drift = self._foot_kinematics(q, v)
        tau = self.t_switch - self.t0
        e = p - self.foot_path(tau)
        e_dot = J @ v - self.foot_velocity(tau)
        e_ddot = J @ qdd + drift - self.foot_acceleration(tau)
        remaining = self.plan.duration - tau
        if remaining > 0:
            end = (np.zeros(2), np.array([0.0, -self.landing_speed]), np.zeros(2))
            self._offset = QuinticPlan.between(remaining, (e, e_dot, e_ddot), end)
        return e

    def _target(self, tau: float):
        """The foot's target (position, velocity, acceleration) at ``tau`` [s] from take-off."""
        T = self.plan.duration
        late = max(tau - T, 0.0)
        tau = min(tau, T)
        p, v, a = self.foot_path(tau), self.foot_velocity(tau), self.foot_acceleration(tau)
        if self._offset is not None:
            dp, dv, da = self._offset(tau - (self.t_switch - self.t0))
            p, v, a = p + dp, v + dv, a + da
        # late: lowered at the descent speed (an anchored offset with a landing speed goes on
        # down at that speed by itself: a quintic plan continues linearly past its end)
        if late > 0 and not (self._offset is not None and self.landing_speed > 0.0):
            p, v = p + (0.0, -self.descent_speed * late), v + (0.0, -self.descent_speed)
        return p, v, a

    def __call__(self, q, v, t: float = 0.0) -> np.ndarray:
        if t < self.t_switch:
            return super().__call__(q, v, t)
        s = self.s
        tau_rel = t - self.t0
        sd, vd, ad = self.plan(tau_rel)
        Minv, Minv_h = minv_and_bias(self.model, self.data, q, v, self.biped.flight_springs.torque)
        p, J, drift = self._foot_kinematics(q, v)
        p_d, v_d, a_d = self._target(tau_rel)
        a_foot = a_d + self.kp * (p_d - p) + self.kd * (v_d - J @ v)
        i, k = self._kept, self._kept_rows  # the coordinates that keep their plan
        a_k = ad[i] + self.kp * (sd[i] - q[k]) + self.kd * (vd[i] - v[k])
        A = np.vstack([J @ Minv[:, s], Minv[np.ix_(k, s)]])
        b = np.concatenate([a_foot - drift + J @ Minv_h, a_k + Minv_h[k]])
        tau_s = np.linalg.solve(A, b)
        qdd = Minv[:, s] @ tau_s - Minv_h
        self.u = self._Bs_inv @ tau_s
        self.qdd, self._state = qdd, (q, v)
        if self.limits:
            self._saturate(q, v)
        return self.qdd


# ---------------------------------------------------------------------------- the plan's torques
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
