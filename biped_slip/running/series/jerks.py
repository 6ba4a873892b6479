"""The link side's flight torques and their derivatives along the flow: the third and fourth
derivatives a flight plan takes at its ends so the spring torques stay continuous with their rate
and second derivative (:class:`EndJerks`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ...control.series import MotorPlan, plan_motor_angles
from ...robot.model import Biped
from ..planning import touchdown_accelerations
from .parts import STANCE_PLAN_DURATION, SeriesParts

#: [s] the central-difference step of the link side's torque derivatives along its flow.
FLOW_STEP = 2e-4


def flight_shape_torque(links: Biped, qf, vf, a_s):
    """(tau (m,) [N m] on the link robot's flight shape, the flight model's qdd): the computed
    torque that gives the shape the accelerations ``a_s`` at (qf, vf), the base free."""
    m = links.flight_model
    d = m.createData()
    M = pin.crba(m, d, qf)
    h = pin.nonLinearEffects(m, d, qf, vf)
    s = links.shape_joints
    b = np.setdiff1d(np.arange(m.nv), s)
    a_b = np.linalg.solve(M[np.ix_(b, b)], -(M[np.ix_(b, s)] @ a_s + h[b]))
    tau = M[np.ix_(s, b)] @ a_b + M[np.ix_(s, s)] @ a_s + h[s]
    qdd = np.empty(m.nv)
    qdd[b], qdd[s] = a_b, a_s
    return tau, qdd


def shape_flow_torques(links: Biped, qf, vf, a_s, j_s, h: float = FLOW_STEP):
    """(tau at t = -h, 0, +h) (3, m) [N m] on the link robot's flight shape along the flow from
    (qf, vf) at t = 0 in which the shape moves with accelerations ``a_s`` + ``j_s`` t and the base
    freely (RK4, four steps each way: the torques tracking that motion take)."""
    s = links.shape_joints
    a_s, j_s = np.asarray(a_s, float), np.asarray(j_s, float)
    q0, v0 = np.asarray(qf, float), np.asarray(vf, float)

    def shape(t):
        return q0[s] + v0[s] * t + a_s * t * t / 2 + j_s * t**3 / 6, v0[s] + a_s * t + j_s * t * t / 2, a_s + j_s * t

    def accelerations(t, q, v):
        q, v = q.copy(), v.copy()
        q[s], v[s], a = shape(t)
        return flight_shape_torque(links, q, v, a)[1]

    def torque(t, q, v):
        q, v = q.copy(), v.copy()
        q[s], v[s], a = shape(t)
        return flight_shape_torque(links, q, v, a)[0]

    out = [None, torque(0.0, q0, v0), None]
    for k, sign in ((2, 1.0), (0, -1.0)):
        q, v, t, dt = q0.copy(), v0.copy(), 0.0, sign * h / 4
        for _ in range(4):
            k1v, k1a = v, accelerations(t, q, v)
            k2v, k2a = v + dt / 2 * k1a, accelerations(t + dt / 2, q + dt / 2 * k1v, v + dt / 2 * k1a)
            k3v, k3a = v + dt / 2 * k2a, accelerations(t + dt / 2, q + dt / 2 * k2v, v + dt / 2 * k2a)
            k4v, k4a = v + dt * k3a, accelerations(t + dt, q + dt * k3v, v + dt * k3a)
            q = q + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            v = v + dt / 6 * (k1a + 2 * k2a + 2 * k3a + k4a)
            t += dt
        out[k] = torque(t, q, v)
    return np.array(out)


def shape_effective_inertia(links: Biped, qf, vf, a_s) -> np.ndarray:
    """(m, m) [kg m^2] d tau / d a_s of the link robot's flight torque at (qf, vf) (exact: tau is
    linear in the shape's accelerations)."""
    tau0 = flight_shape_torque(links, qf, vf, a_s)[0]
    return np.column_stack([flight_shape_torque(links, qf, vf, a_s + e)[0] - tau0 for e in np.eye(len(a_s))])


def end_jerk_and_snap(links: Biped, qf, vf, a_s, tau_rate, tau_acceleration=None):
    """(jerk (m,) [rad/s^3], snap (m,) [rad/s^4] or None): the shape's third and fourth derivatives
    that give the link robot's flight torque the rate ``tau_rate`` [N m/s] (and the second
    derivative ``tau_acceleration`` [N m/s^2]) at (qf, vf) with shape accelerations ``a_s``:
    tau' = c1 + M_eff s''' and tau'' = c2(s''') + M_eff s'''' (M_eff:
    :func:`shape_effective_inertia`; c1, c2: central differences along :func:`shape_flow_torques`)."""
    M_eff = shape_effective_inertia(links, qf, vf, a_s)
    h = FLOW_STEP
    zero = np.zeros_like(np.asarray(a_s, float))
    low, _, high = shape_flow_torques(links, qf, vf, a_s, zero, h)
    jerk = np.linalg.solve(M_eff, np.asarray(tau_rate, float) - (high - low) / (2 * h))
    if tau_acceleration is None:
        return jerk, None
    low, mid, high = shape_flow_torques(links, qf, vf, a_s, jerk, h)
    c2 = (high - 2 * mid + low) / (h * h)
    return jerk, np.linalg.solve(M_eff, np.asarray(tau_acceleration, float) - c2)


@dataclass
class EndJerks:
    """The third and fourth derivatives a series robot's flight plan takes at its ends
    (:func:`~biped_slip.running.planning.plan_flight`'s ``end_jerks``): at the plan's start the
    springs' torque rate and second derivative there (``start_rate``, ``start_acceleration``: the
    motors' state and accelerations then), at touchdown the next stance's (its pass one from the
    planned touchdown state, kept as :attr:`next_plan`). So theta* is twice differentiable across
    both switches: the motor's state continuous, its torque too (but for the touchdown impact).
    ``slip``: the next stance's SLIP, or a function of the planned touchdown state (q_t, qd_t)
    (paper coordinates of the link robot) that gives it. ``snaps`` False: only the jerks (theta*
    once differentiable, the motor torque jumps at the switches)."""

    parts: SeriesParts
    slip: object  # SlipParams, or (q_t, qd_t) -> SlipParams
    start_rate: np.ndarray  # [N m/s] the spring torques' rate at the plan's start, on the flight shape
    start_acceleration: np.ndarray  # [N m/s^2] their second derivative there
    qf: np.ndarray
    vf: np.ndarray
    af: np.ndarray  # the link robot's flight qdd at the plan's start
    snaps: bool = True
    next_plan: MotorPlan | None = None

    def __call__(self, q_t, qd_t):
        L = self.parts.links
        s = L.shape_joints
        acc0 = self.start_acceleration if self.snaps else None
        j0, s0 = end_jerk_and_snap(L, self.qf, self.vf, self.af[s], self.start_rate, acc0)
        # the touchdown state in the flight's labels, on the flight model (base orientation and rates)
        slip = self.slip(q_t, qd_t) if callable(self.slip) else self.slip
        a_t = touchdown_accelerations(L, slip, q_t, qd_t)
        q_old, qd_old = L.relabel(q_t), L.relabel(qd_t)
        a_old = L.T @ L.relabel(L.T_inv @ a_t)
        qf1, vf1 = L.stance_to_flight(L.T @ q_old, L.T @ qd_old)
        af1 = L.stance_to_flight(L.T @ q_old, a_old)[1]
        self.next_plan = plan_motor_angles(
            self.parts.robot, slip, *L.to_pinocchio(q_t, qd_t), STANCE_PLAN_DURATION, side=self.parts.side
        )
        rate1 = self.parts.spring_torque_derivative_in_flight_labels(self.next_plan, 0.0, 1, relabelled=True)
        acc1 = self.parts.spring_torque_derivative_in_flight_labels(self.next_plan, 0.0, 2, relabelled=True)
        j1, s1 = end_jerk_and_snap(L, qf1, vf1, af1[s], rate1, acc1 if self.snaps else None)
        snaps = np.array([s0, s1]) if self.snaps else None
        return np.array([j0, j1]), snaps
