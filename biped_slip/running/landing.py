"""The landing: where a flight aims, whether the landing foot is guided, and what a late foot does.

One module for the decisions both runners make, the continuous one
(:mod:`biped_slip.running.flight`) and the sampled one (:mod:`biped_slip.plant.sampled`); what
differs between them is the plan's (:class:`~biped_slip.running.plan.RunPlan`), never the code:

* :func:`aim` - the touchdown angle [rad], its posture and the ground height [m] a flight's landing
  is planned on: the gait's, or the terrain policy's choice for the measured take-off;
* :func:`should_guide` - whether the landing foot follows its predicted world path from
  ``plan.guide_foot_from`` of the flight on (``plan.guide_foot``), and :func:`guided_law`, the law
  that guides it (:class:`~biped_slip.control.tracking.FootGuidedTracking`, anchored at the foot's
  measured state);
* :func:`late_law` - the law of a landing foot still above the ground at the planned touchdown:
  the reaching leg (``plan.late_landing`` "reach") or the foot lowered where it is ("lower"; a
  guided foot keeps its guided law where ``plan.lower_guided_foot`` is False);
* :func:`tripped` - whether a contact is on a step's face.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.interpolate import make_interp_spline

from ..control.plans import QuinticPlan
from ..control.prediction import predict_foot_path
from ..control.reaching import ReachingTracking
from ..control.tracking import FootGuidedTracking
from ..errors import SlipFallError
from ..robot.model import Biped
from ..sim.touchdown import landing_foot_state
from ..template.slip import flight_time_to_height
from ..terrain.ground import Ground
from .controller import Controller

#: Fixed-point passes of a sighted controller's landing height (each a deadbeat search).
SIGHTED_PASSES = 4


def ballistic(state, dt: float, gravity: float) -> np.ndarray:
    """A CoM state [x, y, vx, vy] [m, m/s] carried ``dt`` [s] along its parabola."""
    x, y, vx, vy = state
    return np.array([x + vx * dt, y + vy * dt - 0.5 * gravity * dt * dt, vx, vy - gravity * dt])


def com_state(biped: Biped, qf, vf) -> np.ndarray:
    """[x, y, vx, vy] [m, m/s] of ``biped``'s CoM in the world from its flight state (qf, vf)."""
    m = biped.flight_model
    d = m.createData()
    pin.centerOfMass(m, d, qf, vf)
    return np.r_[d.com[0][:2], d.vcom[0][:2]]


def aim(controller: Controller, qf, vf, height: float):
    """(touchdown angle [rad], its posture, the ground height [m] the landing is planned on) for the
    flight from (qf, vf): the controller's, or its terrain policy's choice for the CoM state at
    take-off above the ground the landing is planned on: the one it stands on (``height`` [m],
    blind), or, with ``controller.known_ground``, the ground under the predicted landing point (a
    few fixed-point passes: the landing point moves with the ground's height)."""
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


def should_guide(mode: str, offset, tolerance: float) -> bool:
    """Whether the landing foot is guided, given ``offset`` (2,) [m], the measured foot less the
    position the controller's model predicts for it: "always", "never", "late" (more than
    ``tolerance`` [m] above its path: it would land late) or "off_path" (more than that off it)."""
    offset = np.asarray(offset, float)
    return {
        "always": True,
        "never": False,
        "off_path": float(np.linalg.norm(offset)) > tolerance,
        "late": float(offset[1]) > tolerance,
    }[mode]


def guided_law(
    controller: Controller, shape: QuinticPlan, qf, vf, tau: float, t: float, t0: float, q, v, qdd, landing_speed=0.0
) -> FootGuidedTracking:
    """The law that guides the landing foot from time ``t`` [s] (``tau`` [s] into the plan ``shape``
    that started at ``t0`` from the flight state (qf, vf)) along the world path the controller's
    model predicts for it, anchored at the foot's state (q, v) and the commanded accelerations
    ``qdd``; ``landing_speed`` [m/s]: the foot reaches the touchdown point moving down at it."""
    p = controller.plan
    path = predict_foot_path(controller.model, shape, qf, vf, tau)
    guided = FootGuidedTracking(
        controller.model, shape, path, t, t0, p.shape_frequency, p.shape_damping, landing_speed=landing_speed
    )
    guided.anchor(q, v, qdd)
    return guided


def late_law(controller: Controller, flight_plan, y, t: float, t0: float, law, alpha: float, guided: bool):
    """The law of a landing foot still above the ground at the planned touchdown (time ``t`` [s],
    flight state ``y``, the law ``law`` that flew it there, the plan ``flight_plan`` started at ``t0``):
    the reaching leg held at ``alpha`` [rad] (``plan.late_landing`` "reach"), or the foot lowered
    where it is ("lower"); a ``guided`` foot keeps ``law`` where ``plan.lower_guided_foot`` is
    False (its path ends on the touchdown point, from which it goes on down)."""
    p = controller.plan
    if p.late_landing == "reach":
        return reaching_law(controller, flight_plan, y, t, law, alpha)
    if guided and not p.lower_guided_foot:
        return law
    return lowering_law(controller, flight_plan.shape, y, t, t0)


def lowering_law(controller: Controller, shape: QuinticPlan, y, t: float, t0: float) -> FootGuidedTracking:
    """The law that lowers a landing foot still above the ground at the planned touchdown (time
    ``t``, flight state ``y``): it holds the foot's position and lowers it at
    :data:`~biped_slip.defaults.LATE_DESCENT_SPEED` (a shape plan would hold it in the air while
    the body falls)."""
    model, p = controller.model, controller.plan
    nf = model.flight_model.nv
    foot = landing_foot_state(model, y[:nf], y[nf : 2 * nf])[0]
    tau = t - t0
    hold = make_interp_spline(np.linspace(tau - 1e-2, tau, 4), np.tile(foot, (4, 1)), k=3)
    return FootGuidedTracking(model, shape, hold, t, t0, p.shape_frequency, p.shape_damping)


def reaching_law(controller: Controller, flight_plan, y, t: float, law, alpha: float) -> ReachingTracking:
    """The law that holds the landing leg at the angle ``alpha`` [rad] while the ground is not there
    yet: the landing foot goes from its state at the planned touchdown (time ``t``, flight state
    ``y``, the last law's acceleration) to l0 (sin alpha, -cos alpha) from the ballistic CoM in
    ``plan.reach_transition`` seconds and stays there
    (:class:`~biped_slip.control.reaching.ReachingTracking`); the trailing knee comes to rest on its
    touchdown angle."""
    model, p, slip = controller.model, controller.plan, controller.slip
    nf, s = model.flight_model.nv, model.shape_joints
    q, v = y[:nf], y[nf : 2 * nf]
    a = np.asarray(law(q, v, t), float)
    end = flight_plan.shape(flight_plan.duration)[0]
    hold = QuinticPlan.between(p.reach_transition, (q[s], v[s], a[s]), (end, 0.0 * end, 0.0 * end))
    com = com_state(model, q, v)
    reach = slip.leg_length * np.array([np.sin(alpha), -np.cos(alpha)])
    reaching = ReachingTracking(model, hold, com, reach, t, slip.gravity, p.shape_frequency, p.shape_damping)
    reaching.anchor(q, v, a)
    return reaching


def tripped(robot: Biped, y, ground: Ground) -> bool:
    """Whether the landing foot's contact is on a step's face: the ground just ahead of or behind
    the foot is more than 1 mm above it (the contact event found a height jump, not a floor)."""
    nf = robot.flight_model.nv
    foot = landing_foot_state(robot, y[:nf], y[nf : 2 * nf])[0]
    top = max(ground.height(foot[0] - 1e-6), ground.height(foot[0] + 1e-6))
    return bool(foot[1] < top - 1e-3)
