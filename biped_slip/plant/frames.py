"""The two feet and the coordinates rooted at either.

A robot's legs are physical: foot 1 is the leg the run starts standing on, foot 2 the other. The
controller works, as the rest of the package does, in the flight model's coordinates rooted at the
leg it stands (or last stood) on, and labels the motors by role (hip, stance knee, swing knee).
:class:`LegFrames` converts a state rooted at one foot to the same state rooted at the other (the
paper coordinates relabelled, the base moved to the other foot) and the motor torques of one
labelling to the other's, so that a plant can take torques and give states in whichever
labelling the controller uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..robot.dynamics import frame_motion
from ..robot.model import Biped


class Impact(NamedTuple):
    """A landing's impact on the project's rigid plant: the impulse (2,) [N s] on the landing foot,
    the kinetic energy lost [J] and the foot's velocity (2,) [m/s] before it (None: not known)."""

    impulse: np.ndarray
    kinetic_energy_lost: float
    foot_velocity: np.ndarray | None


class PlantEvent(NamedTuple):
    """What happened in a plant: ``name`` ("takeoff", "touchdown", "push", "fell") at ``time`` [s], of
    physical ``foot`` 1 or 2 (0 for a push, None for a fall), with ``detail``: a touchdown's
    :class:`Impact` (None where the contact is soft), a push's impulse [N s], a fall's reason."""

    name: str
    time: float
    foot: int | None
    detail: object = None


@dataclass(frozen=True)
class Measurement:
    """What the controller reads from a plant at one tick (SI units).

    t : [s] the plant's time.
    q, v : the flight model's coordinates rooted at the requested foot (base at that foot).
    contact : (bool, bool) whether feet 1 and 2 touch the ground.
    force : (2, 2) the ground force on each foot [N] (world x, y; zero without contact).
    penetration : (2,) [m] how far each foot is below the ground surface (0 above it).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    contact: tuple
    force: np.ndarray
    penetration: np.ndarray


class LegFrames:
    """Conversions between the coordinates and motor labels rooted at foot 1 and at foot 2 of
    ``biped``'s flight model."""

    def __init__(self, biped: Biped):
        self.biped = biped
        self.model = biped.flight_model
        self.data = self.model.createData()
        self._other = biped.frame_id("swing_foot", flight=True)
        self._root = biped.frame_id("stance_foot", flight=True)
        # the motors' joints in the two labellings are linear in each other: joints_2 = S joints_1
        Q = np.random.default_rng(0).uniform(-1, 1, (8, biped.n))
        J1 = np.array([self.motor_joint_angles(biped.to_pinocchio(q)) for q in Q])
        J2 = np.array([self.motor_joint_angles(biped.to_pinocchio(biped.relabel(q))) for q in Q])
        S = np.linalg.lstsq(J1, J2, rcond=None)[0].T
        self.S = np.round(S, 12)
        # virtual power: tau_1 = S^T tau_2 on the motors' joints, tau = D u with D = Kg x sense
        D = np.diag([m.gear_ratio * m.sense for m in biped.motors])
        self.P = np.linalg.solve(D, self.S.T @ D)  # u in labelling 1 from u in labelling 2
        self.P_inv = np.linalg.inv(self.P)

    def motor_joint_angles(self, q_stance) -> np.ndarray:
        """The motors' joint angles [rad] (stance model coordinates), in the motors' order."""
        m = self.biped.model
        return np.array([q_stance[m.joints[m.getJointId(mot.joint)].idx_q] for mot in self.biped.motors])

    def other_foot(self, q, v):
        """(position, velocity) [m, m/s] of the foot the coordinates are not rooted at."""
        p, pv, _ = frame_motion(self.model, self.data, self._other, q, v)
        return p, pv

    def swap_root(self, q, v):
        """The same state in the flight coordinates rooted at the other foot."""
        b = self.biped
        foot, foot_v = self.other_foot(q, v)
        _, _, qp, qdp = b.flight_to_paper(q, v)
        qs, vs = b.to_pinocchio(b.relabel(qp), b.relabel(qdp))
        return b.stance_to_flight(qs, vs, foot, foot_v)

    def rooted(self, q, v, at: int, root: int):
        """The state rooted at foot ``root`` (1 or 2) from the state rooted at foot ``at``."""
        return (np.array(q, float), np.array(v, float)) if at == root else self.swap_root(q, v)

    def torques(self, u, at: int, to: int) -> np.ndarray:
        """Motor torques labelled for a stance on foot ``to`` from those labelled for foot ``at``
        (the same physical torques)."""
        u = np.asarray(u, float)
        if at == to:
            return u.copy()
        return self.P @ u if at == 2 else self.P_inv @ u
