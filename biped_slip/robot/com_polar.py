"""Polar coordinates of the centre of mass about a contact point, for any Pinocchio model (eq. 11-14).

rho is the distance [m] of the CoM from ``origin`` in a vertical plane, gamma [rad] its angle from
the upward vertical, counter-clockwise positive (``gamma = atan2(-x, y)``, the SLIP's alpha
convention; the paper's eq. 12 measures from the horizontal, which is inconsistent with eq. 10).
From Pinocchio's CoM, CoM Jacobian and CoM drift (the CoM acceleration at zero joint
acceleration) this gives their Jacobians and the drift terms qd^T (d^2 rho / dq^2) qd and
qd^T (d^2 gamma / dq^2) qd, i.e. rho_ddot = drift_rho + J_rho qdd.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..template.coordinates import polar_scalars


@dataclass(frozen=True)
class ComPolar:
    """CoM polar state about a contact point, with Jacobians and drift terms.

    Attributes
    ----------
    rho [m], gamma [rad], rho_dot [m/s], gamma_dot [rad/s]
    jacobian_rho : (nv,) d rho / dq (on Pinocchio's velocity coordinates) [m/rad]
    jacobian_gamma : (nv,) d gamma / dq
    drift_rho : [m/s^2] and drift_gamma : [rad/s^2], the accelerations at zero qdd
    com, com_velocity, com_drift : (2,) CoM position [m], velocity [m/s] and drift
        acceleration [m/s^2] in the plane (horizontal, vertical), relative to ``origin``
    com_jacobian : (2, nv)
    """

    rho: float
    gamma: float
    rho_dot: float
    gamma_dot: float
    jacobian_rho: np.ndarray
    jacobian_gamma: np.ndarray
    drift_rho: float
    drift_gamma: float
    com: np.ndarray
    com_velocity: np.ndarray
    com_drift: np.ndarray
    com_jacobian: np.ndarray

    @property
    def jacobian(self) -> np.ndarray:
        """(2, nv): rows d rho/dq and d gamma/dq."""
        return np.vstack([self.jacobian_rho, self.jacobian_gamma])

    @property
    def drift(self) -> np.ndarray:
        return np.array([self.drift_rho, self.drift_gamma])


def polar_from_cartesian(p, v, a0, J) -> ComPolar:
    """Polar quantities from the planar CoM position, velocity, drift and Jacobian (relative)."""
    x, y = float(p[0]), float(p[1])
    vx, vy = float(v[0]), float(v[1])
    ax, ay = float(a0[0]), float(a0[1])
    rho, gamma, rho_dot, gamma_dot, drift_rho, drift_gamma = polar_scalars(x, y, vx, vy, ax, ay)
    r2 = x * x + y * y
    return ComPolar(
        rho=rho,
        gamma=gamma,
        rho_dot=rho_dot,
        gamma_dot=gamma_dot,
        jacobian_rho=(x * J[0] + y * J[1]) / rho,
        jacobian_gamma=(-y * J[0] + x * J[1]) / r2,
        drift_rho=float(drift_rho),
        drift_gamma=float(drift_gamma),
        com=np.array([x, y]),
        com_velocity=np.array([vx, vy]),
        com_drift=np.array([ax, ay]),
        com_jacobian=J,
    )


def com_polar(model: pin.Model, data: pin.Data, q, v, origin=None, plane=(0, 1)) -> ComPolar:
    """CoM polar coordinates of any Pinocchio model about ``origin``.

    Parameters
    ----------
    model, data : a Pinocchio model and its data (updated: kinematics, CoM, CoM Jacobian).
    q, v : configuration and velocity.
    origin : (3,) contact point in the world [m] (default: the world origin), assumed fixed.
    plane : (horizontal axis, vertical axis) indices in the world frame, e.g. (0, 1) for x-y
        with gravity along -y, (0, 2) for x-z with gravity along -z.
    """
    h, vert = plane
    if h == vert or not {h, vert} <= {0, 1, 2}:
        raise ParameterError(f"plane = {plane}: two distinct axis indices among 0, 1, 2")
    q = np.asarray(q, float)
    v = np.asarray(v, float)
    # kinematics at (q, v, 0): CoM, its velocity and its drift acceleration
    pin.centerOfMass(model, data, q, v, np.zeros(model.nv))
    Jc = pin.jacobianCenterOfMass(model, data, False)  # uses the kinematics just computed
    o = np.zeros(3) if origin is None else np.asarray(origin, float)
    com, vcom, acom = data.com[0], data.vcom[0], data.acom[0]
    return polar_from_cartesian(
        (com[h] - o[h], com[vert] - o[vert]),
        (vcom[h], vcom[vert]),
        (acom[h], acom[vert]),
        Jc[[h, vert], :],
    )
