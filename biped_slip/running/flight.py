"""The flight of a step: passive (motors off, the paper's step) or planned and tracked (running).

A planned flight follows its plan until the planned touchdown (or the swing foot's contact); a
foot still above the ground then flies on until it touches, lowered at
:data:`~biped_slip.defaults.LATE_DESCENT_SPEED`. From ``options.guide_foot_from`` of the flight on,
the landing foot may be guided along its predicted world path (``options.guide_foot``). A flight is
a list of pieces (:class:`~biped_slip.sim.flight.FlightSolution`), each with its law.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..control.flight import (
    FootGuidedTracking,
    ShapeTracking,
    predict_foot_path,
    predict_foot_position,
)
from ..control.plans import QuinticPlan
from ..control.reaching import ReachingTracking
from ..errors import SlipFallError
from ..model import Biped
from ..sim.flight import simulate_robot_flight
from ..sim.touchdown import landing_foot_state
from ..slip import flight_time_to_height, polar_to_cartesian
from ..terrain.ground import FLAT, Ground
from ..terrain.pushes import pushed_velocity
from .controller import Controller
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


def ballistic(state, dt: float, gravity: float) -> np.ndarray:
    """A CoM state [x, y, vx, vy] carried ``dt`` [s] along its parabola."""
    x, y, vx, vy = state
    return np.array([x + vx * dt, y + vy * dt - 0.5 * gravity * dt * dt, vx, vy - gravity * dt])


def simulate_flight(
    robot: Biped, controller: Controller, stance: StanceOutcome, state: StepState, ground: Ground = FLAT, pushes=()
) -> FlightOutcome:
    """The flight after ``stance`` took off (stance foot at ``state.foot``) over the world's
    ``ground``. A controller with a terrain policy plans its landing on the ground it stands on
    (it is blind to any other) at the angle the policy chooses. A push (``pushes``, run times)
    during a planned flight changes the robot's velocity; the controller, which measures its
    state, plans the rest of the flight anew from there."""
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
            robot, qf0, vf0, slip_c, slip, controller.touchdown_angle, controller.options.simulation, t0=t0, record=True
        )
        out = FlightOutcome([fl], [fl_law(robot)], fl.end, None)
    else:
        a_takeoff = robot.stance_to_flight(qe, stance.final_accelerations)[1]  # the stance's, at take-off
        out = _fly_with_pushes(robot, controller, state, qf0, vf0, a_takeoff, slip_c, t0, ground, pushes)
        if out.landed and not ground.flat and _tripped(robot, out.pieces[-1].y[:, -1], ground):
            out.end = "landing_foot_tripped"
    _outputs(robot, controller, out, state, t0, ground)
    return out


class _Pushed(Exception):
    """A flight piece reached a push: the state ``y`` at time ``t`` and the law that flew it."""

    def __init__(self, y, t: float, law):
        super().__init__()
        self.y, self.t, self.law = y, t, law


def _fly_with_pushes(robot, controller, state, qf, vf, a, slip_c, t0, ground, pushes) -> FlightOutcome:
    """The planned flight from (qf, vf) at ``t0`` [s, step time], planned anew after each push."""
    nf = robot.flight_model.nv
    pieces, laws, felt = [], [], []
    local = [p for p in pushes if p.time >= state.time + t0]
    hip = robot.frame_id("hip_mass", flight=True)
    while True:
        aim = _aim(controller, qf, vf, state.foot_y)
        try:
            plan = plan_controller_flight(controller, qf, vf, a, *aim)
        except SlipFallError:
            return FlightOutcome(pieces, laws, "no_flight", None, quantities={"pushes_felt": tuple(felt)})
        stop = local[0].time - state.time if local else None
        try:
            out = _fly_plan(robot, controller, plan, qf, vf, slip_c, t0, ground, aim, stop, pieces, laws)
        except _Pushed as hit:
            push = local.pop(0)
            q, v = hit.y[:nf], hit.y[nf : 2 * nf]
            a = np.asarray(hit.law(q, v, hit.t), float)  # the accelerations the new plan starts from
            vf = pushed_velocity(robot.flight_model, q, v, hip, push.impulse)
            qf, t0 = q, hit.t
            slip_c = com_state(robot, qf, vf)  # the SLIP beside flies on from the measured CoM
            felt.append(push.impulse)
            continue
        out.quantities["touchdown_angle"] = aim[0]
        out.quantities["pushes_felt"] = tuple(felt)
        return out


def com_state(biped: Biped, qf, vf) -> np.ndarray:
    """[x, y, vx, vy] [m, m/s] of ``biped``'s CoM in the world from its flight state (qf, vf)."""
    m = biped.flight_model
    d = m.createData()
    pin.centerOfMass(m, d, qf, vf)
    return np.r_[d.com[0][:2], d.vcom[0][:2]]


def _aim(controller: Controller, qf, vf, height: float):
    """(touchdown angle [rad], its posture, the ground height [m] the landing is planned on): the
    controller's, or its terrain policy's choice for the CoM state at take-off above the ground the
    landing is planned on: the one it stands on (``height`` [m], blind), or, with ``controller.known_ground``, the
    ground under the predicted landing point (a few fixed-point passes: the landing point moves
    with the ground's height)."""
    policy = controller.policy
    if policy is None:
        return controller.touchdown_angle, controller.target_posture, 0.0
    com = com_state(controller.model, qf, vf)
    slip = controller.slip
    alpha = policy.touchdown_angle(slip, com - np.array([0.0, height, 0.0, 0.0]))
    known = controller.known_ground
    for _ in range(SIGHTED_PASSES if known is not None else 0):
        try:
            T = flight_time_to_height(com[1] - height, com[3], slip.leg_length * np.cos(alpha), slip.gravity)
        except SlipFallError:
            break
        landing = known.height(float(com[0] + com[2] * T + slip.leg_length * np.sin(alpha)))
        if landing == height:
            break
        height = landing
        alpha = policy.touchdown_angle(slip, com - np.array([0.0, height, 0.0, 0.0]))
    return alpha, controller.posture_for(alpha), height


#: Fixed-point passes of a sighted controller's landing height (each a deadbeat search).
SIGHTED_PASSES = 4


def fl_law(robot: Biped):
    """The passive flight's law (motors off), as :func:`simulate_robot_flight` builds it."""
    from ..control.plant import MotorsOff

    return MotorsOff(robot.flight_model, robot.flight_springs.torque, robot.n_motors)


def _lowering(controller: Controller, shape: QuinticPlan, y, t: float, t0: float):
    """The law that lowers a landing foot still above the ground at the planned touchdown (time
    ``t``, flight state ``y``): it holds the foot's position and lowers it at
    :data:`~biped_slip.defaults.LATE_DESCENT_SPEED` (a shape plan would hold it in the air while
    the body falls)."""
    from scipy.interpolate import make_interp_spline

    model, o = controller.model, controller.options
    nf = model.flight_model.nv
    foot = landing_foot_state(model, y[:nf], y[nf : 2 * nf])[0]
    tau = t - t0
    hold = make_interp_spline(np.linspace(tau - 1e-2, tau, 4), np.tile(foot, (4, 1)), k=3)
    return FootGuidedTracking(model, shape, hold, t, t0, o.shape_frequency, o.shape_damping)


def _fly_plan(
    robot: Biped,
    controller: Controller,
    plan: FlightPlan,
    qf,
    vf,
    slip_c,
    t0: float,
    ground: Ground,
    aim,
    stop: float | None = None,
    pieces: list | None = None,
    laws: list | None = None,
) -> FlightOutcome:
    """The planned flight, in pieces (appended to ``pieces`` and ``laws``): until ``guide_foot_from``
    of it, guided or not from there to the planned touchdown, then, while the foot is still up,
    lowered or reaching (``late_landing``). A flight that reaches ``stop`` [s] (a push) raises
    :class:`_Pushed` there."""
    o, model = controller.options, controller.model
    sim, nf = o.simulation, robot.flight_model.nv
    tracking = ShapeTracking(model, plan.shape, t0, o.shape_frequency, o.shape_damping)
    shape = controller.on_robot(robot, tracking)
    # the run reads the SLIP from the pieces' states: none is flown on alone
    common = dict(
        trailing_foot_terminal=True,
        touchdown_margin=o.contact_tolerance,
        record=True,
        complete_slip=False,
        ground=ground,
        slip_ground=aim[2],
    )
    t_plan = t0 + plan.duration
    guidance = {"foot_path_offset": None, "foot_path_deviation": None, "foot_guided": False}
    pieces = [] if pieces is None else pieces
    laws = [] if laws is None else laws

    def fly(y, t, law, t_end=None, **kw):
        pushed = stop is not None and t <= stop and (t_end is None or stop < t_end)
        if pushed:
            t_end = stop
        fl = simulate_robot_flight(
            robot,
            y[:nf],
            y[nf : 2 * nf],
            y[2 * nf :],
            controller.slip,
            aim[0],
            sim,
            t,
            law,
            t_end=t_end,
            **kw,
        )
        pieces.append(fl)
        laws.append(law)
        if pushed and fl.end == "planned_touchdown":
            raise _Pushed(fl.y[:, -1], float(fl.t[-1]), law)
        return fl.y[:, -1], float(fl.t[-1]), fl.end

    y, t = np.concatenate([qf, vf, slip_c]), t0
    law = shape
    if o.guide_foot == "never":
        y, t, end = fly(y, t, law, t_plan, **common)
    else:
        start = o.guide_foot_from * plan.duration
        y, t, end = fly(y, t, law, t0 + start, **common)
        if end != "planned_touchdown":
            return FlightOutcome(pieces, laws, end, plan, quantities=guidance)
        foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
        offset = foot - predict_foot_position(model, plan.shape, qf, vf, start)
        deviation = float(np.linalg.norm(offset))
        guidance["foot_path_offset"] = tuple(offset.tolist())
        guide = {
            "always": True,
            "off_path": deviation > o.guide_foot_tolerance,
            "late": offset[1] > o.guide_foot_tolerance,
        }[o.guide_foot]
        guidance.update(foot_path_deviation=deviation, foot_guided=bool(guide))
        if guide:
            path = predict_foot_path(model, plan.shape, qf, vf, start)
            guided = FootGuidedTracking(model, plan.shape, path, t0 + start, t0, o.shape_frequency, o.shape_damping)
            q, v = y[:nf], y[nf : 2 * nf]
            guided.anchor(q, v, tracking(q, v, t))  # from the foot's state and commanded acceleration
            law = controller.on_robot(robot, guided)
        y, t, end = fly(y, t, law, t_plan, **common)
    if end == "planned_touchdown":
        foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
        if foot[1] - ground.height(foot[0]) > o.contact_tolerance:  # late: lower the foot until it touches
            if controller.late_landing == "reach":
                law = controller.on_robot(robot, _reaching(controller, plan, y, t, law, aim[0]))
            elif not guidance["foot_guided"]:
                law = controller.on_robot(robot, _lowering(controller, plan.shape, y, t, t0))
            y, t, more = fly(y, t, law, **dict(common, touchdown_margin=0.0))  # now any contact lands it
            end = "landing_foot_late" if more == "robot_touchdown" else more
        else:
            end = "robot_touchdown"
    return FlightOutcome(pieces, laws, end, plan, quantities=guidance)


def _reaching(controller: Controller, plan: FlightPlan, y, t: float, law, alpha: float):
    """The law that holds the landing leg at the angle ``alpha`` [rad] while the ground is not there
    yet (``late_landing`` "reach"): the landing foot goes from its state at the planned touchdown
    (time ``t``, flight state ``y``, the last law's acceleration) to l0 (sin alpha, -cos alpha)
    from the ballistic CoM in ``reach_transition`` seconds and stays there
    (:class:`~biped_slip.control.reaching.ReachingTracking`); the trailing knee comes to rest on its
    touchdown angle."""
    model, o, slip = controller.model, controller.options, controller.slip
    nf, s = model.flight_model.nv, model.shape_joints
    q, v = y[:nf], y[nf : 2 * nf]
    a = np.asarray(law(q, v, t), float)
    end = plan.shape(plan.duration)[0]
    hold = QuinticPlan.between(o.reach_transition, (q[s], v[s], a[s]), (end, 0.0 * end, 0.0 * end))
    com = com_state(model, q, v)
    reach = slip.leg_length * np.array([np.sin(alpha), -np.cos(alpha)])
    reaching = ReachingTracking(model, hold, com, reach, t, slip.gravity, o.shape_frequency, o.shape_damping)
    reaching.anchor(q, v, a)
    return reaching


def _tripped(robot: Biped, y, ground: Ground) -> bool:
    """Whether the landing foot's contact is on a step's face: the ground just ahead of or behind
    the foot is more than 1 mm above it (the contact event found a height jump, not a floor)."""
    nf = robot.flight_model.nv
    foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
    top = max(ground.height(foot[0] - 1e-6), ground.height(foot[0] + 1e-6))
    return bool(foot[1] < top - 1e-3)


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
            **limit_quantities(robot.motor_limits, tf, u, omega, "flight"),
        }
    )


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
