"""The robot's state at touchdown, matched to the SLIP's CoM state (section IV).

* q0: least-squares inverse kinematics that puts the CoM at (rho, gamma) = (l0, alpha_td),
  as close as possible to the SRDF's named touchdown posture, with the swing foot above the
  ground and no knee hyperextension (q2 <= 0, q4 <= 0);
* qd0: the minimum-kinetic-energy rates (mass-matrix-weighted least norm, rotors included)
  with J_com qd = v_com; optionally zero angular momentum about the CoM as well.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from .com_polar import com_polar
from .errors import ParameterError, UnreachableError
from .model import symmetric_from_upper
from .slip import SlipParams, polar_to_cartesian


@dataclass(frozen=True)
class InitialStateOptions:
    """Options of the touchdown-state search.

    posture : SRDF posture the IK stays close to.  swing_foot_clearance : [m], minimum height
    of the swing foot D.  zero_angular_momentum : add L_com = 0 to the velocity conditions.
    tolerance : [m, rad], accepted CoM position error of the IK.
    """

    posture: str = "touchdown"
    swing_foot_clearance: float = 0.02
    zero_angular_momentum: bool = False
    tolerance: float = 1e-12

    def __post_init__(self):
        if self.swing_foot_clearance < 0:
            raise ParameterError(f"swing_foot_clearance = {self.swing_foot_clearance} m: must be >= 0")


def reference_posture(biped, name: str = "touchdown") -> np.ndarray:
    """A named SRDF posture, in paper coordinates."""
    postures = biped.description.postures
    if name not in postures:
        raise ParameterError(
            f"no posture {name!r} in {biped.description.srdf_path.name}; postures: {', '.join(postures)}"
        )
    q = np.zeros(biped.n)
    for joint, value in postures[name].items():
        jid = biped.model.getJointId(joint)
        q[biped.model.joints[jid].idx_q] = value
    return biped.to_paper(q)


def _link_part(biped, q_paper):
    """The series variant's motor angles follow their links (relaxed springs)."""
    if biped.is_series:
        q_paper = q_paper.copy()
        q_paper[4:7] = [q_paper[2] - q_paper[0], q_paper[1], q_paper[3]]
    return q_paper


def swing_foot_height(biped, q_pin) -> tuple[float, np.ndarray]:
    """Height [m] of the swing foot D and its gradient on Pinocchio's coordinates."""
    fid = biped.frame_id("swing_foot")
    pin.computeJointJacobians(biped.model, biped.data, q_pin)
    pin.updateFramePlacements(biped.model, biped.data)
    J = pin.getFrameJacobian(biped.model, biped.data, fid, pin.LOCAL_WORLD_ALIGNED)
    return float(biped.data.oMf[fid].translation[1]), J[1]


def solve_touchdown_posture(
    biped, rho: float, gamma: float, options: InitialStateOptions = InitialStateOptions()
) -> np.ndarray:
    """q0 (paper coordinates) with the CoM at (rho [m], gamma [rad]) about the stance foot.

    Raises
    ------
    UnreachableError : no admissible posture reaches the target (message: the reachable range).
    """
    q_ref = reference_posture(biped, options.posture)[:4]
    n4 = 4
    T4 = biped.T

    def full(x):
        q = np.zeros(biped.n)
        q[:4] = x
        return _link_part(biped, q)

    def pinq(x):
        return biped.to_pinocchio(full(x))

    def polar(x):
        return com_polar(biped.model, biped.data, pinq(x), np.zeros(biped.n))

    def grad_paper(g_pin):  # gradient on pinocchio coordinates -> on q1..q4
        qfull = np.eye(biped.n)[:, :n4]
        if biped.is_series:
            qfull[4, 0], qfull[4, 2], qfull[5, 1], qfull[6, 3] = -1, 1, 1, 1
        return g_pin @ T4 @ qfull

    def eq(x):
        p = polar(x)
        return np.array([p.rho - rho, np.arctan2(np.sin(p.gamma - gamma), np.cos(p.gamma - gamma))])

    def eq_jac(x):
        p = polar(x)
        return np.vstack([grad_paper(p.jacobian_rho), grad_paper(p.jacobian_gamma)])

    def ineq(x):  # >= 0
        h, _ = swing_foot_height(biped, pinq(x))
        return np.array([h - options.swing_foot_clearance, -x[1], -x[3]])

    def ineq_jac(x):
        _, g = swing_foot_height(biped, pinq(x))
        return np.vstack([grad_paper(g), [0, -1, 0, 0], [0, 0, 0, -1]])

    constraints = [{"type": "eq", "fun": eq, "jac": eq_jac}, {"type": "ineq", "fun": ineq, "jac": ineq_jac}]
    res = minimize(
        lambda x: 0.5 * np.sum((x - q_ref) ** 2),
        q_ref,
        jac=lambda x: x - q_ref,
        constraints=constraints,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 300},
    )
    x = res.x
    # polish the two equality constraints with minimum-norm Gauss-Newton steps
    for _ in range(10):
        r = eq(x)
        if np.max(np.abs(r)) <= options.tolerance:
            break
        x = x - np.linalg.pinv(eq_jac(x)) @ r
    if not (
        np.all(np.isfinite(x)) and np.max(np.abs(eq(x))) <= max(options.tolerance, 1e-10) and np.all(ineq(x) >= -1e-9)
    ):
        lo, hi = reachable_rho(biped, gamma, options)
        raise UnreachableError(
            f"no admissible posture puts the CoM at rho = {rho:.4g} m, gamma = {gamma:.4g} rad "
            f"(swing foot >= {options.swing_foot_clearance} m above ground, knees not hyperextended): "
            f"at gamma = {gamma:.4g} rad the reachable CoM distance is {lo:.4f} to {hi:.4f} m"
        )
    return full(x)


def reachable_rho(biped, gamma: float, options: InitialStateOptions = InitialStateOptions()):
    """(min, max) CoM distance [m] from the stance foot at angle ``gamma``, over admissible postures."""
    out = []
    for sign in (1.0, -1.0):
        best = None
        for start in (reference_posture(biped, options.posture)[:4], np.array([gamma, -0.05, gamma, -0.5])):

            def fun(x, sign=sign):
                q = np.zeros(biped.n)
                q[:4] = x
                p = com_polar(biped.model, biped.data, biped.to_pinocchio(_link_part(biped, q)), np.zeros(biped.n))
                return sign * -p.rho, p

            def gamma_c(x):
                p = fun(x)[1]
                return np.arctan2(np.sin(p.gamma - gamma), np.cos(p.gamma - gamma))

            def ineq(x):
                q = np.zeros(biped.n)
                q[:4] = x
                h, _ = swing_foot_height(biped, biped.to_pinocchio(_link_part(biped, q)))
                return np.array([h - options.swing_foot_clearance, -x[1], -x[3]])

            r = minimize(
                lambda x: fun(x)[0],
                start,
                method="SLSQP",
                constraints=[{"type": "eq", "fun": gamma_c}, {"type": "ineq", "fun": ineq}],
            )
            if r.success and (best is None or r.fun < best):
                best = r.fun
        out.append(sign * -best if best is not None else float("nan"))
    return min(out), max(out)


#: A posture is singular for the touchdown rates when the conditions' Gram matrix A M^-1 A^T has
#: a condition number above this (e.g. straight legs: the CoM cannot move vertically).
SINGULAR_CONDITION = 1e10


def touchdown_velocity(
    biped, q_paper, com_velocity, zero_angular_momentum: bool = False, angular_momentum: float | None = None
) -> np.ndarray:
    """qd0 (paper coordinates): least kinetic energy with J_com qd = ``com_velocity`` [m/s], and
    the angular momentum about the CoM H_G = ``angular_momentum`` [kg m^2/s] when given (0 with
    ``zero_angular_momentum``).

    Raises
    ------
    UnreachableError : at a singular posture no joint rates give that CoM velocity (straight
        legs, for one); the message names the posture.
    """
    q = biped.to_pinocchio(q_paper)
    M = symmetric_from_upper(pin.crba(biped.model, biped.data, q))
    J = pin.jacobianCenterOfMass(biped.model, biped.data, q)[:2]
    A, b = J, np.asarray(com_velocity, float)
    if zero_angular_momentum or angular_momentum is not None:
        Ag = pin.computeCentroidalMap(biped.model, biped.data, q)
        A = np.vstack([J, Ag[5]])
        b = np.append(b, 0.0 if angular_momentum is None else float(angular_momentum))
    MinvAt = np.linalg.solve(M, A.T)
    G = A @ MinvAt
    cond = np.linalg.cond(G)
    if not cond < SINGULAR_CONDITION:
        what = "CoM velocity and angular momentum" if len(b) == 3 else "CoM velocity"
        raise UnreachableError(
            f"posture q = ({', '.join(f'{x:.4g}' for x in np.asarray(q_paper)[:4])}) rad is singular: the "
            f"{what} conditions have rank {np.linalg.matrix_rank(G, tol=1e-10 * np.max(np.abs(G)))} of {len(b)} "
            f"(condition {cond:.2g}), so no joint rates give the SLIP's CoM velocity; bend a knee "
            "(q2 or q4 < 0) or tilt a leg"
        )
    v = MinvAt @ np.linalg.solve(G, b)
    return biped.to_paper(q, v)[1]


def initial_state(
    biped, slip_touchdown, slip: SlipParams, q0=None, options: InitialStateOptions = InitialStateOptions()
):
    """Robot touchdown state (q0, qd0), paper coordinates, whose CoM matches the SLIP's.

    ``slip_touchdown`` = [l, alpha, l_dot, alpha_dot]; ``q0`` (paper coordinates) replaces the IK.
    """
    l, alpha, l_dot, alpha_dot = (float(x) for x in slip_touchdown)
    if q0 is None:
        q0 = solve_touchdown_posture(biped, l, alpha, options)
    else:
        q0 = np.asarray(q0, float)
        if q0.shape == (4,) and biped.is_series:
            q0 = _link_part(biped, np.concatenate([q0, np.zeros(3)]))
        if q0.shape != (biped.n,) or not np.all(np.isfinite(q0)):
            raise ParameterError(f"q0 = {q0}: it needs 4 finite angles [rad] (q1, q2, q3, q4)")
    vc = polar_to_cartesian(l, alpha, l_dot, alpha_dot)[2:]
    qd0 = touchdown_velocity(biped, q0, vc, options.zero_angular_momentum)
    return q0, qd0
