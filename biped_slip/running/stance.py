"""The stance of a step: the synchronized stance integrated, its samples and what it reports.

The SLIP beside the robot starts from the controller's estimate of the CoM state (its model's; the
true one when the model is exact), or from a given state (the paper's step starts it from the
gait's touchdown state). The synchronization error is the true CoM's against the SLIP beside, or,
with a model error, against a SLIP started from the true CoM state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..control import ControlLaw
from ..control.allocation import MINIMAX_PLANNED
from ..robot.com_polar import com_polar
from ..robot.dynamics import frame_position, ground_force
from ..robot.model import Biped
from ..sim.stance import StanceSolution, simulate_robot_stance
from ..template.coordinates import polar_arrays, polar_to_cartesian
from ..template.slip import rest_length_at, slip_stance_reference
from ..terrain.ground import FLAT, Ground
from .controller import Controller
from .null_space import plan_shift_profile
from .state import StepState
from .summary import limit_quantities, normal_force_quantities, peaks, per_motor, work


@dataclass
class StanceOutcome:
    """One integrated stance: the solution, the law as it acted on the robot, the samples (world
    frame; see :data:`~biped_slip.running.result.TRAJECTORY`), the SLIP's track until its take-off,
    the summary fields of the stance and the law's accelerations (Pinocchio stance coordinates) at
    its last sample, the take-off, where a planned flight starts."""

    solution: StanceSolution
    law: ControlLaw
    samples: dict
    slip_track: dict
    quantities: dict
    final_accelerations: np.ndarray

    @property
    def took_off(self) -> bool:
        return self.solution.end == "takeoff"


def polar_state(biped: Biped, q, v) -> np.ndarray:
    """[rho, gamma, rho_dot, gamma_dot] of ``biped``'s CoM about its stance foot (stance model)."""
    p = com_polar(biped.model, biped.model.createData(), q, v)
    return np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])


def simulate_stance(
    robot: Biped,
    controller: Controller,
    state: StepState,
    slip_start=None,
    ground: Ground = FLAT,
    stop: float | None = None,
) -> StanceOutcome:
    """Integrate the stance of ``robot`` from ``state`` under ``controller``; the SLIP beside starts
    at ``slip_start`` = [l, alpha, l_dot, alpha_dot] (default: the controller's CoM estimate). With
    a terrain policy (``controller.policy``), the stance's SLIP is the policy's (its rest length and
    energy regulation). ``ground``: the world's (the swing foot scuffs it). ``stop`` [s from the
    step's touchdown]: a push there ends the stance ("push")."""
    qp, vp = robot.to_pinocchio(state.q, state.qd)
    # the controller's model of the robot's stance (a series robot's: the robot itself, whose CoM
    # is its link side's: the motor shafts are massless)
    own = robot if controller.series is not None else controller.model
    if slip_start is None:
        slip_start = polar_state(own, qp, vp)
    slip = controller.slip
    if controller.policy is not None:
        model = own.model
        H = pin.computeCentroidalMomentum(model, model.createData(), qp, vp).angular[2]
        slip = controller.policy.stance_slip(slip, slip_start, float(H))
    plan = None
    if (
        controller.plan.allocation == MINIMAX_PLANNED
        and controller.law in ("paper", "qp")
        and controller.series is None
    ):
        o = controller.plan
        plan = plan_shift_profile(
            robot, controller, state, slip_start, knots=o.null_space_knots, maxiter=o.null_space_iterations
        )
    law, on_slip_state = controller.stance_law(
        robot, shift_profile=None if plan is None else plan.profile, slip=slip, state=state
    )
    opts = controller.plan.simulation
    stance = simulate_robot_stance(
        robot,
        state.q,
        state.qd,
        slip_start,
        slip,
        opts,
        law,
        on_slip_state=on_slip_state,
        record=True,
        ground=ground,
        foot=state.foot,
        t_end=stop,
    )
    samples, u_acc = _samples(robot, stance, law, on_slip_state, state)
    quantities = _quantities(robot, controller, stance, samples, u_acc, state, qp, vp)
    quantities["slip_rest_length"] = rest_length_at(slip, 0.0)
    quantities["slip_hysteresis"] = slip.hysteresis
    quantities["slip_hip_torque"] = slip.hip_torque
    if plan is not None:
        quantities["null_space_shift"] = tuple(float(x) for x in plan.profile.values)
    y, n = stance.y[:, -1], robot.n
    if on_slip_state is not None:
        on_slip_state(y[2 * n :])
    final = np.array(law(y[:n], y[n : 2 * n], float(stance.t[-1])), float)
    return StanceOutcome(stance, law, samples, _slip_track(stance, n, state), quantities, final)


def _samples(robot: Biped, stance: StanceSolution, law, on_slip_state, state: StepState):
    """The stance's samples: u and the CoM acceleration as recorded during the integration, else
    the law evaluated again there (``on_slip_state`` first receives the sample's SLIP state)."""
    n, N = robot.n, stance.t.size
    u, acc = stance.outputs(law, on_slip_state)
    Q, V = stance.y[:n], stance.y[n : 2 * n]
    data = robot.model.createData()
    com, comv = np.empty((N, 2)), np.empty((N, 2))
    for i in range(N):
        pin.centerOfMass(robot.model, data, Q[:, i], V[:, i])
        com[i], comv[i] = data.com[0][:2], data.vcom[0][:2]
    foot = state.foot
    omega = (robot.B.T @ V).T  # each rotor's speed: Kg times its joint's relative rate
    slip_xy = polar_to_cartesian(*stance.y[2 * n : 2 * n + 2], 0.0 * stance.t, 0.0 * stance.t)[:2].T
    samples = {
        "t": state.time + stance.t,
        "phase": np.zeros(N, np.int8),
        "step": np.full(N, state.index),
        "q": (robot.T_inv @ Q).T,
        "qd": (robot.T_inv @ V).T,
        "u": u,
        "power": u * omega,
        "grf": ground_force(robot.total_mass, acc),
        "com": com + foot,
        "com_velocity": comv,
        "stance_foot": np.tile(foot, (N, 1)),
        "slip_com": slip_xy + foot,
        "rotor_speed": omega,
    }
    return samples, acc


def _quantities(robot: Biped, controller: Controller, stance, samples, acc, state: StepState, qp, vp) -> dict:
    """The summary fields of the stance."""
    n, t = robot.n, stance.t
    rel = samples["com"] - state.foot
    rho, gamma = polar_arrays(rel[:, 0], rel[:, 1], 0.0, 0.0, 0.0, 0.0)[:2]
    if controller.exact:  # against the SLIP beside the robot
        ref = stance.y[2 * n : 2 * n + 2].T
    else:  # a model error: against a SLIP started from the true CoM state
        true_slip = slip_stance_reference(controller.slip, polar_state(robot, qp, vp))
        ref = np.array([true_slip(float(ti))[:2] for ti in t])
    u, power = samples["u"], samples["power"]
    pos, neg = work(t, power)
    peak_u, peak_p = peaks(u, power)
    Q = stance.y[:n]
    sp = robot.springs
    deflection = (Q[sp.motor_q] - Q[sp.link_q]).T - sp.free if sp.series else Q[sp.link_q].T - sp.free
    energy = 0.5 * (deflection * deflection) @ sp.k
    data = robot.model.createData()
    H = np.array(
        [
            pin.computeCentroidalMomentum(robot.model, data, Q[:, i], stance.y[n : 2 * n, i]).angular[2]
            for i in range(t.size)
        ]
    )
    foot_frame = robot.frame_id("swing_foot")
    clearance = min(float(frame_position(robot.model, data, foot_frame, Q[:, i])[1]) for i in range(len(t)))
    slip_to = stance.slip_takeoff_time
    gears = np.array([m.gear_ratio for m in robot.motors])
    links = robot.link_coordinates
    return {
        "law": controller.law_name,
        "stance_end": stance.end,
        "stance_time": float(t[-1]),
        "slip_stance_time": slip_to,
        "takeoff_time_difference": abs(float(t[-1]) - slip_to) if slip_to is not None else None,
        "sync_error_rho": float(np.max(np.abs(rho - ref[:, 0]))),
        "sync_error_gamma": float(np.max(np.abs(gamma - ref[:, 1]))),
        "q0": per_motor(np.asarray(state.q)[links]),
        "qd0": per_motor(np.asarray(state.qd)[links]),
        "peak_torque_stance": peak_u,
        "peak_power_stance": peak_p,
        "peak_joint_torque_stance": per_motor(np.max(np.abs(u * gears), axis=0)),
        "positive_work_stance": pos,
        "negative_work_stance": neg,
        **normal_force_quantities(samples["grf"]),
        **limit_quantities(robot.motor_limits, t, u, samples["rotor_speed"], "stance"),
        "spring_deflection_peak": per_motor(np.max(np.abs(deflection), axis=0)) if sp.k.size else (),
        "spring_energy_peak": float(np.max(energy)) if sp.k.size else None,
        "spring_preload": per_motor(sp.link_torques(qp)),
        "min_swing_clearance": clearance,
        "angular_momentum_about_com": float(H[0]),
        "angular_momentum_change_in_stance": float(np.max(np.abs(H - H[0]))),
    }


def _slip_track(stance: StanceSolution, n: int, state: StepState) -> dict:
    """The SLIP's CoM [x, y, vx, vy] (world) and foot over its own stance: the samples until its
    take-off (which may be at t = 0)."""
    keep = stance.t <= stance.slip_stance_end
    xy = polar_to_cartesian(*stance.y[2 * n : 2 * n + 4, keep]).T + np.r_[state.foot, 0.0, 0.0]
    return {
        "slip_t": state.time + stance.t[keep],
        "slip": xy,
        "slip_foot": np.tile(state.foot, (xy.shape[0], 1)),
        "slip_phase": np.zeros(xy.shape[0], np.int8),
    }
