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

:class:`SynchronizationLaw` evaluates the law for one model with preallocated buffers (the
integrator calls it thousands of times: Pinocchio passes for M^-1, h, the CoM with its velocity
and drift, and its Jacobian, then 2 x nv algebra with a closed-form 2 x 2 pseudo-inverse);
:func:`synchronizing_control` is the one-shot form that returns every intermediate term.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from .com_polar import ComPolar, polar_from_cartesian, polar_scalars
from .errors import ParameterError, SynchronizationImpossible
from .slip import SlipParams, slip_accelerations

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


class SynchronizationLaw:
    """The law (eq. 21) for one Pinocchio model, evaluated fast and repeatedly.

    Parameters
    ----------
    model, data : Pinocchio model (armature included in its mass matrix) and its data.
    B : (nv, nu) actuation matrix (u -> generalized forces).
    passive_torque : q -> (nv,) passive generalized forces [N m] (springs); None for none.
    slip : the template whose stance dynamics the CoM must follow.
    origin : (3,) contact point [m] (default the world origin).  plane : (horizontal, vertical)
        axis indices, as in :func:`biped_slip.com_polar.com_polar`.

    Calling ``law(q, v)`` returns qdd and leaves ``u``, ``com_acceleration``, ``condition``,
    ``rho``... in attributes; :meth:`terms` packs the last evaluation into a :class:`SyncTerms`.
    """

    def __init__(self, model: pin.Model, data: pin.Data, B: np.ndarray, passive_torque: Callable | None,
                 slip: SlipParams, origin=None, plane=(0, 1), rank_tolerance: float = RANK_TOLERANCE):
        self.model, self.data, self.slip = model, data, slip
        self.B = np.ascontiguousarray(B, float)
        if self.B.shape[0] != model.nv:
            raise ParameterError(f"B has {self.B.shape[0]} rows; the model has nv = {model.nv}")
        self.passive = passive_torque
        h, vert = plane
        if h == vert or not {h, vert} <= {0, 1, 2}:
            raise ParameterError(f"plane = {plane}: two distinct axis indices among 0, 1, 2")
        self.axes = [h, vert]
        # a slice is cheaper than fancy indexing in the hot loop
        self._rows = slice(h, vert + 1, vert - h) if vert > h else self.axes
        self.origin = np.zeros(3) if origin is None else np.asarray(origin, float)
        self.rank_tolerance = rank_tolerance
        self._zero = np.zeros(model.nv)
        self._Bh = np.zeros((model.nv, self.B.shape[1] + 1))  # [B | h]: one product with M^-1
        self._Bh[:, :-1] = self.B
        self._nu = self.B.shape[1]
        # trace(B' B'^T) above which the full rank test is skipped: set by the first call (which
        # always runs it) to 1e-12 of that call's trace
        self._tr_check = math.inf
        # Pinocchio >= 3 returns M^-1 full from Python; older bindings filled one triangle only
        q = pin.neutral(model)
        Minv = pin.computeMinverse(model, data, q)
        self._symmetrize = not np.allclose(Minv, Minv.T)
        self.k_over_m = slip.stiffness / slip.mass
        self.l0, self.g = slip.leg_length, slip.gravity

    def __call__(self, q, v) -> np.ndarray:
        m, d = self.model, self.data
        Minv = pin.computeMinverse(m, d, q)
        if self._symmetrize:
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
        nle = pin.nonLinearEffects(m, d, q, v)
        self._Bh[:, -1] = nle if self.passive is None else nle - self.passive(q)
        # CoM, its velocity and drift (acceleration at qdd = 0); then its Jacobian on those kinematics
        pin.centerOfMass(m, d, q, v, self._zero)
        Jc = pin.jacobianCenterOfMass(m, d, False)[self._rows]
        i, j = self.axes
        ax, ay = d.acom[0][self._rows]
        c, vc = d.com[0], d.vcom[0]
        x, y = c[i] - self.origin[i], c[j] - self.origin[j]
        vx, vy = vc[i], vc[j]
        rho, gamma, rho_dot, gamma_dot, drift_rho, drift_gamma = polar_scalars(x, y, vx, vy, ax, ay)
        r2 = x * x + y * y
        P = np.array([[x / rho, y / rho], [-y / r2, x / r2]])  # d(rho, gamma)/d(x, y)
        J = P @ Jc
        MinvBh = Minv @ self._Bh
        nu = self._nu
        MinvB, Minvh = MinvBh[:, :nu], MinvBh[:, nu]
        JMinvBh = J @ MinvBh
        Bp = JMinvBh[:, :nu]
        (_, Jh0), (_, Jh1) = JMinvBh[:, nu - 1:].tolist()
        f_rho, f_gamma = drift_rho - Jh0, drift_gamma - Jh1
        # SLIP stance accelerations (eq. 8-10) at the robot's own polar state
        d_rho, d_gamma = slip_accelerations(rho, gamma, rho_dot, gamma_dot, self.k_over_m, self.l0, self.g)
        G = Bp @ Bp.T
        (g00, g01), (g10, g11) = G.tolist()
        tr = g00 + g11
        if not tr > self._tr_check:  # B' small against its size at the first call: the full test
            scale = self.rank_tolerance * math.sqrt(np.vdot(J, J) * np.vdot(MinvB, MinvB))
            if not tr > scale * scale:
                norm = math.sqrt(max(tr, 0.0))
                raise SynchronizationImpossible(f"{SERIES_EXPLANATION} (||B'|| = {norm:.3g})", norm)
            if self._tr_check == math.inf:
                self._tr_check = 1e-12 * tr
        det = g00 * g11 - g01 * g10
        r0, r1 = d_rho - f_rho, d_gamma - f_gamma
        u = Bp[0] * ((g11 * r0 - g01 * r1) / det) + Bp[1] * ((g00 * r1 - g10 * r0) / det)
        qdd = MinvB @ u - Minvh
        self.u, self.qdd, self.B_prime, self._G = u, qdd, Bp, G
        self._f, self._desired = (f_rho, f_gamma), (d_rho, d_gamma)
        self.rho, self.gamma, self.rho_dot, self.gamma_dot = rho, gamma, rho_dot, gamma_dot
        self._cart = (x, y, vx, vy, ax, ay, Jc)
        return qdd

    @property
    def com_acceleration(self) -> np.ndarray:
        """(2,) CoM acceleration [m/s^2] of the last evaluation."""
        x, y, vx, vy, ax, ay, Jc = self._cart
        return np.array([ax, ay]) + Jc @ self.qdd

    @property
    def condition(self) -> float:
        """Condition number of diag(1/rho, 1) B' (rows in comparable units) of the last evaluation,
        from its 2 x 2 Gram matrix in closed form."""
        G, rho = self._G, self.rho
        a, bb, cc = G[0, 0] / (rho * rho), G[0, 1] / rho, G[1, 1]
        half_tr, dw = 0.5 * (a + cc), a * cc - bb * bb
        disc = math.sqrt(max(half_tr * half_tr - dw, 0.0))
        lo = half_tr - disc
        return math.sqrt((half_tr + disc) / lo) if lo > 0 else math.inf

    def terms(self) -> SyncTerms:
        """The last evaluation as a :class:`SyncTerms` (with every intermediate quantity)."""
        x, y, vx, vy, ax, ay, Jc = self._cart
        polar = polar_from_cartesian((x, y), (vx, vy), (ax, ay), Jc.copy())
        f = np.array(self._f)
        return SyncTerms(self.u.copy(), self.qdd.copy(), self.B_prime.copy(), -f, f,
                         np.array(self._desired), polar, self.condition)


def synchronizing_control(model: pin.Model, data: pin.Data, q, v, B: np.ndarray, tau_passive,
                          slip: SlipParams, origin=None, plane=(0, 1),
                          rank_tolerance: float = RANK_TOLERANCE) -> SyncTerms:
    """Evaluate the synchronization law (eq. 21) once, for any Pinocchio model.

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
    tau = np.asarray(tau_passive, float)
    law = SynchronizationLaw(model, data, B, lambda _q: tau, slip, origin, plane, rank_tolerance)
    law(np.asarray(q, float), np.asarray(v, float))
    return law.terms()


def b_prime(model: pin.Model, data: pin.Data, q, B, origin=None, plane=(0, 1)) -> np.ndarray:
    """B' = J M^-1 B at q (it does not depend on the velocity)."""
    from .com_polar import com_polar

    polar = com_polar(model, data, q, np.zeros(model.nv), origin, plane)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return polar.jacobian @ np.linalg.solve(M, B)


def biped_law(biped, slip: SlipParams) -> SynchronizationLaw:
    """The law for a :class:`~biped_slip.model.Biped` in stance (stance foot A at the origin)."""
    return SynchronizationLaw(biped.model, biped.data, biped.B, biped.springs.torque, slip)


def biped_control(biped, q, v, slip: SlipParams, **kwargs) -> SyncTerms:
    """:func:`synchronizing_control` for a :class:`~biped_slip.model.Biped` in stance."""
    return synchronizing_control(biped.model, biped.data, q, v, biped.B, biped.springs.torque(q), slip, **kwargs)
