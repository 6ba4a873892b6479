"""The rigid-body computations several parts of biped_slip share, one copy each.

* :func:`ground_force` - the ground force on a robot in single support, from its CoM acceleration;
* :func:`minv_and_bias` - M^-1 and M^-1 h (h = nonlinear effects minus passive forces), what every
  computed-torque law starts from (the flight's shape tracking, the guided foot, the series
  motors);
* :func:`actuated_rows_torque` - computed torque when only some rows carry torque;
* :func:`frame_position`, :func:`frame_motion`, :func:`frame_acceleration_terms` - a frame's planar
  position, velocity, Jacobian and drift acceleration (the feet);
* :func:`least_kinetic_energy_rates` - the joint rates of least kinetic energy under linear
  conditions (touchdown rates, the series robot's link rates);
* :func:`orientation_rate` - the base's rotation rate in flight from angular-momentum
  conservation, for a given shape and shape rate.

Pinocchio >= 3.4 (this package's minimum) returns ``crba`` and ``computeMinverse`` as full
symmetric matrices, so nothing here symmetrizes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..defaults import GRAVITY
from ..errors import ParameterError


def ground_force(total_mass: float, com_acceleration) -> np.ndarray:
    """Ground reaction force [N] on a robot in single support: m (a_c + g), g = (0, 9.81)."""
    return total_mass * (np.asarray(com_acceleration, float) + np.array([0.0, GRAVITY]))


def minv_and_bias(model: pin.Model, data: pin.Data, q, v, passive=None):
    """(M^-1, M^-1 h) at (q, v), with h = nle(q, v) - passive(q) (``passive``: a function of q
    returning generalized forces [N m], e.g. the springs; None for none)."""
    Minv = pin.computeMinverse(model, data, q)
    h = pin.nonLinearEffects(model, data, q, v)
    if passive is not None:
        h = h - passive(q)
    return Minv, Minv @ h


def actuated_rows_torque(Minv: np.ndarray, Minv_h: np.ndarray, rows, accelerations, solve=np.linalg.solve):
    """Computed torque when only ``rows`` carry torque: the generalized forces tau on those rows
    that give them ``accelerations``, and every coordinate's qdd, from qdd = M^-1 (tau - h).
    ``rows``: an index array, or a slice where they are contiguous (faster)."""
    block = Minv[rows, rows] if isinstance(rows, slice) else Minv[np.ix_(rows, rows)]
    tau = solve(block, accelerations + Minv_h[rows])
    return tau, Minv[:, rows] @ tau - Minv_h


def frame_position(model: pin.Model, data: pin.Data, frame_id: int, q) -> np.ndarray:
    """(2,) the frame's position [m] in the plane (forward kinematics on ``data``)."""
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[frame_id].translation[:2].copy()


def frame_motion(model: pin.Model, data: pin.Data, frame_id: int, q, v=None):
    """(position [m], velocity [m/s] or None, planar Jacobian (2, nv)) of a frame at (q, v)."""
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)[:2]
    return data.oMf[frame_id].translation[:2].copy(), (None if v is None else J @ v), J


def frame_acceleration_terms(model: pin.Model, data: pin.Data, frame_id: int, q, v):
    """(position [m], planar Jacobian (2, nv), drift acceleration [m/s^2]) of a frame at (q, v): its
    acceleration is ``J qdd + drift``."""
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)[:2]
    drift = pin.getFrameClassicalAcceleration(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED).linear[:2]
    return data.oMf[frame_id].translation[:2].copy(), J, drift


#: A least-kinetic-energy problem is singular when the Gram matrix A M^-1 A^T has a condition
#: number above this (e.g. straight legs: the CoM cannot move vertically).
SINGULAR_CONDITION = 1e10


def least_kinetic_energy_rates(M: np.ndarray, A: np.ndarray, b):
    """The rates v of least kinetic energy v^T M v / 2 with A v = b: v = M^-1 A^T (A M^-1 A^T)^-1 b.
    Returns (v, the Gram matrix A M^-1 A^T); v is None where the Gram matrix is singular (condition
    number above :data:`SINGULAR_CONDITION`): no rates meet the conditions."""
    MinvAt = np.linalg.solve(M, A.T)
    G = A @ MinvAt
    if not np.linalg.cond(G) < SINGULAR_CONDITION:
        return None, G
    return MinvAt @ np.linalg.solve(G, np.asarray(b, float)), G


def angular_momentum_row(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """(nv,) the row of the centroidal map that gives the angular momentum about the CoM H_G
    [kg m^2/s] = row . v (planar: about z)."""
    return pin.computeCentroidalMap(model, data, np.asarray(q, float))[5].copy()


def orientation_rate(model: pin.Model, data: pin.Data, q, shape, shape_rate, H: float, base: int = 2) -> float:
    """The base's rotation rate [rad/s] in flight where H_G = ``H`` is conserved: theta_dot = (H -
    A_s . shape_rate) / A_theta at the configuration ``q``, whose ``shape`` coordinates hold the
    shape (the rate depends neither on the base's position nor on its orientation)."""
    row = pin.computeCentroidalMap(model, data, q)[5]
    return float((H - row[shape] @ shape_rate) / row[base])


def pitch_row(model: pin.Model, link: str = "torso") -> np.ndarray | None:
    """(nv,) r with the absolute pitch of ``link`` = r . q (every joint on its chain from the root
    is a revolute joint about z), or None when the model has no such link."""
    if not model.existFrame(link):
        return None
    joint = model.frames[model.getFrameId(link)].parentJoint
    row = np.zeros(model.nv)
    while joint > 0:
        jm = model.joints[joint]
        if jm.nv != 1:
            raise ParameterError(
                f"the {link} pitch needs revolute joints to the root; {model.names[joint]} has nv = {jm.nv}"
            )
        row[jm.idx_v] = 1.0
        joint = model.parents[joint]
    return row
