"""The series-elastic robot synchronized after all: a dynamic extension of the paper's law.

With springs in series, B' = J M^-1 B = 0: the motor torque reaches the CoM only two derivatives
later, through the springs (relative degree 4, the flexible-joint problem). The link side, with
the spring torques tau_s as its inputs, is the no-spring robot without rotor inertia: the paper's
law gives the spring torques tau_s* that synchronize it. The motor output angles must then be

    theta* = link angle + free angle + K^-1 tau_s*          (each spring, its joint's sense)

and the motors, with their reflected inertia Ir Kg^2, make theta follow theta* by computed torque
with theta*'' as feed-forward and PD feedback on theta - theta*.

The derivatives of theta* come from a two-pass scheme: :func:`plan_motor_angles` integrates the
link model's synchronized stance (the paper's law, rtol = atol = 1e-12) from the link state,
samples theta* along it every ``duration / samples`` seconds and interpolates it with a degree-7
spline, whose first two derivatives give theta*' and theta*''. The samples are exact to the
integration tolerance, so theta*'' is accurate to about 1e-7 of its size (the test compares it with
central differences of theta* along the reference flow), and the simulated series robot
reaches the same numbers as an exact law would: sync error and take-off time at the rounding
level, the link motion equal to the no-spring robot's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.interpolate import BSpline, make_interp_spline

from ..defaults import MOTOR_DAMPING, MOTOR_FREQUENCY
from ..errors import ParameterError, SimulationError
from ..robot.actuators import actuation_matrix, clip_to_bounds, clipping_limits
from ..robot.dynamics import actuated_rows_torque, minv_and_bias
from ..robot.model import Biped
from ..template.slip import SlipParams
from .pinv import SynchronizationLaw
from .plant import CoMFromLastEvaluation

#: [s] the shortest link plan kept where the law breaks down: less, and the plan is an error.
MIN_PLAN_DURATION = 1e-3


def link_model(biped: Biped) -> tuple[pin.Model, np.ndarray]:
    """The series robot's link side alone: its model with the (massless) motor output shafts
    locked, no armature on the links, and the actuation (nv, 3) of a motor on each link joint
    with the same gear ratio and sense. Returns (model, B)."""
    if not biped.is_series:
        raise ParameterError(
            f"the dynamic-extension law needs springs in series with the motors; the "
            f"{biped.variant} robot has none (use the paper's law: --law paper)"
        )
    model = biped.model
    motors = [model.getJointId(j) for j in biped.motor_joints]
    links = pin.buildReducedModel(model, motors, pin.neutral(model))
    links.gravity.linear = model.gravity.linear
    links.armature = np.zeros(links.nv)
    # each motor acts, through its spring, on the spring's link joint: same gear ratio and sense
    link_of = {s.motor_joint: s.joint for s in biped.description.springs}
    joints = [link_of[m.joint] for m in biped.motors]
    return links, actuation_matrix(
        links, joints, [m.gear_ratio for m in biped.motors], [biped.joint_sense(j) for j in joints]
    )


@dataclass(frozen=True)
class TorqueBlend:
    """A spring torque offset [N m] (spring order) and its rate [N m/s] at t = 0, carried to zero
    in ``duration`` [s] by a quintic (no second derivative at either end): what a stance that
    starts off its law's spring torques adds to them while the motors get there."""

    value: np.ndarray
    rate: np.ndarray
    duration: float

    def __post_init__(self):
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"torque blend duration = {self.duration!r} s: it must be finite and > 0")

    def __call__(self, t: float):
        """(E, E', E'') [N m, N m/s, N m/s^2] at ``t`` [s]."""
        T = self.duration
        value, rate = np.asarray(self.value, float), np.asarray(self.rate, float)
        if t >= T:
            z = np.zeros_like(value)
            return z, z, z
        x = max(t, 0.0) / T
        # s(x) = 1 - 10 x^3 + 15 x^4 - 6 x^5 carries the value, r(x) = x - 6 x^3 + 8 x^4 - 3 x^5 the rate
        s, ds, dds = (
            1 - 10 * x**3 + 15 * x**4 - 6 * x**5,
            -30 * x**2 + 60 * x**3 - 30 * x**4,
            -60 * x + 180 * x**2 - 120 * x**3,
        )
        r, dr, ddr = (
            x - 6 * x**3 + 8 * x**4 - 3 * x**5,
            1 - 18 * x**2 + 32 * x**3 - 15 * x**4,
            -36 * x + 96 * x**2 - 60 * x**3,
        )
        e1 = rate * T
        return value * s + e1 * r, (value * ds + e1 * dr) / T, (value * dds + e1 * ddr) / (T * T)


@dataclass(frozen=True)
class MotorPlan:
    """theta*(t) of the three motor output joints (Pinocchio angles, ordered as the springs) on
    [0, duration] [s], with the link reference it was planned on."""

    duration: float
    spline: BSpline  # theta* (3 columns)
    velocity: BSpline  # its derivative
    acceleration: BSpline  # its second derivative
    reference: object  # dense solution of the link model's synchronized stance: t -> [q (4), v (4)]
    spring_torque: BSpline  # tau_s* [N m] on the link joints, per spring (the blend included)
    blend: TorqueBlend | None = None  # the offset added to the law's torques (None: none)

    def __call__(self, t: float):
        t = min(max(t, 0.0), self.duration)
        return self.spline(t), self.velocity(t), self.acceleration(t)


@dataclass(frozen=True)
class LinkSide:
    """A series robot's link side as a model of its own: the Pinocchio stance model of the links
    (no motor shafts, no armature), the actuation B (nv, ns) of a motor on each spring's link joint
    with the same gear ratio and sense, each spring's link joint's index in its q (= v: revolute
    joints), and the series robot's stance q (= v) rows of its q, in order."""

    model: pin.Model
    B: np.ndarray
    spring_link_q: np.ndarray
    rows: np.ndarray

    @classmethod
    def of(cls, biped: Biped) -> "LinkSide":
        """The series robot ``biped``'s link side, reduced from its own model (:func:`link_model`)."""
        links, B = link_model(biped)
        return cls.on(biped, links, B)

    @classmethod
    def on(cls, biped: Biped, links: pin.Model, B: np.ndarray) -> "LinkSide":
        """The series robot ``biped``'s link side as the model ``links`` with actuation ``B``."""
        index = {links.names[j]: links.joints[j].idx_q for j in range(1, links.njoints)}
        springs = biped.springs
        spring_rows = [index[biped.model.names[_joint_of_q(biped.model, lq)]] for lq in springs.link_q]
        m = biped.model
        rows = [m.joints[m.getJointId(links.names[j])].idx_q for j in range(1, links.njoints)]
        if links.nq != links.nv or len(rows) != links.nq:
            raise ParameterError("a series robot's link side must be revolute joints, each one of the robot's")
        return cls(links, B, np.array(spring_rows, int), np.array(rows, int))


def plan_motor_angles(
    biped: Biped,
    slip: SlipParams,
    q_link,
    v_link,
    duration: float,
    samples: int = 2001,
    side: LinkSide | None = None,
    blend: TorqueBlend | None = None,
) -> MotorPlan:
    """Pass one: the link side synchronized by the paper's law from (q_link, v_link) (the link
    model's Pinocchio coordinates), and theta* along it; with ``blend``, the spring torques are the
    law's plus the blend's offset (a stance that starts off the law's torques).

    duration : [s] long enough to cover the stance (the law stays defined past the take-off; where
    it breaks down first, the plan ends there, and a stance that outlasts it keeps theta* at its end).
    side : the link side (:class:`LinkSide`; default: reduced from ``biped``'s own model).
    """
    side = LinkSide.of(biped) if side is None else side
    links, B = side.model, side.B
    law = SynchronizationLaw(links, links.createData(), B, None, slip)
    n = links.nv
    data = links.createData()
    spring_link = side.spring_link_q

    def rhs(t, z):
        qdd = law(z[:n], z[n:], t)
        if blend is not None:
            tau = B @ law.u
            tau[spring_link] += blend(t)[0]
            qdd = pin.aba(links, data, z[:n], z[n:], tau)
        return np.concatenate([z[n:], qdd])

    sol = solve_ivp(
        rhs, (0.0, duration), np.concatenate([q_link, v_link]), method="RK45", rtol=1e-12, atol=1e-12, dense_output=True
    )
    if not sol.success:  # the law broke down (past the take-off, as a rule): the plan ends there
        if sol.t[-1] < MIN_PLAN_DURATION:
            raise SimulationError(f"the link plan could not be integrated past {sol.t[-1]:.2e} s: {sol.message}")
        duration = float(sol.t[-1])
    grid = np.linspace(0.0, duration, samples)
    springs = biped.springs
    ns = len(biped.springs.k)
    theta, torque = np.empty((samples, ns)), np.empty((samples, ns))
    for i, t in enumerate(grid):
        z = sol.sol(t)
        law(z[:n], z[n:], t)
        tau = B @ law.u  # the spring torques' generalized forces on the link joints
        torque[i] = tau[spring_link] + (0.0 if blend is None else blend(t)[0])
        theta[i] = z[spring_link] + springs.free + torque[i] / springs.k
    spline = make_interp_spline(grid, theta, k=7)
    return MotorPlan(
        duration,
        spline,
        spline.derivative(1),
        spline.derivative(2),
        sol.sol,
        make_interp_spline(grid, torque, k=7),
        blend,
    )


def _joint_of_q(model: pin.Model, idx_q: int) -> int:
    return next(j for j in range(1, model.njoints) if model.joints[j].idx_q == idx_q)


class SeriesTracking(CoMFromLastEvaluation):
    """Pass two, a :class:`~biped_slip.control.ControlLaw` on the series stance model (or, with
    ``flight``, on its flight model): the motor output angles follow the plan theta*(t - ``t0``)
    by computed torque (the link rows carry no motor torque), with PD feedback (``frequency``
    [rad/s], ``damping``) on theta - theta*. A robot with motor limits has its torques clipped to
    the bounds at the rotor speeds (a motor can give no more); the springs then carry what the
    motors gave, and the link side departs from the plan."""

    condition = 1.0  # the motors' input map (Ir Kg^2 on each shaft) is never singular

    def __init__(
        self,
        biped: Biped,
        plan: MotorPlan,
        frequency: float = MOTOR_FREQUENCY,
        damping: float = MOTOR_DAMPING,
        flight: bool = False,
        t0: float = 0.0,
    ):
        if not (np.isfinite(frequency) and frequency >= 0 and np.isfinite(damping) and damping >= 0):
            raise ParameterError(f"motor feedback {frequency} rad/s, damping {damping}: both must be finite and >= 0")
        self.biped, self.plan, self.t0 = biped, plan, float(t0)
        self.model = biped.flight_model if flight else biped.model
        self.data = self.model.createData()
        springs = biped.flight_springs if flight else biped.springs
        self.passive = springs.torque
        self.m_q, self.m_v = springs.motor_q, springs.motor_v
        B = biped.flight_B if flight else biped.B
        self.B, self.Bm = B, B[self.m_v]
        self.Bm_inv = np.linalg.inv(self.Bm)
        self.kp, self.kd = frequency**2, 2.0 * damping * frequency
        self.u = np.zeros(biped.n_motors)
        self.qdd = np.zeros(self.model.nv)
        self._state = None
        self.limits = clipping_limits(biped.motor_limits)
        self.saturated = [False] * biped.n_motors

    def __call__(self, q, v, t: float = 0.0) -> np.ndarray:
        m, d = self.model, self.data
        th, thd, thdd = self.plan(t - self.t0)
        a_m = thdd + self.kp * (th - q[self.m_q]) + self.kd * (thd - v[self.m_v])
        Minv, Minv_h = minv_and_bias(m, d, q, v, self.passive)
        tau_m, self.qdd = actuated_rows_torque(Minv, Minv_h, self.m_v, a_m)
        self.u = self.Bm_inv @ tau_m
        if self.limits:
            clipped, self.saturated = clip_to_bounds(self.limits, self.u.tolist(), (self.B.T @ v).tolist())
            if any(self.saturated):
                self.u = np.array(clipped)
                self.qdd = Minv[:, self.m_v] @ (self.Bm @ self.u) - Minv_h
        self._state = (q, v)
        return self.qdd
