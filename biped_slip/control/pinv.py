"""The synchronization law of the paper (section III): make the CoM obey the SLIP's stance dynamics.

For any Pinocchio model with actuation matrix B and passive generalized forces tau_passive
(springs), at a state (q, v)::

    M qdd + h = B u,        h = nle(q, v) - tau_passive                     (eq. 2, 6)
    [rho_ddot, gamma_ddot] = f + B' u                                         (eq. 15-18)
        f  = drift - J M^-1 h,   B' = J M^-1 B,   C' = -f
    u = pinv(B') (C' - D_slip^-1 C_slip)  at the robot's own (rho, gamma, rho_dot, gamma_dot)   (eq. 21)

so the CoM's polar accelerations equal the SLIP's. u is the motor (rotor-side) torque in [N m]
when B includes the gear ratio. When B' has no rank (the series-elastic robot: the motors act
on no coordinate the CoM depends on), :class:`SynchronizationImpossible` is raised.

pinv(B') is the closed form B'^T (B' B'^T)^-1 while the 2 x 2 Gram matrix B' B'^T is well
conditioned (det >= GRAM_TOLERANCE trace^2); below that (a rank-1 B', e.g. one motor) it is a true
SVD pseudo-inverse, and :attr:`SyncTerms.pseudo_inverse` says which was used.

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

from ..defaults import GRAM_TOLERANCE, RANK_TOLERANCE
from ..errors import ParameterError, SynchronizationImpossible
from ..robot.actuators import bounds_at
from ..robot.com_polar import ComPolar, com_polar, polar_from_cartesian
from ..robot.records import ActuatorLimits
from ..template.coordinates import polar_scalars
from ..template.slip import SlipParams, slip_accelerations, stance_accelerations
from .allocation import (
    MIN_NORM,
    allocation_weights,
    check_allocation,
    minimax_shift,
    minimax_shift_1d,
    null_basis,
    null_direction,
)

# RANK_TOLERANCE: B' is taken as zero (no rank) when ||B'|| <= RANK_TOLERANCE ||J|| ||M^-1 B||.
# GRAM_TOLERANCE: the closed-form pseudo-inverse is used while det(B' B'^T) >= GRAM_TOLERANCE
# trace(B' B'^T)^2 (B''s singular values differ by less than a factor 1e6); below, an SVD
# pseudo-inverse that drops singular values under sqrt(GRAM_TOLERANCE) of the largest.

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
    f: np.ndarray  # (2,) drift of (rho, gamma) at u = 0; the paper's C' = -f
    slip_acceleration: np.ndarray  # (2,) -D_slip^-1 C_slip at (rho, gamma, rho_dot, gamma_dot)
    polar: ComPolar
    condition: float  # condition number of diag(1/rho, 1) B'
    pseudo_inverse: str = "closed_form"  # or "svd" where B' B'^T is (nearly) singular

    @property
    def com_acceleration(self) -> np.ndarray:
        """(2,) CoM acceleration [m/s^2] in the plane."""
        return self.polar.com_drift + self.polar.com_jacobian @ self.qdd


class SynchronizationLaw:
    """The law (eq. 21) for one Pinocchio model, evaluated fast and repeatedly.

    Parameters
    ----------
    model, data
        Pinocchio model (armature included in its mass matrix) and its data.
    B
        (nv, nu) actuation matrix, from u to generalized forces.
    passive_torque
        A function of q giving the (nv,) passive generalized forces [N m] (springs); None for none.
    slip
        The template whose stance dynamics the CoM must follow.
    origin
        (3,) contact point [m] (default the world origin).
    plane
        (horizontal, vertical) axis indices, as in :func:`biped_slip.robot.com_polar.com_polar`.

    Notes
    -----
    Calling ``law(q, v)`` returns qdd and leaves ``u``, ``com_acceleration``, ``condition``, ``rho``
    and the other intermediate quantities in attributes; :meth:`terms` packs the last evaluation
    into a :class:`SyncTerms`.
    It is a :class:`~biped_slip.control.ControlLaw`, time-invariant unless the feedback is on.

    Feedback (off by default, as in the paper): with ``feedback_frequency`` w > 0 [rad/s] and a
    ``reference(t) -> (l, alpha, l_dot, alpha_dot)`` SLIP trajectory, the desired polar
    accelerations gain w^2 (reference - (rho, gamma)) + 2 zeta w (its rate), ``zeta`` being
    ``feedback_damping``, so model errors and drift do not accumulate.

    ``limits`` (one :class:`~biped_slip.robot.records.ActuatorLimits` per motor) clip u to the motors'
    bounds at their rotor speeds B^T v (:attr:`saturated` says which clipped); ``allocation``
    spends the null space of B' (:mod:`biped_slip.control.allocation`); ``shift_profile(t)`` [N m]
    adds the planned null-space shift of "minimax-planned".
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        B: np.ndarray,
        passive_torque: Callable | None,
        slip: SlipParams,
        origin=None,
        plane=(0, 1),
        rank_tolerance: float = RANK_TOLERANCE,
        gram_tolerance: float = GRAM_TOLERANCE,
        reference: Callable | None = None,
        feedback_frequency: float = 0.0,
        feedback_damping: float = 1.0,
        limits=None,
        allocation: str = MIN_NORM,
        shift_profile: Callable | None = None,
        torso=None,
    ):
        self.model, self.data, self.slip = model, data, slip
        #: the torso task (:class:`~biped_slip.control.torso.TorsoLawTask`), second in priority
        self.torso = torso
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
        self._o = (float(self.origin[h]), float(self.origin[vert]))
        self.rank_tolerance = rank_tolerance
        self.gram_tolerance = gram_tolerance
        if feedback_frequency < 0 or feedback_damping < 0:
            raise ParameterError(
                f"feedback frequency {feedback_frequency} rad/s and damping {feedback_damping}: both must be >= 0"
            )
        if feedback_frequency > 0 and reference is None:
            raise ParameterError("synchronization feedback needs a reference SLIP trajectory (reference=...)")
        self.reference = reference if feedback_frequency > 0 else None
        self.kp, self.kd = feedback_frequency**2, 2.0 * feedback_damping * feedback_frequency
        self.u = np.zeros(self.B.shape[1])
        self.qdd = np.zeros(model.nv)
        self._bp = (np.zeros(self.B.shape[1]), np.zeros(self.B.shape[1]))
        self._G = (0.0, 0.0, 0.0)
        self.pseudo_inverse = "closed_form"
        self._zero = np.zeros(model.nv)
        self._Bh = np.zeros((model.nv, self.B.shape[1] + 1))  # [B | h]: one product with M^-1
        self._Bh[:, :-1] = self.B
        self._h = self._Bh[:, -1]  # a view: h is written into [B | h] in place
        self._nu = self.B.shape[1]
        # trace(B' B'^T) above which the full rank test is skipped: set by the first call (which
        # always runs it) to 1e-12 of that call's trace
        self._tr_check = math.inf
        self.k_over_m = slip.stiffness / slip.mass
        self.l0, self.g = slip.leg_length, slip.gravity
        self._extended = slip.extended
        self.allocation = check_allocation(allocation)
        self.shift_profile = shift_profile
        self._t = 0.0
        self.limits = _check_limits(limits, self._nu)
        self._weights = allocation_weights(self.limits, self._nu)
        self._limited = any(lim.torque_limited for lim in self.limits)
        self._speed_dependent = any(
            math.isfinite(lim.no_load_speed) or math.isfinite(lim.peak_power) for lim in self.limits
        )
        self._static_bounds: tuple[list, list] = (
            bounds_at(self.limits, [0.0] * self._nu) if self.limits else ([-math.inf] * self._nu, [math.inf] * self._nu)
        )
        #: whether each motor was at a bound at the last evaluation
        self.saturated = [False] * self._nu
        self._finish = self._allocate if (self.allocation != MIN_NORM or self._limited) else None

    def __call__(self, q, v, t: float = 0.0) -> np.ndarray:
        m, d = self.model, self.data
        self._t = t
        Minv = pin.computeMinverse(m, d, q)  # full and symmetric (pin >= 3.4)
        h = self._h
        h[:] = pin.nonLinearEffects(m, d, q, v)
        if self.passive is not None:
            h -= self.passive(q)
        # CoM, its velocity and drift (acceleration at qdd = 0); then its Jacobian on those kinematics
        pin.centerOfMass(m, d, q, v, self._zero)
        Jc = pin.jacobianCenterOfMass(m, d, False)[self._rows]
        i, j = self.axes
        # Python floats from here on (numpy scalars make every operation several times slower)
        c, vc, ac = d.com[0].tolist(), d.vcom[0].tolist(), d.acom[0].tolist()
        x, y, vx, vy, ax, ay = c[i] - self._o[0], c[j] - self._o[1], vc[i], vc[j], ac[i], ac[j]
        rho, gamma, rho_dot, gamma_dot, drift_rho, drift_gamma = polar_scalars(x, y, vx, vy, ax, ay)
        r2 = x * x + y * y
        MinvBh = Minv @ self._Bh  # [M^-1 B | M^-1 h]
        # the 2 x (nu + 1) algebra in Python floats: rows d(rho, gamma)/d(x, y) applied to Jc M^-1 [B | h]
        cx, cy = (Jc @ MinvBh).tolist()
        xr, yr, xg, yg = x / rho, y / rho, x / r2, y / r2
        rr = [xr * a + yr * b for a, b in zip(cx, cy)]
        rg = [xg * b - yg * a for a, b in zip(cx, cy)]
        nu = self._nu
        br, bg = rr[:nu], rg[:nu]  # the rows of B'
        f_rho, f_gamma = drift_rho - rr[nu], drift_gamma - rg[nu]
        # SLIP stance accelerations (eq. 8-10) at the robot's own polar state
        if self._extended:  # hysteresis, hip torque, a decaying rest length: the one definition
            d_rho, d_gamma = stance_accelerations(self.slip, rho, gamma, rho_dot, gamma_dot, t)
        else:
            d_rho, d_gamma = slip_accelerations(rho, gamma, rho_dot, gamma_dot, self.k_over_m, self.l0, self.g)
        if self.reference is not None:  # PD on the synchronization error, toward the SLIP's trajectory
            l_ref, a_ref, ld_ref, ad_ref = self.reference(t)
            d_rho += self.kp * (l_ref - rho) + self.kd * (ld_ref - rho_dot)
            d_gamma += self.kp * (a_ref - gamma) + self.kd * (ad_ref - gamma_dot)
        g00 = g01 = g11 = 0.0
        for a, b in zip(br, bg):
            g00, g01, g11 = g00 + a * a, g01 + a * b, g11 + b * b
        tr = g00 + g11
        if not tr > self._tr_check:  # B' small against its size at the first call: the full test
            J = np.array([[x / rho, y / rho], [-y / r2, x / r2]]) @ Jc
            MinvB = MinvBh[:, :nu]
            scale = self.rank_tolerance * math.sqrt(np.vdot(J, J) * np.vdot(MinvB, MinvB))
            if not tr > scale * scale:
                norm = math.sqrt(max(tr, 0.0))
                raise SynchronizationImpossible(f"{SERIES_EXPLANATION} (||B'|| = {norm:.3g})", norm)
            if self._tr_check == math.inf:
                self._tr_check = 1e-12 * tr
        det = g00 * g11 - g01 * g01
        r0, r1 = d_rho - f_rho, d_gamma - f_gamma
        if det >= self.gram_tolerance * tr * tr:
            c0, c1 = (g11 * r0 - g01 * r1) / det, (g00 * r1 - g01 * r0) / det
            u = [a * c0 + b * c1 for a, b in zip(br, bg)]
            self.pseudo_inverse = "closed_form"
        else:  # B' (nearly) rank 1: the closed form would divide by ~0
            u = (np.linalg.pinv(np.array([br, bg]), rcond=math.sqrt(self.gram_tolerance)) @ [r0, r1]).tolist()
            self.pseudo_inverse = "svd"
        if self.torso is not None:  # the torso's PD in B''s null space
            u = self.torso.apply(u, br, bg, MinvBh, q, v)
        if self._finish is not None:
            u = self._finish(u, br, bg, (r0, r1), v, cx, cy, (ax, ay), rho)
        u.append(-1.0)
        w = np.array(u)
        qdd = MinvBh @ w  # M^-1 (B u - h)
        self.u, self.qdd = w[:nu], qdd
        self._bp, self._G = (br, bg), (g00, g01, g11)
        self._f, self._desired = (f_rho, f_gamma), (d_rho, d_gamma)
        self.rho, self.gamma, self.rho_dot, self.gamma_dot = rho, gamma, rho_dot, gamma_dot
        self._cart = (x, y, vx, vy, ax, ay, Jc)
        return qdd

    # ------------------------------------------------------------------ null space and limits
    def bounds(self, v) -> tuple[list, list]:
        """(lo, hi) [N m] per motor at the state's rotor speeds omega = B^T v (see
        :func:`~biped_slip.robot.actuators.bounds_at`)."""
        if not self._speed_dependent:
            return self._static_bounds
        return bounds_at(self.limits, (self.B.T @ v).tolist())

    def _exact(self, u, br, bg) -> list:
        """The allocation's exact solution from the minimum-norm one ``u``."""
        if self.allocation == MIN_NORM:
            return u
        rows = [br, bg]
        if self.torso is not None and self.torso.state.reachable:  # keep the torso task too
            rows.append(self.torso.b.tolist())
        if self._nu == 3 and len(rows) == 2 and self.pseudo_inverse == "closed_form":
            n = null_direction(br, bg)
            w = self._weights
            s = minimax_shift_1d([a / c for a, c in zip(u, w)], [a / c for a, c in zip(n, w)])
            if self.shift_profile is not None:  # the planned part, along the same unit direction
                s += float(self.shift_profile(self._t))
            return [a + s * b for a, b in zip(u, n)]
        N = null_basis(np.array(rows))
        if N.shape[1] == 0:
            return u
        return (np.asarray(u) + N @ minimax_shift(u, N, self._weights)).tolist()

    def _allocate(self, u, br, bg, r, v, cx, cy, a, rho) -> list:
        """The null space spent as ``allocation`` says, then each torque clipped to its motor's
        bounds (a motor gives what it can; :attr:`saturated` says which were clipped)."""
        u = self._exact(u, br, bg)
        if not self._limited:
            return u
        lo, hi = self.bounds(v)
        out = [min(max(x, l), h) for x, l, h in zip(u, lo, hi)]
        self.saturated = [o != x for o, x in zip(out, u)]
        return out

    @property
    def B_prime(self) -> np.ndarray:
        """(2, nu) B' of the last evaluation."""
        return np.array(self._bp)

    @property
    def com_acceleration(self) -> np.ndarray:
        """(2,) CoM acceleration [m/s^2] of the last evaluation."""
        x, y, vx, vy, ax, ay, Jc = self._cart
        return np.array([ax, ay]) + Jc @ self.qdd

    @property
    def condition(self) -> float:
        """Condition number of diag(1/rho, 1) B' (rows in comparable units) of the last evaluation,
        from its 2 x 2 Gram matrix in closed form."""
        (g00, g01, g11), rho = self._G, self.rho
        a, bb, cc = g00 / (rho * rho), g01 / rho, g11
        half_tr, dw = 0.5 * (a + cc), a * cc - bb * bb
        disc = math.sqrt(max(half_tr * half_tr - dw, 0.0))
        lo = half_tr - disc
        return math.sqrt((half_tr + disc) / lo) if lo > 0 else math.inf

    def terms(self) -> SyncTerms:
        """The last evaluation as a :class:`SyncTerms` (with every intermediate quantity)."""
        x, y, vx, vy, ax, ay, Jc = self._cart
        polar = polar_from_cartesian((x, y), (vx, vy), (ax, ay), Jc.copy())
        return SyncTerms(
            self.u.copy(),
            self.qdd.copy(),
            self.B_prime.copy(),
            np.array(self._f),
            np.array(self._desired),
            polar,
            self.condition,
            self.pseudo_inverse,
        )


def _check_limits(limits, nu: int) -> tuple:
    """``limits`` as a tuple of nu :class:`~biped_slip.robot.records.ActuatorLimits` (None: no limits)."""
    if limits is None:
        return ()
    limits = tuple(limits)
    if len(limits) != nu or not all(isinstance(lim, ActuatorLimits) for lim in limits):
        raise ParameterError(f"limits: one ActuatorLimits per motor ({nu}), got {limits!r}")
    return limits


def _constant_forces(model: pin.Model, tau_passive) -> Callable:
    """A passive-force function of q that returns ``tau_passive`` (validated: nv finite values)."""
    tau = np.asarray(tau_passive, float)
    if tau.shape != (model.nv,) or not np.all(np.isfinite(tau)):
        raise ParameterError(f"tau_passive must be {model.nv} finite generalized forces [N m] (or None), got {tau}")

    def passive(_q):
        return tau

    return passive


def synchronizing_control(
    model: pin.Model,
    data: pin.Data,
    q,
    v,
    B: np.ndarray,
    tau_passive,
    slip: SlipParams,
    origin=None,
    plane=(0, 1),
    rank_tolerance: float = RANK_TOLERANCE,
) -> SyncTerms:
    """Evaluate the synchronization law (eq. 21) once, for any Pinocchio model.

    Parameters
    ----------
    model, data : Pinocchio model (armature included in its mass matrix) and data.
    q, v : state.  B : (nv, nu) actuation matrix.  tau_passive : (nv,) spring torques [N m], or
    None for none.
    slip : the template whose stance dynamics the CoM must follow.
    origin, plane : the contact point and the sagittal plane, as in :func:`com_polar`.

    Raises
    ------
    SynchronizationImpossible : B' has no rank (its norm is in the exception).
    """
    passive = None if tau_passive is None else _constant_forces(model, tau_passive)
    law = SynchronizationLaw(model, data, B, passive, slip, origin, plane, rank_tolerance)
    law(np.asarray(q, float), np.asarray(v, float))
    return law.terms()


def b_prime(model: pin.Model, data: pin.Data, q, B, origin=None, plane=(0, 1)) -> np.ndarray:
    """B' = J M^-1 B at q (it does not depend on the velocity)."""
    polar = com_polar(model, data, q, np.zeros(model.nv), origin, plane)
    M = pin.crba(model, data, q)
    return polar.jacobian @ np.linalg.solve(M, B)
