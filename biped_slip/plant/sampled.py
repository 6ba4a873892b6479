"""The running controller sampled at a fixed rate, on a plant: the tick loop.

At each tick (every 1 / ``control_rate`` s) the controller reads the plant's measurement (the
state rooted at its stance foot, the feet's contacts and forces), decides its phase from what a
robot can measure, computes the motor torques, and the plant holds them until the next tick:

* **stance** (foot f on the ground): the synchronization law (the paper's, or the QP, with the
  PD toward the SLIP beside the robot) at the measured state, the stance model rooted at the
  measured foot. The SLIP beside starts at the controller's estimate of the CoM state at the first
  stance tick and is integrated by the controller (its stance equations, exact between ticks).
* **take-off**: the first tick past :data:`TAKEOFF_GATE` of the SLIP's stance at which the plant
  reports the stance foot out of contact (a
  contact switch; a force threshold would switch too early: the stance law's last ticks, with the
  force a few newtons, still push, and the flight law's torques then press a foot that is still
  down). The flight is planned there, from the measured state, as a run plans it at its take-off.
* **flight**: the shape tracking of the plan at the measured state; past the plan's end, the
  landing foot lowered (as in a run).
* **touchdown**: the first tick at which the plant reports the other foot in contact (a contact
  switch: a foot landing at rest pushes with no force yet); the legs are relabelled and the next
  step's stance begins.

The result is a :class:`~biped_slip.running.result.Result` of the usual format, sampled at the
ticks (``u`` is the torque held from each tick on); each step adds ``foot_slip`` (how far the
measured stance foot travelled [m]), ``penetration_peak`` [m] and ``contact_force_peak`` [N].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pinocchio as pin

from ..control.orientation import flight_angular_momentum
from ..control.prediction import predict_foot_position
from ..control.tracking import ShapeTracking
from ..errors import ParameterError, SlipFallError
from ..robot.model import Biped
from ..running.controller import Controller
from ..running.landing import aim, guided_law, late_law, should_guide
from ..running.planning import plan_controller_flight
from ..running.stance import polar_state
from ..template.coordinates import polar_to_cartesian
from ..template.fixed_step import fixed_step_reference, fixed_step_stance
from ..terrain.ground import FLAT

#: The plants a sampled run can drive.
PLANTS = ("pinocchio", "mujoco")
#: How the controller chooses the torque it holds over a period: "midpoint" evaluates the law at
#: the state its model predicts half a period ahead (under the torques held so far), which makes
#: the hold's error second order in the period; "sample" evaluates it at the measured state (first
#: order: at 1 kHz a landing foot then arrives 0.4 mm high and 0.05 m/s off its plan).
HOLDS = ("midpoint", "sample")
#: [m/s] the guided landing foot reaches its touchdown point moving down at this speed. 0 (at
#: rest, as in the continuous run) by default: measured at 1 kHz on the rigid ground, 0.02 m/s
#: cuts the parallel robot's landing impulses from 1.5-1.9 to 0.5-0.8 N s but makes the
#: no-spring robot's foot bounce and chatter; 0.05 m/s makes both chatter.
LANDING_SPEED = 0.0
#: A stance foot out of contact before this fraction of the SLIP's stance has bounced, not taken
#: off (a contact estimate gated by the gait's phase, as robots' state machines gate theirs).
TAKEOFF_GATE = 0.5
#: A foot that took off and pushes again with more than this fraction of the weight has come
#: down again (1 %: 7.8 N for 80 kg).
CONTACT_FORCE_FRACTION = 0.01
#: [s] a phase that lasts longer than this has failed.
PHASE_TIME_LIMIT = 1.0


@dataclass
class _Step:
    """What the controller gathers over one step."""

    index: int
    foot: int
    t0: float
    foot_xy: np.ndarray
    q0: np.ndarray
    qd0: np.ndarray
    slip_start: np.ndarray
    slip_takeoff_time: float
    reference: Any
    rows: list = field(default_factory=list)
    takeoff_time: float | None = None
    plan_t0: float = math.nan  # [s] when the flight's plan starts (take-off, or the last push)
    alpha: float = math.nan  # [rad] the touchdown angle the flight is planned for
    pushes_felt: list = field(default_factory=list)  # [N s] the pushes the plant reported in this step
    plan: Any = None
    flight_start: tuple = ()
    rhs_evaluations: list = field(default_factory=list)  # the plant's count at the start, at the end
    angular_momentum: list = field(default_factory=list)  # H_G [kg m^2/s] at touchdown, take-off
    end: str = ""
    touchdown: dict = field(default_factory=dict)
    peaks: tuple = (None, None, None)


class SampledRun:
    """A run of ``robot`` (the plant's model) under ``controller`` sampled at ``control_rate`` Hz
    on ``plant`` (an :class:`~biped_slip.plant.own.OwnPlant` or a
    :class:`~biped_slip.plant.mujoco_world.MujocoPlant`, standing on foot 1)."""

    def __init__(
        self,
        robot: Biped,
        controller: Controller,
        plant,
        control_rate: float,
        hold: str = "midpoint",
        landing_speed: float = LANDING_SPEED,
        ground=None,
    ):
        #: the world's ground (the records' apex heights are above it; the controller is blind to it)
        self.ground = FLAT if ground is None else ground
        if not (math.isfinite(control_rate) and control_rate > 0):
            raise ParameterError(f"control rate {control_rate!r} Hz: it must be finite and > 0")
        if hold not in HOLDS:
            raise ParameterError(f"hold {hold!r}: one of {', '.join(HOLDS)}")
        self.robot, self.controller, self.plant = robot, controller, plant
        self.dt = 1.0 / control_rate
        self.hold = hold
        # Pinocchio workspaces of the stance and flight models, made once (not at every tick)
        self._data = {id(m): m.createData() for m in (robot.model, robot.flight_model)}
        if not (math.isfinite(landing_speed) and landing_speed >= 0.0):
            raise ParameterError(f"landing speed {landing_speed!r} m/s: it must be finite and >= 0")
        self.landing_speed = float(landing_speed)
        self.steps: list[_Step] = []
        self.weight = robot.total_mass * controller.slip.gravity
        self._law: Any = None
        self._on_slip: Any = None
        self._flight_law: Any = None
        self._lowering = self._guided = None
        self._foot_speed = math.nan
        self._u = np.zeros(robot.n_motors)

    # ------------------------------------------------------------------ the tick loop
    def run(self, steps: int, on_step=None) -> str:
        """Run until ``steps`` steps are complete or the robot falls; returns how it ended
        (``on_step()``, if given, after each step's touchdown)."""
        meas = self.plant.measure(1)
        self._start_stance(meas, 1, 0)
        phase = "stance"
        seen = 0
        while True:
            step = self.steps[-1]
            if self.plant.fallen:
                return self._fail(step, self.plant.fallen)
            pushed = [e.detail for e in self.plant.events[seen:] if e.name == "push"]
            seen = len(self.plant.events)
            if pushed:  # the robot measures its state: a push starts the stance anew or replans the flight
                step.pushes_felt += pushed
                if phase == "stance":
                    step.end = "push"
                    step.peaks = self.plant.take_peaks()
                    step.rhs_evaluations.append(self.plant.nfev)
                    self._start_stance(meas, step.foot, step.index + 1)
                    continue
                if self._plan_flight(meas, step) == "failed":
                    return step.end
            if phase == "stance":
                if not meas.contact[step.foot - 1] and self._stance_over(meas, step):
                    phase = self._start_flight(meas, step)
                    if phase == "failed":
                        return step.end
                    continue
                u = self._stance_torques(meas, step)
            else:
                other = 3 - step.foot
                if meas.contact[other - 1]:
                    step.end = "touchdown"
                    self._touchdown(meas, step)
                    if on_step is not None:
                        on_step()
                    if len(self.steps) >= steps:
                        return "completed"
                    meas = self.plant.measure(other)
                    self._start_stance(meas, other, step.index + 1)
                    phase = "stance"
                    continue
                if self._loaded(meas, step.foot) and meas.t - step.takeoff_time > 5 * self.dt:
                    return self._fail(step, "stance_foot_below_ground")
                u = self._flight_torques(meas, step)
            if meas.t - (step.t0 if phase == "stance" else step.takeoff_time) > PHASE_TIME_LIMIT:
                return self._fail(step, f"{phase}_time_limit")
            self._record(meas, step, u, 0 if phase == "stance" else 1)
            if not np.all(np.isfinite(u)):
                return self._fail(step, "non_finite_torque")
            self._u = u
            self.plant.advance(u, self.dt, step.foot)
            meas = self.plant.measure(step.foot)

    def _stance_over(self, meas, step: _Step) -> bool:
        """Whether a stance foot out of contact means take-off: only past
        :data:`TAKEOFF_GATE` of the SLIP's stance (earlier, the foot bounced on landing and the
        stance law presses it down again)."""
        t_slip = step.slip_takeoff_time if math.isfinite(step.slip_takeoff_time) else 0.0
        return meas.t - step.t0 >= TAKEOFF_GATE * t_slip

    def _loaded(self, meas, foot: int) -> bool:
        """Whether ``foot`` is in contact and its normal force above the threshold."""
        return bool(meas.contact[foot - 1]) and meas.force[foot - 1][1] > CONTACT_FORCE_FRACTION * self.weight

    def _fail(self, step: _Step, why: str) -> str:
        step.end = why
        step.peaks = self.plant.take_peaks()
        step.rhs_evaluations.append(self.plant.nfev)
        return why

    # ------------------------------------------------------------------ stance
    def _stance_coordinates(self, meas):
        foot, _, qs, vs = self.robot.flight_to_stance(meas.q, meas.v)
        return np.asarray(foot, float), qs, vs

    def _stuck(self, meas):
        """The measured state with the stance foot (the coordinates' root) stopped as a rigid
        impact would stop it (Pinocchio's impulse dynamics): a soft contact (MuJoCo's) spreads
        the landing's impact over the first ms of the stance, after the tick that saw the
        contact, so the SLIP, its H_G and energy targets start from the state that impact leads to."""
        m = self.robot.flight_model
        if float(np.linalg.norm(meas.v[:2])) <= 1e-9:
            return meas
        J = np.zeros((2, m.nv))
        J[0, 0] = J[1, 1] = 1.0  # the root's slides: the stance foot's velocity
        v = pin.impulseDynamics(m, self._data[id(m)], meas.q, meas.v, J, 0.0).copy()
        return replace(meas, v=v)

    def _start_stance(self, meas, foot: int, index: int) -> None:
        c = self.controller
        meas = self._stuck(meas)
        xy, qs, vs = self._stance_coordinates(meas)
        x0 = polar_state(c.model, qs, vs)
        # the SLIP touches down where the robot does: a foot that lands early (the CoM farther
        # than l0 from it) starts a SLIP whose rest length is that distance (else its leg would
        # pull on the ground and the law lift the foot off again) and decays back to l0
        # (SlipParams.rest_excess: a rest length kept long would take off long, with the extra
        # energy: in MuJoCo the apex then climbed 4 cm in 3 steps)
        H = flight_angular_momentum(self.robot, meas.q, meas.v)
        if c.policy is not None:  # the terrain policy's stance: rest length, H_G and energy back to the gait's
            slip = c.policy.stance_slip(c.slip, x0, H)
        else:
            excess = float(x0[0]) - c.slip.leg_length
            slip = replace(c.slip, rest_excess=excess) if excess > 0 else c.slip
        try:  # by RK4 at a fixed step (to 1e-8 of RK45's at rtol 1e-12, a test; 6 times faster)
            t_slip = fixed_step_stance(slip, x0).duration
        except SlipFallError:
            t_slip = math.nan
        reference = fixed_step_reference(slip, x0, duration=max(0.3, 3 * (t_slip if math.isfinite(t_slip) else 0.1)))
        q0, qd0 = self.robot.to_paper(qs, vs)
        self.steps.append(_Step(index, foot, meas.t, xy, q0, qd0, x0, t_slip, reference))
        self.steps[-1].angular_momentum.append(H)
        self._law, self._on_slip = c.stance_law(self.robot, slip=slip)
        self.plant.take_peaks()  # the step's peaks start here
        self.steps[-1].rhs_evaluations.append(self.plant.nfev)

    def _ahead(self, model, springs, B, q, v):
        """(q, v, h): the state ``model`` predicts h = half a period ahead under the held torques
        (h = 0 for the "sample" hold)."""
        if self.hold == "sample":
            return q, v, 0.0
        h = 0.5 * self.dt
        a = pin.aba(model, self._data[id(model)], q, v, springs.torque(q) + B @ self._u)
        return pin.integrate(model, q, v * h + 0.5 * a * h * h), v + a * h, h

    def _stance_torques(self, meas, step: _Step) -> np.ndarray:
        _, qs, vs = self._stance_coordinates(self._stuck(meas))
        r = self.robot
        qs, vs, h = self._ahead(r.model, r.springs, r.B, qs, vs)
        tau = meas.t + h - step.t0
        if self._on_slip is not None:
            self._on_slip(np.array(step.reference(tau), float))
        self._law(qs, vs, tau)
        return np.array(self._law.u, float)

    # ------------------------------------------------------------------ flight
    def _start_flight(self, meas, step: _Step) -> str:

        c, robot = self.controller, self.robot
        step.takeoff_time = meas.t
        step.angular_momentum.append(flight_angular_momentum(robot, meas.q, meas.v))
        if c.flight == "none":
            step.end = "takeoff"
            return "failed"
        return self._plan_flight(meas, step)

    def _plan_flight(self, meas, step: _Step) -> str:
        """Plan the flight from the measured state (at take-off, or anew after a push)."""
        c, robot = self.controller, self.robot
        m = robot.flight_model
        a = pin.aba(
            m, self._data[id(m)], meas.q, meas.v, robot.flight_springs.torque(meas.q) + robot.flight_B @ self._u
        )
        try:  # the policy's touchdown angle for the measured take-off, over the ground it stands on
            step.alpha, posture, height = aim(c, meas.q, meas.v, float(step.foot_xy[1]))
            step.plan = plan_controller_flight(c, meas.q, meas.v, a, step.alpha, posture, height)
        except SlipFallError:
            step.end = "no_flight"
            return "failed"
        p = c.plan
        self._flight_law = ShapeTracking(c.model, step.plan.shape, meas.t, p.shape_frequency, p.shape_damping)
        self._lowering = self._guided = None
        self._guide_decided = False
        step.flight_start = (np.array(meas.q, float), np.array(meas.v, float))
        step.plan_t0 = meas.t
        return "flight"

    def _flight_torques(self, meas, step: _Step) -> np.ndarray:
        c, r = self.controller, self.robot
        p, plan = c.plan, step.plan
        tau = meas.t - step.plan_t0
        if not self._guide_decided and p.guide_foot != "never" and tau >= p.guide_foot_from * plan.duration:
            self._guided = self._guide(meas, step, tau)
        law = self._guided or self._flight_law
        if tau > plan.duration:  # a late landing (a lower ground than planned on)
            if self._lowering is None:
                y = np.concatenate([meas.q, meas.v])
                self._lowering = late_law(c, plan, y, meas.t, step.plan_t0, law, step.alpha, self._guided is not None)
            law = self._lowering
        self._foot_speed = float(np.linalg.norm(self.plant.frames.other_foot(meas.q, meas.v)[1]))
        q, v, h = self._ahead(r.flight_model, r.flight_springs, r.flight_B, meas.q, meas.v)
        law(q, v, meas.t + h)
        return np.array(law.u, float)

    def _guide(self, meas, step: _Step, tau: float):
        """The guided law from this tick on, or None (:func:`~biped_slip.running.landing.should_guide`,
        decided once per flight, before the planned touchdown): the landing foot follows its
        predicted world path, anchored at the measured foot
        (:func:`~biped_slip.running.landing.guided_law`). Sampling leaves the foot a fraction of a
        mm off its plan, and a foot that approaches the ground tangentially turns that into ms of
        timing and an impact (the sampled plans' "auto" guidance is "always")."""
        c, p, plan = self.controller, self.controller.plan, step.plan
        if tau >= plan.duration:
            return None
        self._guide_decided = True
        qf, vf = step.flight_start
        if p.guide_foot in ("late", "off_path"):
            foot = self.plant.frames.other_foot(meas.q, meas.v)[0]
            offset = np.asarray(foot, float) - predict_foot_position(c.model, plan.shape, qf, vf, tau)
            if not should_guide(p.guide_foot, offset, p.guide_foot_tolerance):
                return None
        qdd = self._flight_law(meas.q, meas.v, meas.t)
        return guided_law(c, plan.shape, qf, vf, tau, meas.t, step.plan_t0, meas.q, meas.v, qdd, self.landing_speed)

    def _touchdown(self, meas, step: _Step) -> None:
        other_xy, _ = self.plant.frames.other_foot(meas.q, meas.v)
        # the first contact since take-off: its impulse and the foot's speed before it (the
        # plant's, or the foot's speed at the last flight tick); a bounce's re-contact adds to it
        impulse, speed, first = None, self._foot_speed, True
        for e in self.plant.events:
            if (
                e.name == "touchdown"
                and e.foot == 3 - step.foot
                and e.time > step.takeoff_time
                and e.detail is not None
            ):
                impulse = np.asarray(e.detail.impulse, float) + (0.0 if impulse is None else impulse)
                if first and e.detail.foot_velocity is not None:
                    speed = float(np.linalg.norm(e.detail.foot_velocity))
                first = False
        step.peaks = self.plant.take_peaks()
        step.rhs_evaluations.append(self.plant.nfev)
        step.touchdown = {
            "time": meas.t,
            "foot": np.asarray(other_xy, float),
            "foot_speed": speed,
            "impulse": impulse,
        }

    # ------------------------------------------------------------------ records
    def _record(self, meas, step: _Step, u, phase: int) -> None:
        robot = self.robot
        m = robot.flight_model
        d = self._data[id(m)]
        pin.centerOfMass(m, d, meas.q, meas.v)
        foot, _, qp, qdp = robot.flight_to_paper(meas.q, meas.v)
        tau = meas.t - step.t0
        x_ref = np.array(step.reference(tau), float)
        g = self.controller.slip.gravity
        if phase == 0 or not math.isfinite(step.slip_takeoff_time) or tau <= step.slip_takeoff_time:
            slip = polar_to_cartesian(*x_ref) + np.r_[step.foot_xy, 0.0, 0.0]
            slip_phase = 0
        else:  # the SLIP is ballistic after its own take-off
            x_to = np.array(step.reference(step.slip_takeoff_time), float)
            c = polar_to_cartesian(*x_to) + np.r_[step.foot_xy, 0.0, 0.0]
            s = tau - step.slip_takeoff_time
            slip = np.r_[c[:2] + c[2:] * s - np.array([0.0, 0.5 * g * s * s]), c[2], c[3] - g * s]
            slip_phase = 1
        omega = robot.flight_B.T @ meas.v
        step.rows.append(
            {
                "t": meas.t,
                "phase": phase,
                "step": step.index,
                "q": qp,
                "qd": qdp,
                "u": np.array(u, float),
                "power": np.array(u, float) * omega,
                "grf": np.array(meas.force[step.foot - 1], float) if phase == 0 else np.zeros(2),
                "com": d.com[0][:2].copy(),
                "com_velocity": d.vcom[0][:2].copy(),
                "stance_foot": np.asarray(foot, float),
                "slip_com": slip[:2],
                "slip": slip,
                "slip_phase": slip_phase,
                "rotor_speed": omega,
                "slip_state": x_ref,
                "penetration": float(np.max(meas.penetration)),
            }
        )
