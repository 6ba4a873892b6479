"""Touchdown: the landing foot becomes the stance foot, with an impulse if it is not at rest.

* Impact: inelastic, the landing foot sticks (Pinocchio's ``impulseDynamics`` on the flight
  model with the foot's planar Jacobian, restitution 0); the impulse and the kinetic energy lost
  are reported. A foot that arrives at rest (speed at most ``impact_speed_tolerance``) gets none.
* Leg swap: the old swing foot D is the new stance foot A; the paper coordinates are relabelled,
  (q1, q2, q3, q4) -> (q3, q4, q1, q2) (the swing thigh's angle is the new stance thigh's, ...),
  and the same for the rates. Each knee spring belongs to the role (stance knee K_st, swing knee
  K_sw, as the paper has it), so the physical knees swap stiffness here: the elastic energy that
  this adds or removes is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model import Biped, symmetric_from_upper

#: The legs' relabelling at touchdown, on the four link coordinates (an involution).
SWAP = np.array([2, 3, 0, 1])


def relabel(x) -> np.ndarray:
    """Paper coordinates (or rates) of the other leg's stance: (q3, q4, q1, q2)."""
    x = np.asarray(x, float)
    if x.shape[-1] != 4:
        raise ValueError("the leg swap relabels the four link coordinates q1..q4")
    return x[..., SWAP]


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
    """(position, velocity) [m, m/s] of the swing foot D in the world, from the flight state."""
    m, d = biped.flight_model, biped.flight_model.createData()
    fid = biped.frame_id("swing_foot", flight=True)
    pin.computeJointJacobians(m, d, qf)
    pin.updateFramePlacements(m, d)
    J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:2]
    return d.oMf[fid].translation[:2].copy(), J @ vf, J


def touch_down(biped: Biped, qf, vf, impact_speed_tolerance: float = 1e-6) -> Touchdown:
    """The touchdown from the flight model's state (qf, vf): impulse if needed, then the swap."""
    foot, foot_velocity, J = landing_foot_state(biped, qf, vf)
    m = biped.flight_model
    if np.linalg.norm(foot_velocity) > impact_speed_tolerance:
        d = m.createData()
        v_after = pin.impulseDynamics(m, d, qf, vf, J, 0.0).copy()
        impulse = np.array(d.impulse_c[:2], float)
        M = symmetric_from_upper(pin.crba(m, d, qf))
        lost = 0.5 * float(vf @ M @ vf - v_after @ M @ v_after)
    else:
        v_after, impulse, lost = np.asarray(vf, float), np.zeros(2), 0.0
    _, _, q_old, qd_old = biped.flight_to_paper(qf, v_after)
    q_new, qd_new = relabel(q_old), relabel(qd_old)
    springs = biped.springs
    change = springs.energy(biped.to_pinocchio(q_new)) - springs.energy(biped.to_pinocchio(q_old))
    return Touchdown(q_new, qd_new, foot, foot_velocity, impulse, lost, float(change))
