"""Flight control: computed torque on the floating robot, so its shape follows a plan.

In flight nothing external acts but gravity: the CoM is ballistic and the angular momentum about
it, H_G, is constant. The motors control the shape (the actuated joints, Pinocchio's
stance_knee = -q2, hip = q3 - q1, swing_knee = q4); the base (x_A, y_A, shank angle) follows from
the unactuated rows of the dynamics. With the plan's acceleration and a PD term on the shape
error as the actuated accelerations a_s,

    M_bb a_b + M_bs a_s + h_b = 0            (unactuated rows: no torque on the base)
    M_sb a_b + M_ss a_s + h_s = B_s u        (actuated rows)

give the base accelerations a_b and the motor torques u in closed form (h includes the springs).
:class:`ShapeTracking` tracks a plan; :class:`FootGuidedTracking` guides the landing foot along a
world path late in the flight.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..defaults import (
    FOLD_MOTOR,
    LATE_DESCENT_SPEED,
    SHAPE_DAMPING,
    SHAPE_FREQUENCY,
)
from ..errors import ParameterError
from ..robot.actuators import clip_to_bounds, clipping_limits
from ..robot.dynamics import (
    frame_acceleration_terms,
    minv_and_bias,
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
        self.limits = clipping_limits(biped.motor_limits)
        self.saturated = [False] * B.shape[1]

    def _saturate(self, q, v) -> None:
        """Clip u to the motors' bounds at the rotor speeds B^T v; where it clipped, qdd is ABA's."""
        clipped, self.saturated = clip_to_bounds(self.limits, self.u.tolist(), (self._B.T @ v).tolist())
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
