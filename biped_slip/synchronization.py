"""The synchronization law of the paper (section III): make the CoM obey the SLIP's stance dynamics.

For any Pinocchio model with actuation matrix B and passive generalized forces tau_passive
(springs), at a state (q, v):

    M qdd + h = B u,        h = nle(q, v) - tau_passive                     (eq. 2, 6)
    [rho_ddot, gamma_ddot] = f + B' u                                         (eq. 15-18)
        f  = drift - J M^-1 h,   B' = J M^-1 B,   C' = -f
    u = pinv(B') (C' - D_slip^-1 C_slip)  at the robot's own (rho, gamma, rho_dot, gamma_dot)   (eq. 21)

so the CoM's polar accelerations equal the SLIP's. u is the motor (rotor-side) torque in [N m]
when B includes the gear ratio. When B' has no rank (the series-elastic robot: the motors act
on no coordinate the CoM depends on), :class:`SynchronizationImpossible` is raised.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve

from .com_polar import ComPolar, com_polar
from .errors import SynchronizationImpossible
from .slip import SlipParams, stance_accelerations

#: B' is taken as zero (no rank) when ||B'|| <= RANK_TOLERANCE * ||J|| ||M^-1 B||.
RANK_TOLERANCE = 1e-10

SERIES_EXPLANATION = (
    "B' = J M^-1 B vanishes: the CoM depends only on the link angles q1..q4, while the motors act "
    "only on the motor output angles q5..q7 (rows 1-4 of B_s are zero) and the mass matrix does not "
    "couple the two groups, so no motor torque changes the CoM acceleration instantaneously; the "
    "pseudo-inverse law u = pinv(B') (C' - D^-1 C) has no solution"
)


@dataclass(frozen=True)
class SyncTerms:
    """Everything the law computes at one state (Pinocchio coordinates, SI units)."""

    u: np.ndarray  # (nu,) motor torques [N m]
    qdd: np.ndarray  # (nv,) resulting joint accelerations
    B_prime: np.ndarray  # (2, nu)
    C_prime: np.ndarray  # (2,)
    f: np.ndarray  # (2,) = -C'
    slip_acceleration: np.ndarray  # (2,) -D_slip^-1 C_slip at (rho, gamma, rho_dot, gamma_dot)
    polar: ComPolar
    condition: float  # condition number of diag(1/rho, 1) B'

    @property
    def com_acceleration(self) -> np.ndarray:
        """(2,) CoM acceleration [m/s^2] in the plane."""
        return self.polar.com_drift + self.polar.com_jacobian @ self.qdd


def _pinv_2(Bp: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Minimum-norm solution of the 2 x nu system Bp u = rhs (closed-form pseudo-inverse)."""
    G = Bp @ Bp.T
    det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
    y = np.array([G[1, 1] * rhs[0] - G[0, 1] * rhs[1], -G[1, 0] * rhs[0] + G[0, 0] * rhs[1]]) / det
    return Bp.T @ y


def synchronizing_control(model: pin.Model, data: pin.Data, q, v, B: np.ndarray, tau_passive,
                          slip: SlipParams, origin=None, plane=(0, 1),
                          rank_tolerance: float = RANK_TOLERANCE) -> SyncTerms:
    """Evaluate the synchronization law (eq. 21) for any Pinocchio model.

    Parameters
    ----------
    model, data : Pinocchio model (armature included in its mass matrix) and data.
    q, v : state.  B : (nv, nu) actuation matrix.  tau_passive : (nv,) spring torques [N m].
    slip : the template whose stance dynamics the CoM must follow.
    origin, plane : the contact point and the sagittal plane, as in :func:`com_polar`.

    Raises
    ------
    SynchronizationImpossible : B' has no rank (its norm is in the exception).
    """
    polar = com_polar(model, data, q, v, origin, plane)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v) - tau_passive
    c = cho_factor(M)
    MinvB = cho_solve(c, B)
    Minvh = cho_solve(c, h)
    J = polar.jacobian
    Bp = J @ MinvB
    f = polar.drift - J @ Minvh
    norm = float(np.linalg.norm(Bp))
    if norm <= rank_tolerance * np.linalg.norm(J) * np.linalg.norm(MinvB):
        raise SynchronizationImpossible(f"{SERIES_EXPLANATION} (||B'|| = {norm:.3g})", norm)
    desired = np.array(stance_accelerations(slip, polar.rho, polar.gamma, polar.rho_dot, polar.gamma_dot))
    u = _pinv_2(Bp, desired - f)
    W = Bp.copy()
    W[0] /= polar.rho
    s = np.linalg.svd(W, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    qdd = MinvB @ u - Minvh
    return SyncTerms(u, qdd, Bp, -f, f, desired, polar, cond)


def b_prime(model: pin.Model, data: pin.Data, q, B, origin=None, plane=(0, 1)) -> np.ndarray:
    """B' = J M^-1 B at q (it does not depend on the velocity)."""
    polar = com_polar(model, data, q, np.zeros(model.nv), origin, plane)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return polar.jacobian @ np.linalg.solve(M, B)


def biped_control(biped, q, v, slip: SlipParams, **kwargs) -> SyncTerms:
    """:func:`synchronizing_control` for a :class:`~biped_slip.model.Biped` in stance
    (Pinocchio coordinates; the stance foot A is the world origin)."""
    return synchronizing_control(biped.model, biped.data, q, v, biped.B, biped.springs.torque(q), slip, **kwargs)
