"""A series robot and its link side as a robot of its own: the maps between them, the link twin,
and each stance's motor plan (pass one from the touchdown state, blended from the springs'
torques where they are off the law's)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio as pin

from ...control.pinv import SynchronizationLaw
from ...control.series import LinkSide, MotorPlan, TorqueBlend, plan_motor_angles
from ...errors import ParameterError
from ...robot.assets import VARIANTS
from ...robot.model import Biped, build_biped
from ...template.slip import SlipParams

#: [s] the central-difference step of the law's torque rate at a stance's start.
BLEND_STEP = 1e-7


#: [s] how long a stance's motor plan reaches (pass one integrates the link side this far: past
#: any take-off of the gaits the toolkit runs, whose stances last 40 to 120 ms).
STANCE_PLAN_DURATION = 0.3


def link_biped(biped: Biped) -> Biped:
    """The series robot ``biped``'s link side as a robot of its own: its link twin among the shipped
    variants (``nospring`` for ``series``), without rotors (the rotors sit behind the springs), with
    the same gear ratio and torso task; its motors act where the springs do."""
    twin = _link_twin(biped)
    return build_biped(twin, rotor_inertia=0.0, gear_ratio=biped.gear_ratio, torso=biped.options.torso)


def _link_twin(biped: Biped) -> str:
    files = VARIANTS.get(biped.variant)
    if not biped.is_series:
        raise ParameterError(f"the {biped.variant} robot has no springs in series with its motors")
    if files is None or files.links is None or files.urdf_path != biped.description.urdf_path:
        raise ParameterError(
            f"running a series robot needs its link side as a robot of its own; the {biped.variant} description "
            f"has no link twin among the shipped variants ({', '.join(v for v, f in VARIANTS.items() if f.links)})"
        )
    return files.links


def check_series_running(biped: Biped) -> None:
    """A clear error for a series robot that cannot run: no link twin, or springs whose stiffness
    would change at the leg swap (each knee spring becomes the other knee's: a spring cannot)."""
    _link_twin(biped)
    S = biped.swap_matrix
    springs = biped.springs
    T = biped.T
    rows = {int(lq): T[int(lq)] for lq in springs.link_q}
    for i, lq in enumerate(springs.link_q):
        swapped = rows[int(lq)] @ S
        for j, other in enumerate(springs.link_q):
            if np.allclose(np.abs(rows[int(other)]), np.abs(swapped)) and springs.k[i] != springs.k[j]:
                raise ParameterError(
                    f"series springs {springs.names[i]} ({springs.k[i]:g} N m/rad) and {springs.names[j]} "
                    f"({springs.k[j]:g} N m/rad) swap at each touchdown: running needs them equal (a spring cannot "
                    "change its stiffness); give --series-stiffness K (one for all) or one per spring"
                )


@dataclass(frozen=True, eq=False)
class SeriesParts:
    """A series robot and its link side, with the maps between them (Pinocchio coordinates)."""

    robot: Biped
    links: Biped = field(repr=False)

    @classmethod
    def of(cls, robot: Biped) -> "SeriesParts":
        check_series_running(robot)
        return cls(robot, link_biped(robot))

    @cached_property
    def side(self) -> LinkSide:
        """The link robot's stance model as the dynamic extension's link side."""
        return LinkSide.on(self.robot, self.links.model, self.links.B)

    @cached_property
    def link_paper(self) -> np.ndarray:
        """The series robot's paper coordinates of the links (the link robot's, in order)."""
        return self.robot.link_coordinates

    @cached_property
    def motor_paper(self) -> np.ndarray:
        """The series robot's paper coordinates of the motor outputs, in the springs' order."""
        T_inv = self.robot.T_inv
        return np.array([int(np.flatnonzero(np.abs(T_inv[:, mq]) > 0.5)[0]) for mq in self.robot.springs.motor_q])

    @cached_property
    def flight_shape_of_spring(self) -> np.ndarray:
        """Each spring's link joint's index in the link robot's flight shape
        (:attr:`~biped_slip.robot.model.Biped.shape_joints`)."""
        m = self.links.flight_model
        shape = list(self.links.shape_joints)
        out = []
        for lq in self.robot.springs.link_q:
            jid = m.getJointId(_joint_name(self.robot.model, lq))
            out.append(shape.index(m.joints[jid].idx_v))
        return np.array(out, int)

    @cached_property
    def joint_swap(self) -> np.ndarray:
        """(nv, nv) the leg swap on the link robot's stance joint angles: phi_new = P phi_old."""
        L = self.links
        return L.T @ L.swap_matrix @ L.T_inv

    # ------------------------------------------------------------------ states
    def link_state(self, q_paper, qd_paper):
        """The link robot's paper (q, qd) of the series robot's."""
        return np.asarray(q_paper, float)[self.link_paper], np.asarray(qd_paper, float)[self.link_paper]

    def with_motors(self, q_link, qd_link, theta, theta_dot):
        """The series robot's paper (q, qd): the links' and the motor outputs at ``theta``,
        ``theta_dot`` (URDF joint angles, the springs' order)."""
        r = self.robot
        q, qd = np.zeros(r.n), np.zeros(r.n)
        q[self.link_paper], qd[self.link_paper] = q_link, qd_link
        q_pin, v_pin = r.to_pinocchio(q, qd)
        q_pin[r.springs.motor_q], v_pin[r.springs.motor_v] = theta, theta_dot
        return r.to_paper(q_pin, v_pin)

    @cached_property
    def _flight_rows(self):
        """(the series robot's flight q rows, its v rows) of the link robot's flight q and v, in order."""
        fm, lm = self.robot.flight_model, self.links.flight_model
        rows_q, rows_v = [0, 1, 2], [0, 1, 2]
        for j in range(2, lm.njoints):
            src = fm.joints[fm.getJointId(lm.names[j])]
            rows_q.append(src.idx_q)
            rows_v.append(src.idx_v)
        if lm.nq != len(rows_q) or lm.nv != len(rows_v):
            raise ParameterError("the link robot's flight model is not the series robot's without its motor shafts")
        return np.array(rows_q, int), np.array(rows_v, int)

    def flight_link_state(self, qf, vf):
        """The link robot's flight (q, v) of the series robot's flight (q, v) (the motors dropped)."""
        rq, rv = self._flight_rows
        return np.asarray(qf, float)[rq], np.asarray(vf, float)[rv]

    def flight_link_v(self, x):
        """The link robot's flight velocities (or accelerations) of the series robot's."""
        return np.asarray(x, float)[self._flight_rows[1]]

    def spring_torque_rate(self, vf) -> np.ndarray:
        """The spring torques' rate [N m/s], K (theta_dot - link rate), on the link robot's flight
        shape (:attr:`flight_shape_of_spring`), of the series robot's flight velocities ``vf`` (and,
        given its accelerations, their second derivative [N m/s^2])."""
        sp = self.robot.flight_springs
        vf = np.asarray(vf, float)
        out = np.zeros(self.links.shape_joints.size)
        out[self.flight_shape_of_spring] = sp.k * (vf[sp.motor_v] - vf[sp.link_v])
        return out

    # ------------------------------------------------------------------ the phases' motor plans
    def stance_plan(
        self, slip: SlipParams, q_paper, qd_paper, duration: float | None = None, blend: float | None = None
    ) -> MotorPlan:
        """The stance's theta*(t) from the series robot's touchdown state (pass one on the link
        side); with ``blend`` [s], from its springs' torques and rates there too: the plan adds
        to the law's torques the offset that starts it there (:func:`stance_blend`), gone in
        ``blend`` seconds, so theta* starts where the motors are."""
        ql, qdl = self.link_state(q_paper, qd_paper)
        qp, vp = self.links.to_pinocchio(ql, qdl)
        duration = STANCE_PLAN_DURATION if duration is None else duration
        offset = None if blend is None else stance_blend(self, slip, q_paper, qd_paper, blend)
        return plan_motor_angles(self.robot, slip, qp, vp, duration, side=self.side, blend=offset)

    def spring_torque_derivative_in_flight_labels(
        self, plan: MotorPlan, t: float, order: int = 1, relabelled: bool = False
    ) -> np.ndarray:
        """The spring torques' ``order``-th time derivative [N m/s^order] of the stance plan
        ``plan`` at ``t`` [s], on the link robot's flight shape; ``relabelled``: the plan is the next
        stance's (new labels), mapped to the flight's (old labels) by the leg swap (generalized
        forces: tau_old = P^T tau_new)."""
        rate = np.asarray(plan.spring_torque.derivative(order)(t), float)
        L = self.links
        if relabelled:
            full = np.zeros(L.model.nv)
            full[self.side.spring_link_q] = rate
            full = self.joint_swap.T @ full
            rate = full[self.side.spring_link_q]
        out = np.zeros(L.shape_joints.size)
        out[self.flight_shape_of_spring] = rate
        return out


def stance_blend(parts: SeriesParts, slip: SlipParams, q_paper, qd_paper, duration: float) -> TorqueBlend:
    """The spring torques' offset from what the paper's law asks at the series robot's stance state
    (paper coordinates), and its rate (the law's torque rate along the flow the springs' torques
    make there: central differences), carried to zero in ``duration`` [s]."""
    robot, side = parts.robot, parts.side
    q, v = robot.to_pinocchio(q_paper, qd_paper)
    sp = robot.springs
    actual, actual_rate = sp.link_torques(q), sp.k * (v[sp.motor_v] - v[sp.link_v])
    links = side.model
    law = SynchronizationLaw(links, links.createData(), side.B, None, slip)

    def demanded(ql, vl, t=0.0):
        law(ql, vl, t)
        return (side.B @ law.u)[side.spring_link_q]

    ql, vl = q[side.rows], v[side.rows]
    tau = np.zeros(links.nv)
    tau[side.spring_link_q] = actual
    qdd = pin.aba(links, links.createData(), ql, vl, tau)  # the links' motion under the springs' torques
    h = BLEND_STEP
    rate = (demanded(ql + h * vl, vl + h * qdd, h) - demanded(ql - h * vl, vl - h * qdd, -h)) / (2 * h)
    return TorqueBlend(actual - demanded(ql, vl), actual_rate - rate, float(duration))


def _joint_name(model: pin.Model, idx_q: int) -> str:
    return next(model.names[j] for j in range(1, model.njoints) if model.joints[j].idx_q == idx_q)


def motor_state(plan: MotorPlan, t: float = 0.0):
    """(theta, theta_dot) of a motor plan at ``t`` [s]."""
    th, thd, _ = plan(t)
    return np.asarray(th, float), np.asarray(thd, float)
