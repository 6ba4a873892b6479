"""Touchdown: the landing foot becomes the stance foot, with an impulse if it is not at rest.

* Impact: inelastic, the landing foot sticks (Pinocchio's ``impulseDynamics`` on the flight
  model with the foot's planar Jacobian, restitution 0); the impulse and the kinetic energy lost
  are reported. A foot that arrives at rest (speed at most ``impact_speed_tolerance``) gets none.
* Leg swap: the old swing foot D is the new stance foot A; the paper coordinates are relabelled
  (:meth:`~biped_slip.robot.model.Biped.relabel`: (q1, q2, q3, q4) -> (q3, q4, q1, q2), the swing thigh's
  angle is the new stance thigh's, ...), and the same for the rates. Each knee spring belongs to
  the role (stance knee K_st, swing knee K_sw, as the paper has it), so the physical knees swap
  stiffness here: the elastic energy that this adds or removes is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..defaults import IMPACT_SPEED_TOLERANCE
from ..robot.dynamics import frame_motion
from ..robot.model import Biped


@dataclass(frozen=True)
class Touchdown:
    """What happened at one touchdown (SI units)."""

    q: np.ndarray  # new stance posture, paper coordinates (relabelled)
    qd: np.ndarray  # new stance rates, after the impulse
    foot: np.ndarray  # (2,) landing (new stance) foot in the world [m]
    landing_foot_velocity: np.ndarray  # (2,) before the impact [m/s]
    impulse: np.ndarray  # (2,) on the robot at the foot [N s]; zero when the foot was at rest
    kinetic_energy_lost: float  # [J]
    spring_energy_change: float  # [J] from the knees' stiffness switch

    @property
    def landing_foot_speed(self) -> float:
        return float(np.linalg.norm(self.landing_foot_velocity))


def landing_foot_state(biped: Biped, qf, vf):
    """(position, velocity, planar Jacobian) [m, m/s] of the swing foot D in the world, from the
    flight state."""
    m = biped.flight_model
    return frame_motion(m, m.createData(), biped.frame_id("swing_foot", flight=True), qf, vf)


def touch_down(biped: Biped, qf, vf, impact_speed_tolerance: float = IMPACT_SPEED_TOLERANCE) -> Touchdown:
    """The touchdown from the flight model's state (qf, vf): impulse if needed, then the swap."""
    foot, foot_velocity, J = landing_foot_state(biped, qf, vf)
    m = biped.flight_model
    if np.linalg.norm(foot_velocity) > impact_speed_tolerance:
        d = m.createData()
        v_after = pin.impulseDynamics(m, d, qf, vf, J, 0.0).copy()
        impulse = np.array(d.impulse_c[:2], float)
        M = pin.crba(m, d, qf)
        lost = 0.5 * float(vf @ M @ vf - v_after @ M @ v_after)
    else:
        v_after, impulse, lost = np.asarray(vf, float), np.zeros(2), 0.0
    _, _, q_old, qd_old = biped.flight_to_paper(qf, v_after)
    q_new, qd_new = biped.relabel(q_old), biped.relabel(qd_old)
    springs = biped.springs
    change = springs.energy(biped.to_pinocchio(q_new)) - springs.energy(biped.to_pinocchio(q_old))
    return Touchdown(q_new, qd_new, foot, foot_velocity, impulse, lost, float(change))
