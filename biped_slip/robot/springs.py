"""The springs of one Pinocchio model, as index arrays: vectorized torques, deflections and energy.

A description's ``<spring>`` elements (:class:`~biped_slip.robot.description.Spring`) act on one joint
(parallel: torque -K (angle - free angle)) or join a motor output joint to a link joint (series:
deflection = motor angle - link angle - free angle, +K d on the link and -K d on the motor).
Springs are linear in q, so the torques are ``A q + b``, one small matrix product.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pinocchio as pin

from ..errors import DescriptionError


class SpringSet:
    """The springs of ``model``, with the stance-phase stiffness of each (or an override).

    Attributes
    ----------
    names : list of str
        Spring names, in the description's order.
    k : (ns,) array
        Stiffness [N m/rad] in force in this model.
    free : (ns,) array
        Free angles [rad] (URDF joint coordinates; series: deflection offsets).
    link_q, link_v, motor_q, motor_v : (ns,) int arrays
        Indices of each spring's link joint (and motor joint, -1 for parallel springs).
    series : bool
        Whether the springs sit in series with the motors.
    """

    def __init__(self, model: pin.Model, springs, stiffness: Mapping[str, float] | None = None):
        stiffness = stiffness or {}

        def idx(joint):
            jid = model.getJointId(joint)
            return model.joints[jid].idx_q, model.joints[jid].idx_v

        springs = list(springs)
        links = [idx(s.joint) for s in springs]
        motors = [idx(s.motor_joint) if s.motor_joint else (-1, -1) for s in springs]
        self.names: list[str] = [s.name for s in springs]
        kinds = {mq >= 0 for mq, _ in motors}
        if len(kinds) > 1:  # load_description rejects such files; a hand-built set as well
            raise DescriptionError(f"springs {', '.join(self.names)} mix series and parallel springs")
        self.series = kinds == {True}
        self.link_q = np.array([q for q, _ in links], int)
        self.link_v = np.array([v for _, v in links], int)
        self.motor_q = np.array([q for q, _ in motors], int)
        self.motor_v = np.array([v for _, v in motors], int)
        self.k = np.array([stiffness.get(s.name, s.stiffness) for s in springs], float)
        self.free = np.array([s.free_angle for s in springs], float)
        self.nv = model.nv
        self._A = np.zeros((model.nv, model.nq))
        self._b = np.zeros(model.nv)
        for k, free, lq, lv, mq, mv in zip(self.k, self.free, self.link_q, self.link_v, self.motor_q, self.motor_v):
            if self.series:  # deflection = q_m - q_l - free; +K d on the link, -K d on the motor
                for row, sign in ((lv, 1.0), (mv, -1.0)):
                    self._A[row, mq] += sign * k
                    self._A[row, lq] -= sign * k
                    self._b[row] -= sign * k * free
            else:  # -K (q_l - free) on the link
                self._A[lv, lq] -= k
                self._b[lv] += k * free

    def deflection(self, q: np.ndarray) -> np.ndarray:
        """Spring deflections [rad]: link angle - free angle (parallel), motor - link - free (series)."""
        if self.series:
            return q[self.motor_q] - q[self.link_q] - self.free
        return q[self.link_q] - self.free

    def torque(self, q: np.ndarray) -> np.ndarray:
        """Generalized spring forces [N m] on the model's velocity coordinates."""
        return self._A @ q + self._b

    def torque_from_deflection(self, q: np.ndarray) -> np.ndarray:
        """The same torques, assembled spring by spring (a check on :meth:`torque`)."""
        tau = np.zeros(self.nv)
        f = self.k * self.deflection(q)
        if self.series:
            np.add.at(tau, self.link_v, f)
            np.add.at(tau, self.motor_v, -f)
        else:
            np.add.at(tau, self.link_v, -f)
        return tau

    def link_torques(self, q: np.ndarray) -> np.ndarray:
        """(ns,) the torque [N m] each spring applies to its link joint, in that joint's URDF sense:
        +K d for a series spring (its motor pulls the link), -K d for a parallel one."""
        f = self.k * self.deflection(q)
        return f if self.series else -f

    def energy(self, q: np.ndarray) -> float:
        """Elastic potential energy [J]."""
        d = self.deflection(q)
        return 0.5 * float(self.k @ (d * d))
