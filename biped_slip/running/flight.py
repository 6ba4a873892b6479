"""The flight of a step: passive (motors off, the paper's step) or planned and tracked (running).

A planned flight (:class:`PlannedFlight`) follows its plan until the planned touchdown (or the
swing foot's contact); a foot still above the ground then flies on until it touches, under the late
law. From ``plan.guide_foot_from`` of the flight on, the landing foot may be guided along its
predicted world path (``plan.guide_foot``); the landing's decisions are
:mod:`biped_slip.running.landing`'s. A flight is a list of pieces
(:class:`~biped_slip.sim.flight.FlightSolution`), each with its law.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..control.plant import MotorsOff
from ..control.prediction import predict_foot_position
from ..control.tracking import ShapeTracking
from ..errors import SlipFallError
from ..robot.model import Biped
from ..sim.flight import simulate_robot_flight
from ..sim.touchdown import landing_foot_state
from ..template.coordinates import polar_to_cartesian
from ..terrain.ground import FLAT, Ground
from ..terrain.pushes import pushed_velocity
from .controller import Controller
from .landing import aim, ballistic, com_state, guided_law, late_law, should_guide, tripped
from .planning import FlightPlan, plan_controller_flight
from .stance import StanceOutcome
from .state import StepState
from .summary import limit_quantities, peaks, work

#: How a flight ended when the landing foot touched the ground.
LANDED = ("robot_touchdown", "landing_foot_late")


@dataclass
class FlightOutcome:
    """One flight: its pieces and their laws, how it ended, the plan (None for a passive flight),
    the samples (world frame), the SLIP's track and the summary fields of the flight."""

    pieces: list
    laws: list
    end: str
    plan: FlightPlan | None
    samples: dict = field(default_factory=dict)
    slip_track: dict = field(default_factory=dict)
    quantities: dict = field(default_factory=dict)

    @property
    def landed(self) -> bool:
        return self.end in LANDED

    @property
    def final_state(self):
        """The flight model's (q, v) at the flight's end."""
        y, nf = self.pieces[-1].y, (self.pieces[-1].y.shape[0] - 4) // 2
        return y[:nf, -1], y[nf : 2 * nf, -1]


def simulate_flight(
    robot: Biped,
    controller: Controller,
    stance: StanceOutcome,
    state: StepState,
    ground: Ground = FLAT,
    pushes=(),
    planned: type | None = None,
) -> FlightOutcome:
    """The flight after ``stance`` took off (stance foot at ``state.foot``) over the world's
    ``ground``. A controller with a terrain policy plans its landing on the ground it stands on
    (it is blind to any other) at the angle the policy chooses. A push (``pushes``, run times)
    during a planned flight changes the robot's velocity; the controller, which measures its
    state, plans the rest of the flight anew from there. ``planned``: the planned flight's class
    (default :class:`PlannedFlight`; a series robot's is
    :class:`~biped_slip.running.series.flight.SeriesFlight`)."""
    n, st = robot.n, stance.solution
    qe, ve = st.y[:n, -1], st.y[n : 2 * n, -1]
    qf0, vf0 = robot.stance_to_flight(qe, ve, state.foot, (0.0, 0.0))
    t0 = float(st.t[-1])
    slip = controller.slip
    # the SLIP's flight starts at its own take-off; bring it to the robot's take-off time
    slip_c = ballistic(polar_to_cartesian(*st.slip_takeoff_state), t0 - st.slip_takeoff_time, slip.gravity)
    slip_c[:2] += state.foot
    if controller.flight == "passive":
        fl = simulate_robot_flight(
            robot, qf0, vf0, slip_c, slip, controller.touchdown_angle, controller.plan.simulation, t0=t0, record=True
        )
        out = FlightOutcome([fl], [fl_law(robot)], fl.end, None)
    else:
        a_takeoff = robot.stance_to_flight(qe, stance.final_accelerations)[1]  # the stance's, at take-off
        planned = planned or PlannedFlight
        out = planned(robot, controller, state, ground, pushes).fly(qf0, vf0, a_takeoff, slip_c, t0)
        if out.landed and not ground.flat and tripped(robot, out.pieces[-1].y[:, -1], ground):
            out.end = "landing_foot_tripped"
    _outputs(robot, controller, out, state, t0, ground)
    return out


def fl_law(robot: Biped):
    """The passive flight's law (motors off), as :func:`simulate_robot_flight` builds it."""
    return MotorsOff(robot.flight_model, robot.flight_springs.torque, robot.n_motors)


@dataclass
class _Pushed:
    """Where a push ended a flight piece: the flight state ``y``, the time ``t`` [s] and the law."""

    y: np.ndarray
    t: float
    law: object


class PlannedFlight:
    """One planned flight of ``robot`` under ``controller`` from a step's take-off, over ``ground``,
    in pieces (each a :class:`~biped_slip.sim.flight.FlightSolution`, kept with its law in
    :attr:`pieces` and :attr:`laws`): until ``plan.guide_foot_from`` of the plan, guided or not from
    there to the planned touchdown, then, while the foot is still up, the late law
    (:func:`~biped_slip.running.landing.late_law`). A push (``pushes``, run times) ends the piece it
    falls in, and the rest of the flight is planned anew from the pushed state."""

    def __init__(self, robot: Biped, controller: Controller, state: StepState, ground: Ground, pushes=()):
        self.robot, self.controller, self.state, self.ground = robot, controller, state, ground
        self.pushes = tuple(pushes)
        self.pieces: list = []
        self.laws: list = []
        self.felt: list = []
        self.nf = robot.flight_model.nv

    def fly(self, qf, vf, a, slip_c, t0: float) -> FlightOutcome:
        """The flight from the flight model's (qf, vf) at ``t0`` [s, step time], its accelerations
        ``a`` there (the plan's start) and the SLIP beside at ``slip_c`` [x, y, vx, vy]."""
        robot, controller, state = self.robot, self.controller, self.state
        pending = [p for p in self.pushes if p.time >= state.time + t0]
        hip = robot.frame_id("hip_mass", flight=True)
        while True:
            target = aim(controller, *self.model_state(qf, vf), state.foot_y)
            try:
                plan = self.plan(qf, vf, a, target)
            except SlipFallError:
                return FlightOutcome(
                    self.pieces, self.laws, "no_flight", None, quantities={"pushes_felt": tuple(self.felt)}
                )
            stop = pending[0].time - state.time if pending else None
            out = self._fly_plan(plan, qf, vf, slip_c, t0, target, stop)
            if isinstance(out, FlightOutcome):
                out.quantities["touchdown_angle"] = target[0]
                out.quantities["pushes_felt"] = tuple(self.felt)
                return out
            push = pending.pop(0)
            q, v = out.y[: self.nf], out.y[self.nf : 2 * self.nf]
            a = np.asarray(out.law(q, v, out.t), float)  # the accelerations the new plan starts from (robot's)
            vf = pushed_velocity(robot.flight_model, q, v, hip, push.impulse)
            qf, t0 = q, out.t
            slip_c = com_state(robot, qf, vf)  # the SLIP beside flies on from the measured CoM
            self.felt.append(push.impulse)

    # ------------------------------------------------------------------ what a robot kind changes
    def model_state(self, q, v):
        """The controller's model's flight (q, v) of the robot's (the same coordinates here)."""
        return q, v

    def plan(self, qf, vf, a, target) -> FlightPlan:
        """The flight plan from the robot's flight state (qf, vf) with accelerations ``a`` (the
        robot's flight model's qdd) toward ``target`` (:func:`~biped_slip.running.landing.aim`'s)."""
        return plan_controller_flight(self.controller, qf, vf, a, *target)

    def tracking(self, plan: FlightPlan, qf, vf, t0: float):
        """(the law on the robot that flies ``plan`` from (qf, vf) at ``t0`` [s], the model's
        accelerations it commands at (q, v, t): a callable)."""
        p = self.controller.plan
        tracking = ShapeTracking(self.controller.model, plan.shape, t0, p.shape_frequency, p.shape_damping)
        return self.controller.on_robot(self.robot, tracking), tracking

    def model_accelerations(self, law, q, v, t: float):
        """The controller's model's qdd that ``law`` (on the robot) gives at the robot's (q, v, t)."""
        return np.asarray(law(q, v, t), float)

    def on_robot(self, law):
        """A law on the controller's model's flight as the law that acts on the robot."""
        return self.controller.on_robot(self.robot, law)

    def late(self, plan: FlightPlan, y, t: float, t0: float, law, target, guided: bool):
        """The law on the robot for a landing foot still above the ground at the planned touchdown
        (time ``t`` [s], robot flight state ``y``; ``law`` flew it there, ``guided`` or not):
        :func:`~biped_slip.running.landing.late_law`'s."""
        nf = self.nf
        q, v = self.model_state(y[:nf], y[nf : 2 * nf])
        now = _Commanded(law, self.model_accelerations(law, y[:nf], y[nf : 2 * nf], t))
        late = late_law(self.controller, plan, np.concatenate([q, v]), t, t0, now, target[0], guided)
        return law if late is now else self.on_robot(late)

    # ------------------------------------------------------------------ pieces
    def _piece(self, y, t: float, law, target, t_end=None, stop=None, margin=None):
        """Fly one piece from (y, t) under ``law`` until ``t_end`` [s] or an event, or until the
        push at ``stop`` [s] where it falls inside; returns (state, time, end, whether the push
        ended it)."""
        p, nf = self.controller.plan, self.nf
        pushed = stop is not None and t <= stop and (t_end is None or stop < t_end)
        fl = simulate_robot_flight(
            self.robot,
            y[:nf],
            y[nf : 2 * nf],
            y[2 * nf :],
            self.controller.slip,
            target[0],
            p.simulation,
            t,
            law,
            t_end=stop if pushed else t_end,
            trailing_foot_terminal=True,
            touchdown_margin=p.contact_tolerance if margin is None else margin,
            record=True,
            complete_slip=False,  # the run reads the SLIP from the pieces' states: none flies on alone
            ground=self.ground,
            slip_ground=target[2],
        )
        self.pieces.append(fl)
        self.laws.append(law)
        return fl.y[:, -1], float(fl.t[-1]), fl.end, pushed and fl.end == "planned_touchdown"

    def _fly_plan(self, plan: FlightPlan, qf, vf, slip_c, t0: float, target, stop):
        """The outcome of the planned flight, or :class:`_Pushed` where the push at ``stop`` [s]
        ended it first."""
        robot, controller = self.robot, self.controller
        p, model, nf = controller.plan, controller.model, self.nf
        law, commanded = self.tracking(plan, qf, vf, t0)
        qf_m, vf_m = self.model_state(qf, vf)
        t_plan = t0 + plan.duration
        guidance = {"foot_path_offset": None, "foot_path_deviation": None, "foot_guided": False}
        y, t = np.concatenate([qf, vf, slip_c]), t0
        check = None if p.guide_foot == "never" else p.guide_foot_from * plan.duration
        for t_end in (t_plan,) if check is None else (t0 + check, t_plan):
            y, t, end, pushed = self._piece(y, t, law, target, t_end, stop)
            if pushed:
                return _Pushed(y, t, law)
            if end != "planned_touchdown":
                return FlightOutcome(self.pieces, self.laws, end, plan, quantities=guidance)
            if t_end != t_plan:  # from here the landing foot may follow its predicted world path
                foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
                offset = foot - predict_foot_position(model, plan.shape, qf_m, vf_m, check)
                guide = should_guide(p.guide_foot, offset, p.guide_foot_tolerance)
                guidance.update(
                    foot_path_offset=tuple(offset.tolist()),
                    foot_path_deviation=float(np.linalg.norm(offset)),
                    foot_guided=bool(guide),
                )
                if guide:
                    q, v = self.model_state(y[:nf], y[nf : 2 * nf])
                    qdd = commanded(y[:nf], y[nf : 2 * nf], t)
                    guided = guided_law(controller, plan.shape, qf_m, vf_m, check, t, t0, q, v, qdd)
                    law = self.on_robot(guided)
        foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
        if foot[1] - self.ground.height(foot[0]) <= p.contact_tolerance:
            return FlightOutcome(self.pieces, self.laws, "robot_touchdown", plan, quantities=guidance)
        # late: the late law flies on until any contact lands the foot
        law = self.late(plan, y, t, t0, law, target, guidance["foot_guided"])
        y, t, more, pushed = self._piece(y, t, law, target, stop=stop, margin=0.0)
        if pushed:
            return _Pushed(y, t, law)
        end = "landing_foot_late" if more == "robot_touchdown" else more
        return FlightOutcome(self.pieces, self.laws, end, plan, quantities=guidance)


class _Commanded:
    """The law that flew a piece, as the late law reads it: its model's accelerations at the
    piece's end, whatever (q, v, t) it is asked at (the late law anchors there)."""

    def __init__(self, law, a):
        self.law, self.a = law, np.asarray(a, float)

    def __call__(self, q, v, t: float = 0.0):
        return self.a


def _outputs(
    robot: Biped, controller: Controller, out: FlightOutcome, state: StepState, t0: float, ground: Ground = FLAT
) -> None:
    """The flight's samples (world frame), its SLIP track and its summary fields, into ``out``."""
    nf = robot.flight_model.nv
    mdl, dat = robot.flight_model, robot.flight_model.createData()
    rows = {k: [] for k in ("t", "u", "com", "com_velocity", "stance_foot", "q", "qd", "slip")}
    for j, (piece, law) in enumerate(zip(out.pieces, out.laws)):
        for i in range(0 if j == 0 else 1, piece.t.size):  # a piece's first sample is the last one's end
            qi, vi, ti = piece.y[:nf, i], piece.y[nf : 2 * nf, i], float(piece.t[i])
            u_i = piece.u(i)
            if u_i is None:  # an event's interpolated state: evaluate the law there
                law(qi, vi, ti)
                u_i = np.array(law.u, float)
            pin.centerOfMass(mdl, dat, qi, vi)
            foot, _, qp_i, qdp_i = robot.flight_to_paper(qi, vi)
            for k, val in (
                ("t", ti),
                ("u", u_i),
                ("com", dat.com[0][:2].copy()),
                ("com_velocity", dat.vcom[0][:2].copy()),
                ("stance_foot", foot),
                ("q", qp_i),
                ("qd", qdp_i),
                ("slip", piece.y[2 * nf :, i]),
            ):
                rows[k].append(val)
    tf = np.array(rows["t"])
    K = tf.size
    u = np.array(rows["u"]).reshape(K, robot.n_motors)
    V = np.array(
        [piece.y[nf : 2 * nf, i] for j, piece in enumerate(out.pieces) for i in range(0 if j == 0 else 1, piece.t.size)]
    )
    omega = V @ robot.flight_B if K else np.zeros((0, robot.n_motors))
    power = u * omega
    com, comv, foot = (np.array(rows[k]).reshape(K, 2) for k in ("com", "com_velocity", "stance_foot"))
    slip = np.array(rows["slip"]).reshape(K, 4)
    out.samples = {
        "t": state.time + tf,
        "phase": np.ones(K, np.int8),
        "step": np.full(K, state.index),
        "q": np.array(rows["q"]).reshape(K, robot.n),
        "qd": np.array(rows["qd"]).reshape(K, robot.n),
        "u": u,
        "power": power,
        "grf": np.zeros((K, 2)),
        "com": com,
        "com_velocity": comv,
        "stance_foot": foot,
        "slip_com": slip[:, :2],
        "rotor_speed": omega,
    }
    _slip_flight_track(controller, out, state)
    if not K:
        return
    peak_u, peak_p = peaks(u, power)
    pos, neg = work(tf, power)
    gears = np.array([m.gear_ratio for m in robot.motors])
    plan = out.plan
    c0, v0 = com[0], comv[0]
    g = controller.slip.gravity
    rise = max(v0[1], 0.0) / g  # [s] to the apex
    apex_ground = ground.height(float(c0[0] + v0[0] * rise))
    out.quantities.update(
        {
            "flight_end": out.end,
            "flight_time": float(tf[-1] - t0),
            "planned_flight_time": None if plan is None else plan.duration,
            "apex_height": float(c0[1] + max(v0[1], 0.0) ** 2 / (2 * g)) - apex_ground,
            "apex_speed": float(v0[0]),
            "orientation_miss": None if plan is None else plan.orientation_miss,
            "plan_bump": None if plan is None else float(np.max(np.abs(plan.shape.bump))),
            "swing_fold": None if plan is None else plan.swing_fold,
            "swing_shaped": None if plan is None else plan.swing_shaped,
            "peak_torque_flight": peak_u,
            "peak_power_flight": peak_p,
            "peak_joint_torque_flight": tuple(float(x) for x in np.max(np.abs(u * gears), axis=0)),
            "positive_work_flight": pos,
            "negative_work_flight": neg,
            "min_trailing_foot_height": float(np.min(foot[:, 1]) - state.foot_y),
            "spring_deflection_peak_flight": _deflection_peak(robot, out),
            **limit_quantities(robot.motor_limits, tf, u, omega, "flight"),
        }
    )


def _deflection_peak(robot: Biped, out: FlightOutcome):
    """(ns,) the largest spring deflection [rad] over the flight's samples (None: no springs)."""
    sp = robot.flight_springs
    if not sp.k.size:
        return None
    nq = robot.flight_model.nq
    peak = np.zeros(sp.k.size)
    for piece in out.pieces:
        for i in range(piece.t.size):
            peak = np.maximum(peak, np.abs(sp.deflection(piece.y[:nq, i])))
    return tuple(float(x) for x in peak)


def _slip_flight_track(controller: Controller, out: FlightOutcome, state: StepState) -> None:
    """The SLIP's flight track: what was integrated beside the robot, and, for a passive flight,
    its continuation alone to its own touchdown (the pieces' ``slip_t``, ``slip_y``)."""
    if not out.pieces:
        out.slip_track = {}
        return
    ts, ys = [], []
    for piece in out.pieces:  # each piece's first sample is the end of what came before it
        ts.append(piece.slip_t[1:])
        ys.append(piece.slip_y[:, 1:].T)
    t, xy = np.concatenate(ts), np.vstack(ys)
    # the SLIP's leg, held at the touchdown angle, hangs from its CoM in flight
    alpha = controller.touchdown_angle
    leg = np.array([np.sin(alpha), -np.cos(alpha)]) * controller.slip.leg_length
    out.slip_track = {
        "slip_t": state.time + t,
        "slip": xy,
        "slip_foot": xy[:, :2] + leg,
        "slip_phase": np.ones(t.size, np.int8),
    }
