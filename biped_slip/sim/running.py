"""Running: the multibody robot on the SLIP for many steps.

Each step is

1. **stance**, synchronized with a SLIP started from the robot's own CoM state (the paper's law,
   with a PD term toward that SLIP's trajectory, on by default here);
2. **flight**: the CoM is ballistic; a quintic plan takes the shape (the three actuated joints)
   from its take-off state to the next touchdown state in the SLIP's flight time (closed form
   from the take-off CoM state), computed torque makes the robot follow it
   (:mod:`biped_slip.control.flight`). The orientation then follows from H_G conservation: the
   planner picks the plan's free bump so that it closes (:func:`~biped_slip.control.flight.close_orientation`);
3. **touchdown**: the landing foot arrives where and when the SLIP's does, at rest: no impulse,
   and the CoM state and H_G carry into the next stance. Otherwise the impulse is applied
   (:mod:`biped_slip.sim.touchdown`). The legs swap.

The next touchdown state is the target posture (the CoM at (l0, alpha_td) from the landing foot)
with the least-kinetic-energy rates that give the SLIP's CoM velocity at touchdown and the
robot's (conserved) H_G: so the planner retargets every step, whatever the SLIP does.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..com_polar import com_polar
from ..control import biped_law
from ..control.flight import (
    SHAPE_DAMPING,
    SHAPE_FREQUENCY,
    FootGuidedTracking,
    ShapeTracking,
    actuated_joints,
    angular_momentum_row,
    close_orientation,
    predict_foot_path,
    predict_foot_position,
)
from ..control.plans import QuinticPlan
from ..control.plant import OnPlant
from ..defaults import GUIDE_FOOT, GUIDE_FOOT_FROM, GUIDE_FOOT_MODES
from ..errors import OutputError, ParameterError, SlipFallError
from ..gait import PeriodicGait, find_periodic_gait
from ..initial_state import InitialStateOptions, solve_touchdown_posture, touchdown_velocity
from ..json_tools import plain
from ..model import Biped, actuation_matrix
from ..slip import flight_time_to_height, polar_to_cartesian, slip_stance_reference, touchdown_state
from .flight import simulate_robot_flight
from .options import SimulationOptions
from .stance import simulate_robot_stance
from .step import ballistic, stance_outputs
from .touchdown import Touchdown, landing_foot_state, relabel, touch_down

#: [m] How far off its predicted path the landing foot may be before it is guided. On an exact
#: model it is 1.2e-9 m off (the prediction's own error at rtol 1e-8); with a 2 % hip-mass error
#: about 0.8 mm, with 5 % 1.3 to 3.3 mm: the threshold sits between, orders from each.
GUIDE_FOOT_TOLERANCE = 1e-5
#: Integration tolerance of a run (rtol = atol); the paper's one-step study keeps 1e-9.
RUN_TOLERANCE = 1e-8
#: Stance synchronization feedback of a run [rad/s] (the paper's study runs without: 0). An
#: initial error falls to 40 % over one 45 ms stance; stiffer gains cost RK45 steps (the right-hand
#: side evaluations of a stance grow about linearly with it: 188 at 0, 302 at 50, 578 at 150 rad/s).
FEEDBACK_FREQUENCY = 60.0


@dataclass(frozen=True)
class RunOptions:
    """Options of a run (SI units).

    Attributes
    ----------
    posture : str
        SRDF posture the touchdown posture is searched near ("running": q = 0.3, -0.9, -0.6,
        -2.2 rad, the swing leg folded).
    feedback_frequency : float
        [rad/s] natural frequency of the stance's PD on the synchronization error (0: off, the
        paper's law alone).
    feedback_damping : float
        its damping ratio.
    shape_frequency : float
        [rad/s] natural frequency of the flight's PD on the shape error.
    shape_damping : float
        its damping ratio.
    impact_speed_tolerance : float
        [m/s] a landing foot slower than this lands without an impulse.
    contact_tolerance : float
        [m] at the planned touchdown time a landing foot this close to the ground has landed;
        higher, the flight goes on, the foot lowered at
        :data:`~biped_slip.control.flight.LATE_DESCENT_SPEED` until it touches (reported
        "landing_foot_late").
    orientation_coordinate : int
        the shape coordinate whose bump closes the orientation (1: hip).
    swing_fold : float
        [rad] extra flexion of the landing leg's knee at mid-flight (a bump in its plan; negative
        flexes): lifts its foot where the flight is low (the parallel robot at 7 m/s, 0.28 rad
        scuffs mid-flight without it; at 10 m/s it changes the peak torque by 1 %).
    guide_foot : str
        when, from ``guide_foot_from`` of the planned flight on, the landing foot follows the world
        path the plan predicts for it (the CoM ballistic, H_G constant, the plan's shape, all on the
        controller's model), with the trailing knee on its plan, instead of the shape plan. The
        path starts from the foot's measured state and ends at the predicted touchdown point, at
        rest. The decision compares the measured foot (joint angles and base: no masses needed)
        with the model's prediction at ``guide_foot_from``, which only a wrong model makes
        disagree, so on an exact model every mode but "always" is the shape plan, at its cost.

        - "late" (default): guide when the foot is more than ``guide_foot_tolerance`` *above* its
          path. A controller that believes its hip lighter than it is would land late: the stance
          would start low and the next flight fail (no_flight at step 1 for -2 and -5 %); guided,
          it lands at up to 0.41 m/s (up to 9 N s). A foot below its path (a heavier believed
          hip) lands early with an impulse of 20 to 40 N s, and those impulses keep H_G bounded.
        - "off_path": guide when more than the tolerance off the path in any direction. Nothing
          then bounds H_G's drift (the neutral direction of the step map): the no-spring robot at
          +5 % with feedback scuffs at step 11.
        - "always", "never".
    guide_foot_from : float
        the fraction of the flight, in (0, 1), where the foot is checked and guidance may begin.
    guide_foot_tolerance : float
        [m] how far off its predicted path the foot may be before it is guided.
    simulation : SimulationOptions
        integration and event options: rtol = atol = 1e-8 (:data:`RUN_TOLERANCE`; the sync error
        stays near 1e-10 and the landing foot below 1e-6 m/s, well inside what a run must show, at
        two thirds of the cost of 1e-9). A take-off is accepted within 1 cm of l0: with a model
        error the controller synchronizes its own estimate of the CoM, which is a few mm off the
        true one, so the true normal force vanishes where the true rho is a few mm from l0.
    """

    posture: str = "running"
    feedback_frequency: float = FEEDBACK_FREQUENCY
    feedback_damping: float = 1.0
    shape_frequency: float = SHAPE_FREQUENCY
    shape_damping: float = SHAPE_DAMPING
    impact_speed_tolerance: float = 1e-6
    contact_tolerance: float = 1e-6
    orientation_coordinate: int = 1
    swing_fold: float = -0.3
    guide_foot: str = GUIDE_FOOT
    guide_foot_from: float = GUIDE_FOOT_FROM
    guide_foot_tolerance: float = GUIDE_FOOT_TOLERANCE
    simulation: SimulationOptions = field(
        default_factory=lambda: SimulationOptions(rtol=RUN_TOLERANCE, atol=RUN_TOLERANCE, takeoff_tolerance=1e-2)
    )

    def __post_init__(self):
        for name in (
            "feedback_frequency",
            "feedback_damping",
            "shape_frequency",
            "shape_damping",
            "impact_speed_tolerance",
            "contact_tolerance",
            "guide_foot_tolerance",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"run option {name} = {value!r}: it must be finite and >= 0")
        if not math.isfinite(self.swing_fold):
            raise ParameterError(f"swing_fold = {self.swing_fold!r} rad: it must be finite")
        if self.guide_foot not in GUIDE_FOOT_MODES:
            raise ParameterError(f"guide_foot = {self.guide_foot!r}: one of {', '.join(GUIDE_FOOT_MODES)}")
        if not 0 < self.guide_foot_from < 1:
            raise ParameterError(f"guide_foot_from = {self.guide_foot_from!r}: a fraction of the flight in (0, 1)")
        if self.orientation_coordinate not in (0, 1, 2):
            raise ParameterError(f"orientation_coordinate = {self.orientation_coordinate}: 0, 1 or 2")


# ---------------------------------------------------------------------------- planning
@dataclass(frozen=True)
class FlightPlan:
    """The plan of one flight: duration [s], shape plan, target touchdown state (paper
    coordinates of the next stance), H_G [kg m^2/s] and the orientation miss [rad]."""

    duration: float
    shape: QuinticPlan
    target_q: np.ndarray
    target_qd: np.ndarray
    angular_momentum: float
    orientation_miss: float
    landing_com_velocity: np.ndarray


def _flight_shape(biped: Biped, q_pin, v_pin, a_pin=None):
    """Shape (actuated flight joints), its rate and acceleration from stance Pinocchio coordinates."""
    s = actuated_joints(biped)
    qf, vf = biped.stance_to_flight(q_pin, v_pin)
    af = biped.stance_to_flight(q_pin, a_pin)[1] if a_pin is not None else None
    return qf[s], vf[s], (af[s] if af is not None else None), qf[2]


def touchdown_accelerations(biped: Biped, slip, q, qd) -> np.ndarray:
    """The stance law's qdd (Pinocchio stance coordinates) at a touchdown state (paper
    coordinates): what the flight plan ends on, so the torques are continuous across touchdown."""
    law = biped_law(biped, slip)
    return law(*biped.to_pinocchio(q, qd)).copy()


def plan_flight(
    controller: Biped,
    qf,
    vf,
    slip,
    touchdown_angle: float,
    target_posture,
    accelerations_at_takeoff,
    coordinate: int = 1,
    swing_fold: float = 0.0,
) -> FlightPlan:
    """Plan the flight from the flight model's take-off state (qf, vf), on the controller's model.

    accelerations_at_takeoff : the flight model's qdd at take-off (the stance's, mapped), the
    plan's start acceleration. swing_fold [rad] : a bump on the landing leg's knee (negative: more
    flexion at mid-flight), so its foot clears the ground when the flight is low.
    """
    m = controller.flight_model
    d = m.createData()
    pin.centerOfMass(m, d, qf, vf)
    c, vc = d.com[0][:2].copy(), d.vcom[0][:2].copy()
    g, l0 = slip.gravity, slip.leg_length
    T = flight_time_to_height(c[1], vc[1], l0 * math.cos(touchdown_angle), g)
    v_land = np.array([vc[0], vc[1] - g * T])
    H = float(angular_momentum_row(controller, qf) @ vf)
    q_t = np.asarray(target_posture, float)
    qd_t = touchdown_velocity(controller, q_t, v_land, angular_momentum=H)
    a_t = touchdown_accelerations(controller, slip, q_t, qd_t)
    # the target in the flight's labels (the landing leg is the flight model's swing leg)
    q_old, qd_old = relabel(q_t), relabel(qd_t)
    a_old = controller.T @ relabel(controller.T_inv @ a_t)
    s1, v1, a1, theta1 = _flight_shape(controller, controller.T @ q_old, controller.T @ qd_old, a_old)
    s = actuated_joints(controller)
    plan = QuinticPlan.between(
        T, (qf[s], vf[s], accelerations_at_takeoff[s]), (s1, v1, a1), bump=[0.0, 0.0, swing_fold]
    )
    plan, miss = close_orientation(controller, plan, float(qf[2]), H, float(theta1), coordinate)
    return FlightPlan(T, plan, q_t, qd_t, H, miss, v_land)


# ---------------------------------------------------------------------------- one step
class _SlipBeside:
    """The SLIP state the stance integrates beside the robot, as a feedback reference(t)."""

    def __init__(self):
        self.state = None

    def update(self, state) -> None:
        self.state = state

    def __call__(self, t: float):
        return self.state.tolist()


def _on_plant(biped: Biped, controller: Biped, law, flight: bool = True):
    """``law`` (on the controller's model) as the torques it applies to the simulated robot, in
    flight or in stance (the law itself when the controller's model is the robot's)."""
    if controller is biped:
        return law
    if not flight:
        return OnPlant(law, biped.model, biped.springs.torque, biped.B)
    return OnPlant(
        law,
        biped.flight_model,
        biped.flight_springs.torque,
        actuation_matrix(biped.flight_model, biped.motor_joints, biped.gear_ratio),
    )


def _lowering(controller: Biped, shape: QuinticPlan, y, t: float, t0: float, options: RunOptions):
    """The law that lowers a landing foot still above the ground at the planned touchdown (time
    ``t``, flight state ``y``): it holds the foot's position and lowers it at
    :data:`~biped_slip.control.flight.LATE_DESCENT_SPEED` (a shape plan would hold it in the air
    while the body falls)."""
    from scipy.interpolate import make_interp_spline

    nf = controller.flight_model.nv
    foot = landing_foot_state(controller, y[:nf], y[nf : 2 * nf])[0]
    tau = t - t0
    hold = make_interp_spline(np.linspace(tau - 1e-2, tau, 4), np.tile(foot, (4, 1)), k=3)
    return FootGuidedTracking(controller, shape, hold, t, t0, options.shape_frequency, options.shape_damping)


def _fly(
    biped: Biped,
    controller: Biped,
    slip,
    touchdown_angle,
    plan: FlightPlan,
    qf,
    vf,
    slip_c,
    t0: float,
    options: RunOptions,
):
    """The flight along ``plan`` until the planned touchdown (or the swing foot's contact); a foot
    still above the ground then flies on until it touches. From ``options.guide_foot_from`` of the
    flight on, the landing foot may be guided (``options.guide_foot``). Returns the pieces
    (FlightSolution), the law of each, how the flight ended, and the guidance: the measured foot
    minus its predicted position at the check point, "foot_path_offset" [m] (x, y) and its norm
    "foot_path_deviation" (None when not checked), and "foot_guided"."""
    sim = options.simulation
    nf = biped.flight_model.nv
    tracking = ShapeTracking(controller, plan.shape, t0, options.shape_frequency, options.shape_damping)
    shape = _on_plant(biped, controller, tracking)
    # the run reads the SLIP from the pieces' states: none is flown on alone
    common = dict(
        trailing_foot_terminal=True, touchdown_margin=options.contact_tolerance, record=True, complete_slip=False
    )
    t_plan = t0 + plan.duration
    guidance = {"foot_path_offset": None, "foot_path_deviation": None, "foot_guided": False}
    pieces, laws = [], []

    def fly(y, t, law, t_end=None, **kw):
        fl = simulate_robot_flight(
            biped, y[:nf], y[nf : 2 * nf], y[2 * nf :], slip, touchdown_angle, sim, t, law, t_end=t_end, **kw
        )
        pieces.append(fl)
        laws.append(law)
        return fl.y[:, -1], float(fl.t[-1]), fl.end

    y, t = np.concatenate([qf, vf, slip_c]), t0
    law = shape
    if options.guide_foot == "never":
        y, t, end = fly(y, t, law, t_plan, **common)
    else:
        start = options.guide_foot_from * plan.duration
        y, t, end = fly(y, t, law, t0 + start, **common)
        if end != "planned_touchdown":
            return pieces, laws, end, guidance
        foot = landing_foot_state(biped, y[:nf], y[nf : 2 * nf])[0]
        offset = foot - predict_foot_position(controller, plan.shape, qf, vf, start)
        deviation = float(np.linalg.norm(offset))
        guidance["foot_path_offset"] = offset.tolist()
        guide = {
            "always": True,
            "off_path": deviation > options.guide_foot_tolerance,
            "late": offset[1] > options.guide_foot_tolerance,
        }[options.guide_foot]
        guidance.update(foot_path_deviation=deviation, foot_guided=bool(guide))
        if guide:
            path = predict_foot_path(controller, plan.shape, qf, vf, start)
            guided = FootGuidedTracking(
                controller, plan.shape, path, t0 + start, t0, options.shape_frequency, options.shape_damping
            )
            q, v = y[:nf], y[nf : 2 * nf]
            guided.anchor(q, v, tracking(q, v, t))  # from the foot's state and commanded acceleration
            law = _on_plant(biped, controller, guided)
        y, t, end = fly(y, t, law, t_plan, **common)
    if end == "planned_touchdown":
        height = landing_foot_state(biped, y[:nf], y[nf : 2 * nf])[0][1]
        if height > options.contact_tolerance:  # late: lower the foot until it touches
            if not guidance["foot_guided"]:
                law = _on_plant(biped, controller, _lowering(controller, plan.shape, y, t, t0, options))
            y, t, more = fly(y, t, law, **dict(common, touchdown_margin=0.0))  # now any contact lands it
            end = "landing_foot_late" if more == "robot_touchdown" else more
        else:
            end = "robot_touchdown"
    return pieces, laws, end, guidance


def _swing_clearance(biped: Biped, q_pin_samples) -> float:
    m, d = biped.model, biped.model.createData()
    fid = biped.frame_id("swing_foot")
    out = math.inf
    for q in q_pin_samples:
        pin.framesForwardKinematics(m, d, q)
        out = min(out, float(d.oMf[fid].translation[1]))
    return out


@dataclass
class RunStep:
    """One simulated step of a run: its summary (JSON-ready) and its samples."""

    summary: dict
    arrays: dict
    end: str
    touchdown: Touchdown | None = None  # the Touchdown that ends it (None when the step failed)


def simulate_running_step(
    biped: Biped,
    controller: Biped,
    slip,
    touchdown_angle: float,
    q,
    qd,
    foot_x: float,
    t_start: float,
    index: int,
    target_posture,
    options: RunOptions = RunOptions(),
) -> RunStep:
    """One step of a run from the touchdown state (q, qd) (paper coordinates) with the stance foot
    at x = ``foot_x`` [m]; times from ``t_start`` [s]. ``controller`` is the model the controller
    believes in (``biped`` itself, or one with a model error)."""
    sim = options.simulation
    n = biped.n
    qp, vp = biped.to_pinocchio(q, qd)
    p = com_polar(biped.model, biped.model.createData(), qp, vp)
    true0 = np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])
    # the SLIP beside the robot starts from the controller's estimate of the CoM state (its
    # model's; the true one when the model is exact) and is the feedback's reference
    pc = p if controller is biped else com_polar(controller.model, controller.model.createData(), qp, vp)
    slip0 = np.array([pc.rho, pc.gamma, pc.rho_dot, pc.gamma_dot])
    reference = _SlipBeside()
    feedback = {}
    if options.feedback_frequency > 0:
        feedback = dict(
            reference=reference,
            feedback_frequency=options.feedback_frequency,
            feedback_damping=options.feedback_damping,
        )
    law = _on_plant(biped, controller, biped_law(controller, slip, **feedback), flight=False)
    stance = simulate_robot_stance(biped, q, qd, slip0, slip, sim, law, on_slip_state=reference.update, record=True)
    # the synchronization error is the true CoM's against a SLIP started from the true CoM state
    true_slip = None if controller is biped else slip_stance_reference(slip, true0)
    ts = stance.t
    N = ts.size
    out = stance_outputs(biped, slip, stance, law, on_slip_state=reference.update)
    data = biped.model.createData()
    H_st = np.array(
        [
            pin.computeCentroidalMomentum(biped.model, data, stance.y[:n, i], stance.y[n : 2 * n, i]).angular[2]
            for i in range(N)
        ]
    )
    # the sync error: against the SLIP beside the robot, or one from the true CoM state (model error)
    ref = out["slip_state"][:, :2] if true_slip is None else np.array([true_slip(float(t))[:2] for t in ts])
    rho_err, gamma_err = out["rho"] - ref[:, 0], out["gamma"] - ref[:, 1]
    u_st, grf, pw_st = out["u"], out["grf"], out["motor_power"]
    slip_st = polar_to_cartesian(*stance.y[2 * n : 2 * n + 2], 0.0 * ts, 0.0 * ts)[:2].T + (foot_x, 0.0)
    clearance = _swing_clearance(biped, stance.y[:n].T)
    summary = {
        "index": index,
        "stance_end": stance.end,
        "stance_time": float(ts[-1]),
        "sync_error_rho": float(np.max(np.abs(rho_err))),
        "sync_error_gamma": float(np.max(np.abs(gamma_err))),
        "min_swing_clearance": clearance,
        "angular_momentum_about_com": float(H_st[0]),
        "angular_momentum_change_in_stance": float(np.max(np.abs(H_st - H_st[0]))),
    }
    summary["sync_error"] = max(summary["sync_error_rho"], summary["sync_error_gamma"])
    arrays = dict(
        t=t_start + ts,
        com=out["com"] + (foot_x, 0.0),
        com_velocity=out["com_velocity"],
        phase=np.zeros(N, np.int8),
        step=np.full(N, index),
        q=out["q"],
        qd=out["qd"],
        u=u_st,
        power=pw_st,
        stance_foot=np.tile((foot_x, 0.0), (N, 1)),
        slip_com=slip_st,
        grf=grf,
    )
    if stance.end != "takeoff":
        return RunStep(summary, arrays, stance.end)

    # ---------------------------------------------------------------- flight
    qe, ve = stance.y[:n, -1], stance.y[n : 2 * n, -1]
    qf0, vf0 = biped.stance_to_flight(qe, ve, (foot_x, 0.0), (0.0, 0.0))
    a_takeoff = biped.stance_to_flight(qe, law.qdd)[1]  # the stance's accelerations at take-off
    try:
        plan = plan_flight(
            controller,
            qf0,
            vf0,
            slip,
            touchdown_angle,
            target_posture,
            a_takeoff,
            options.orientation_coordinate,
            options.swing_fold,
        )
    except SlipFallError:
        return RunStep(summary, arrays, "no_flight")
    t0 = float(ts[-1])
    slip_c = ballistic(polar_to_cartesian(*stance.slip_takeoff_state), t0 - stance.slip_takeoff_time, slip.gravity)
    slip_c[0] += foot_x
    pieces, laws, end, guidance = _fly(biped, controller, slip, touchdown_angle, plan, qf0, vf0, slip_c, t0, options)
    nf = biped.flight_model.nv
    mdl, dat = biped.flight_model, biped.flight_model.createData()
    Bf = actuation_matrix(mdl, biped.motor_joints, biped.gear_ratio)
    cols = {k: [] for k in ("t", "u", "power", "com", "com_velocity", "stance_foot", "q", "qd", "slip_com")}
    for j, (piece, flight_law) in enumerate(zip(pieces, laws)):
        for i in range(0 if j == 0 else 1, piece.t.size):  # a piece's first sample is the last one's end
            qi, vi, ti = piece.y[:nf, i], piece.y[nf : 2 * nf, i], float(piece.t[i])
            u_i = piece.u(i)
            if u_i is None:  # an event's interpolated state: evaluate the law there
                flight_law(qi, vi, ti)
                u_i = np.array(flight_law.u, float)
            pin.centerOfMass(mdl, dat, qi, vi)
            foot, _, qp_i, qdp_i = biped.flight_to_paper(qi, vi)
            for k, val in (
                ("t", ti),
                ("u", u_i),
                ("power", u_i * (Bf.T @ vi)),
                ("com", dat.com[0][:2].copy()),
                ("com_velocity", dat.vcom[0][:2].copy()),
                ("stance_foot", foot),
                ("q", qp_i),
                ("qd", qdp_i),
                ("slip_com", piece.y[2 * nf : 2 * nf + 2, i]),
            ):
                cols[k].append(val)
    tf = np.array(cols["t"])
    K = tf.size
    u_f, pw_f, com_f, comv_f, foot_f = (np.array(cols[k]) for k in ("u", "power", "com", "com_velocity", "stance_foot"))
    for k, v in dict(
        t=t_start + tf,
        com=com_f,
        com_velocity=comv_f,
        phase=np.ones(K, np.int8),
        step=np.full(K, index),
        q=np.array(cols["q"]),
        qd=np.array(cols["qd"]),
        u=u_f,
        power=pw_f,
        stance_foot=foot_f,
        slip_com=np.array(cols["slip_com"]),
        grf=np.zeros((K, 2)),
    ).items():
        arrays[k] = np.concatenate([arrays[k], v])
    last = pieces[-1]
    yf = last.y
    c0, v0 = com_f[0], comv_f[0]
    summary.update(
        {
            "flight_end": end,
            "flight_time": float(tf[-1] - t0),
            "planned_flight_time": plan.duration,
            "apex_height": float(c0[1] + max(v0[1], 0.0) ** 2 / (2 * slip.gravity)),
            "orientation_miss": plan.orientation_miss,
            "plan_bump": float(np.max(np.abs(plan.shape.bump))),
            "peak_torque_stance": np.max(np.abs(u_st), axis=0).tolist(),
            "peak_power_stance": np.max(np.abs(pw_st), axis=0).tolist(),
            "peak_torque_flight": np.max(np.abs(u_f), axis=0).tolist(),
            "peak_power_flight": np.max(np.abs(pw_f), axis=0).tolist(),
            "min_trailing_foot_height": float(np.min(foot_f[:, 1])),
            **guidance,
        }
    )
    summary["peak_torque"] = np.maximum(summary["peak_torque_stance"], summary["peak_torque_flight"]).tolist()
    summary["peak_power"] = np.maximum(summary["peak_power_stance"], summary["peak_power_flight"]).tolist()
    if end not in ("robot_touchdown", "landing_foot_late"):
        return RunStep(summary, arrays, end)
    td = touch_down(biped, yf[:nf, -1], yf[nf : 2 * nf, -1], options.impact_speed_tolerance)
    summary.update(
        {
            "landing_foot_speed": td.landing_foot_speed,
            "impulse": float(np.linalg.norm(td.impulse)),
            "impulse_vector": td.impulse.tolist(),
            "kinetic_energy_lost": td.kinetic_energy_lost,
            "spring_energy_change": td.spring_energy_change,
            "step_length": float(td.foot[0] - foot_x),
            "landing_foot_height": float(td.foot[1]),
        }
    )
    return RunStep(summary, arrays, "touchdown", td)


# ---------------------------------------------------------------------------- the periodic gait
def _touchdown(gait: PeriodicGait):
    """The SLIP's touchdown: [l0, alpha, l_dot, alpha_dot] and the CoM velocity [m/s]."""
    x = np.array([gait.params.leg_length, *gait.section_state])
    return x, polar_to_cartesian(*x)[2:]


def orientation_miss(biped: Biped, gait: PeriodicGait, posture, H: float, options: RunOptions = RunOptions()):
    """The orientation miss [rad] at the next touchdown of the pure quintic plan (no bump), from
    the touchdown state (posture, least-kinetic-energy rates with H_G = ``H``): what H must zero."""
    x, v = _touchdown(gait)
    qd = touchdown_velocity(biped, posture, v, angular_momentum=H)
    stance = simulate_robot_stance(biped, posture, qd, x, gait.params, options.simulation)
    if stance.end != "takeoff":
        raise SlipFallError(f"the stance from H_G = {H:.4g} kg m^2/s ends by {stance.end}")
    n = biped.n
    qe, ve = stance.y[:n, -1], stance.y[n : 2 * n, -1]
    law = biped_law(biped, gait.params)
    a = biped.stance_to_flight(qe, law(qe, ve))[1]
    qf, vf = biped.stance_to_flight(qe, ve)
    plan = plan_flight(
        biped, qf, vf, gait.params, gait.touchdown_angle, posture, a, options.orientation_coordinate, options.swing_fold
    )
    bump = np.array(plan.shape.bump)
    bump[options.orientation_coordinate] = 0.0  # the pure plan: only the fold, if any
    from ..control.flight import flight_orientation

    theta1 = _flight_shape(biped, *(biped.T @ relabel(z) for z in (plan.target_q, plan.target_qd)))[3]
    return flight_orientation(biped, plan.shape.with_bump(bump), float(qf[2]), plan.angular_momentum) - theta1


@dataclass
class RobotGait:
    """The robot's periodic running gait on a SLIP gait: touchdown posture and rates (paper
    coordinates), H_G [kg m^2/s], the one-step residual and the step map's eigenvalues."""

    gait: PeriodicGait
    posture: np.ndarray
    rates: np.ndarray
    angular_momentum: float
    residual: float = float("nan")
    eigenvalues: np.ndarray | None = None
    step: dict | None = None

    def to_dict(self) -> dict:
        eig = [] if self.eigenvalues is None else sorted(self.eigenvalues, key=lambda z: -abs(z))
        return {
            "speed": self.gait.speed,
            "touchdown_angle": self.gait.touchdown_angle,
            "slip": self.gait.to_dict()["slip"],
            "slip_apex_height": self.gait.apex_height,
            "posture": self.posture.tolist(),
            "rates": self.rates.tolist(),
            "angular_momentum_about_com": self.angular_momentum,
            "periodic_residual": self.residual,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "eigenvalue_magnitudes": [float(abs(z)) for z in eig],
            "step": self.step,
        }


#: Integration tolerance of the periodic-gait search (its residual is then <= 1e-8).
GAIT_TOLERANCE = 1e-11


def find_robot_gait(
    biped: Biped,
    gait: PeriodicGait | None = None,
    options: RunOptions = RunOptions(),
    with_stability: bool = False,
    tolerance: float = GAIT_TOLERANCE,
) -> RobotGait:
    """The robot's periodic gait on ``gait`` (default: 10 m/s, 0.33 rad).

    The touchdown posture puts the CoM at (l0, alpha_td), nearest the SRDF posture
    ``options.posture``; the rates are the least kinetic energy with the SLIP's CoM velocity and
    H_G; H_G is the root of the orientation miss of the pure quintic flight plan (secant), so one
    step maps the state to itself with no bump. ``with_stability`` adds the eigenvalues of the
    step-to-step map (central differences of one simulated step, 16 steps). The search integrates
    at rtol = atol = ``tolerance``.
    """
    from scipy.optimize import brentq

    gait = gait or find_periodic_gait()
    # the gait is the pure shape plan's fixed point (the foot guidance follows the same path)
    options = replace(
        options, guide_foot="never", simulation=replace(options.simulation, rtol=tolerance, atol=tolerance)
    )
    x, v = _touchdown(gait)
    posture = solve_touchdown_posture(biped, x[0], x[1], InitialStateOptions(posture=options.posture))
    H0 = float(
        pin.computeCentroidalMomentum(
            biped.model, biped.data, *biped.to_pinocchio(posture, touchdown_velocity(biped, posture, v))
        ).angular[2]
    )

    def miss(H):
        return orientation_miss(biped, gait, posture, H, options)

    # bracket the root from the least-kinetic-energy H_G outwards
    lo, hi, f_lo = H0, None, miss(H0)
    for width in (5.0, 10.0, 20.0, 40.0):
        for H in (H0 - width, H0 + width):
            try:
                fH = miss(H)
            except SlipFallError:
                continue
            if np.sign(fH) != np.sign(f_lo):
                lo, hi = (H, H0) if H < H0 else (H0, H)
                break
        if hi is not None:
            break
    if hi is None:
        raise SlipFallError(
            f"no H_G within {H0 - 40:.1f} .. {H0 + 40:.1f} kg m^2/s closes the orientation "
            f"of the flight at {gait.speed} m/s, {gait.touchdown_angle} rad"
        )
    H = brentq(miss, lo, hi, xtol=1e-12, rtol=1e-14)
    rates = touchdown_velocity(biped, posture, v, angular_momentum=H)
    out = RobotGait(gait, posture, rates, float(H))
    step = simulate_running_step(
        biped, biped, gait.params, gait.touchdown_angle, posture, rates, 0.0, 0.0, 0, posture, options
    )
    if step.touchdown is not None:
        out.residual = float(np.max(np.abs(np.r_[step.touchdown.q - posture, step.touchdown.qd - rates])))
    out.step = step.summary
    if with_stability:
        out.eigenvalues = step_map_eigenvalues(biped, out, options)
    return out


def step_map(biped: Biped, robot_gait: RobotGait, state, options: RunOptions = RunOptions()) -> np.ndarray:
    """The robot's step-to-step map: touchdown state [q (4), qd (4)] (paper coordinates) -> the
    next touchdown state (relabelled), with the running controller (retargeting to the gait's
    posture)."""
    g = robot_gait.gait
    s = simulate_running_step(
        biped, biped, g.params, g.touchdown_angle, state[:4], state[4:], 0.0, 0.0, 0, robot_gait.posture, options
    )
    if s.touchdown is None:
        raise SlipFallError(f"the step from the perturbed state ended by {s.end}")
    return np.r_[s.touchdown.q, s.touchdown.qd]


def step_map_eigenvalues(
    biped: Biped, robot_gait: RobotGait, options: RunOptions = RunOptions(), step: float = 1e-6
) -> np.ndarray:
    """Eigenvalues of the step map's Jacobian at the gait (central differences, 16 steps)."""
    from ..gait import central_jacobian

    J = central_jacobian(
        lambda x: step_map(biped, robot_gait, x, options), np.r_[robot_gait.posture, robot_gait.rates], step
    )
    return np.linalg.eigvals(J)


# ---------------------------------------------------------------------------- many steps
#: The arrays of a run's trajectory file (``run.npz``).
RUN_ARRAYS = ("t", "com", "com_velocity", "phase", "step", "q", "qd", "u", "power", "stance_foot", "slip_com", "grf")


@dataclass
class RunResult:
    """A run: the robot gait it started from, one summary per completed step, why it ended, and
    the trajectory over the whole run at the solver's samples (see :data:`RUN_ARRAYS`):
    ``t`` [s], ``com``, ``com_velocity`` (N, 2) world frame (x from the first stance foot, y up),
    ``phase`` (0 stance, 1 flight), ``step`` (index), ``q``, ``qd`` (paper coordinates of the
    current stance), ``u`` (N, 3) [N m], ``power`` (N, 3) [W], ``stance_foot`` (N, 2) (in flight:
    the trailing foot), ``slip_com`` (N, 2) the SLIP's CoM at the same times, ``grf`` (N, 2) the
    ground force on the robot [N] (zero in flight)."""

    variant: str
    steps_requested: int
    robot_gait: RobotGait
    steps: list
    end: str
    arrays: dict
    perturb_apex: float = 0.0
    model_error: float = 0.0
    options: dict = field(default_factory=dict)

    @property
    def steps_completed(self) -> int:
        return len(self.steps)

    @property
    def touchdown_angle(self) -> float:
        return float(self.robot_gait.gait.touchdown_angle)

    @property
    def leg_length(self) -> float:
        return float(self.robot_gait.gait.params.leg_length)

    def summary(self) -> dict:
        """The JSON summary (numbers SI; a quantity that does not exist is null)."""
        return plain(
            {
                "variant": self.variant,
                "steps_requested": self.steps_requested,
                "steps_completed": self.steps_completed,
                "end": self.end,
                "periodic_residual": self.robot_gait.residual,
                "angular_momentum_about_com": self.robot_gait.angular_momentum,
                "perturb_apex": self.perturb_apex,
                "model_error": self.model_error,
                "gait": self.robot_gait.to_dict(),
                "options": self.options,
                "steps": self.steps,
            }
        )

    def save_npz(self, path) -> Path:
        """Write the trajectory (:data:`RUN_ARRAYS`) and the summary (``meta``, JSON) to ``path``."""
        path = Path(path)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(path, meta=json.dumps(self.summary()), **self.arrays)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
        return path


def with_hip_mass_error(biped: Biped, fraction: float) -> Biped:
    """A copy of ``biped`` whose hip mass is off by ``fraction`` (0.05: 5 % heavier): the model a
    controller with a model error believes in. Both the stance and the flight model change."""
    if not (math.isfinite(fraction) and fraction > -1):
        raise ParameterError(f"model error = {fraction!r}: the hip mass fraction must be finite and > -1")
    mh = next(b.mass for b in biped.description.bodies if b.link == "hip_mass")

    def changed(model):
        model = pin.Model(model)
        jid = model.getJointId("hip")  # the hip point mass sits at the hip joint, on the stance thigh
        parent = model.parents[jid]
        model.inertias[parent] = model.inertias[parent] + pin.Inertia(
            fraction * mh, model.jointPlacements[jid].translation, np.zeros((3, 3))
        )
        return model

    stance, flight = changed(biped.model), changed(biped.flight_model)
    return replace(
        biped,
        model=stance,
        data=stance.createData(),
        flight_model=flight,
        flight_data=flight.createData(),
        total_mass=biped.total_mass + fraction * mh,
    )


def perturbed_touchdown(gait: PeriodicGait, apex_rise: float) -> np.ndarray:
    """The SLIP's touchdown [l0, alpha, l_dot, alpha_dot] after an apex ``apex_rise`` [m] higher
    than the gait's at the same total energy (forward speed traded for height)."""
    p = gait.params
    h_apex = gait.apex_height + apex_rise
    kinetic = 0.5 * gait.vx**2 - p.gravity * apex_rise  # per unit mass, at the new apex
    h_td = p.leg_length * math.cos(gait.touchdown_angle)
    if kinetic <= 0 or h_apex <= h_td:
        raise ParameterError(
            f"perturb_apex = {apex_rise} m: the apex must stay above the touchdown height "
            f"{h_td:.3f} m with some forward speed left"
        )
    return touchdown_state(p, gait.touchdown_angle, math.sqrt(2 * kinetic), -math.sqrt(2 * p.gravity * (h_apex - h_td)))


def controller_touchdown_posture(controller: Biped, gait: PeriodicGait, options: RunOptions = RunOptions()):
    """The touchdown posture (paper coordinates) a controller plans toward: the one that puts *its
    model's* CoM at (l0, alpha_td) from the landing foot, nearest the SRDF posture
    ``options.posture``. On the exact model it is the robot gait's posture; a controller with a
    5 % heavier hip aiming at the true model's posture would plan its foot 2.8 mm below the ground."""
    return solve_touchdown_posture(
        controller, gait.params.leg_length, gait.touchdown_angle, InitialStateOptions(posture=options.posture)
    )


def run(
    biped: Biped,
    gait: PeriodicGait | None = None,
    steps: int = 20,
    options: RunOptions = RunOptions(),
    perturb_apex: float = 0.0,
    model_error: float = 0.0,
    robot_gait: RobotGait | None = None,
) -> RunResult:
    """Run ``biped`` for ``steps`` steps on the SLIP gait ``gait`` (default 10 m/s, 0.33 rad).

    Parameters
    ----------
    perturb_apex : [m] the first apex this much higher at the same energy (the SLIP's fixed-energy
        apex map brings it back; the planner retargets each touchdown).
    model_error : the controller's model has a hip mass off by this fraction from the simulated robot.
    robot_gait : the periodic robot gait to start from (default: :func:`find_robot_gait`).

    The run stops at the first step that does not end in a touchdown; ``end`` names the event
    ("completed" when all steps were run).
    """
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise ParameterError(f"steps = {steps!r}: it must be an integer >= 1")
    if not math.isfinite(perturb_apex):
        raise ParameterError(f"perturb_apex = {perturb_apex!r} m: it must be finite")
    if biped.is_series:
        raise ParameterError(
            "running needs a robot whose motors act on the links (parallel or nospring); "
            "the series robot cannot be synchronized by the paper's law"
        )
    gait = gait or (robot_gait.gait if robot_gait is not None else find_periodic_gait())
    robot_gait = robot_gait or find_robot_gait(biped, gait, options)
    controller = biped if model_error == 0 else with_hip_mass_error(biped, model_error)
    slip = gait.params
    q = robot_gait.posture
    if perturb_apex:
        v = polar_to_cartesian(*perturbed_touchdown(gait, perturb_apex))[2:]
        qd = touchdown_velocity(biped, q, v, angular_momentum=robot_gait.angular_momentum)
    else:
        qd = robot_gait.rates
    target = robot_gait.posture if controller is biped else controller_touchdown_posture(controller, gait, options)
    foot_x, t = 0.0, 0.0
    records, pieces, end = [], [], "completed"
    for k in range(steps):
        s = simulate_running_step(biped, controller, slip, gait.touchdown_angle, q, qd, foot_x, t, k, target, options)
        pieces.append(s.arrays)
        if s.touchdown is None:
            end = s.end
            break
        records.append(s.summary)
        td = s.touchdown
        t = float(s.arrays["t"][-1])
        foot_x, q, qd = float(td.foot[0]), td.q, td.qd
    arrays = {k: np.concatenate([p[k] for p in pieces]) for k in RUN_ARRAYS}
    opts = {
        "feedback_frequency": options.feedback_frequency,
        "shape_frequency": options.shape_frequency,
        "rtol": options.simulation.rtol,
        "atol": options.simulation.atol,
        "max_step": options.simulation.max_step,
    }
    return RunResult(biped.variant, steps, robot_gait, records, end, arrays, perturb_apex, model_error, opts)


def load_run(path) -> tuple[dict, dict]:
    """(summary, arrays) of a run saved by :meth:`RunResult.save_npz` (``run.npz``)."""
    path = Path(path)
    if path.is_dir():
        path = path / "run.npz"
    if not path.is_file():
        raise OutputError(f"no run file {path} (write one with: biped-slip run --out DIR)")
    with np.load(path, allow_pickle=False) as z:
        summary = json.loads(str(z["meta"]))
        arrays = {k: z[k] for k in RUN_ARRAYS if k in z.files}
    return summary, arrays
