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

from .. import defaults
from ..errors import ParameterError, UnreachableError
from ..template.coordinates import polar_to_cartesian
from ..template.slip import SlipParams
from .com_polar import com_polar
from .dynamics import frame_motion, least_kinetic_energy_rates


@dataclass(frozen=True)
class InitialStateOptions:
    """Options of the touchdown-state search.

    posture : SRDF posture the IK stays close to.  swing_foot_clearance : [m], minimum height
    of the swing foot D.  zero_angular_momentum : add L_com = 0 to the velocity conditions.
    tolerance : [m, rad], accepted CoM position error of the IK.
    """

    posture: str = defaults.TOUCHDOWN_POSTURE
    swing_foot_clearance: float = defaults.SWING_FOOT_CLEARANCE
    zero_angular_momentum: bool = False
    tolerance: float = 1e-12

    def __post_init__(self):
        if self.swing_foot_clearance < 0:
            raise ParameterError(f"swing_foot_clearance = {self.swing_foot_clearance} m: must be >= 0")


def reference_posture(biped, name: str = defaults.TOUCHDOWN_POSTURE) -> np.ndarray:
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
    """The full posture from its link coordinates: a series robot's motor output angles follow
    their links (relaxed springs, deflection zero)."""
    if not biped.is_series:
        return q_paper
    q = biped.to_pinocchio(q_paper)
    sp = biped.springs
    q[sp.motor_q] = q[sp.link_q] + sp.free
    return biped.to_paper(q)


def link_posture(biped, x) -> np.ndarray:
    """The full paper posture with link coordinates ``x`` (series motors relaxed)."""
    q = np.zeros(biped.n)
    q[biped.link_coordinates] = x
    return _link_part(biped, q)


def _knees(biped) -> list[int]:
    """Positions of the knees (q2, q4) among the link coordinates."""
    links = list(biped.link_coordinates)
    return [links.index(biped.coordinate_names.index(k)) for k in ("q2", "q4")]


def swing_foot_height(biped, q_pin) -> tuple[float, np.ndarray]:
    """Height [m] of the swing foot D and its gradient on Pinocchio's coordinates."""
    p, _, J = frame_motion(biped.model, biped.data, biped.frame_id("swing_foot"), q_pin)
    return float(p[1]), J[1]


def solve_touchdown_posture(
    biped, rho: float, gamma: float, options: InitialStateOptions = InitialStateOptions()
) -> np.ndarray:
    """q0 (paper coordinates) with the CoM at (rho [m], gamma [rad]) about the stance foot.

    Raises
    ------
    UnreachableError : no admissible posture reaches the target (message: the reachable range).
    """
    links = biped.link_coordinates
    q_ref = reference_posture(biped, options.posture)[links]
    # the full posture is affine in the link coordinates: its Jacobian, once
    base = link_posture(biped, np.zeros(links.size))
    P = np.column_stack([link_posture(biped, e) - base for e in np.eye(links.size)])

    def full(x):
        return link_posture(biped, x)

    def pinq(x):
        return biped.to_pinocchio(full(x))

    def polar(x):
        return com_polar(biped.model, biped.data, pinq(x), np.zeros(biped.n))

    def grad_paper(g_pin):  # gradient on pinocchio coordinates -> on the link coordinates
        return g_pin @ biped.T @ P

    knees = _knees(biped)  # q2, q4 (flexion negative) among the link coordinates
    knee_rows = -np.eye(links.size)[knees]

    torso = biped.torso_row  # a torso: at the pitch its task holds (upright by default)
    torso_target = None if torso is None else biped.options.torso_task.pitch

    def eq(x):
        p = polar(x)
        r = [p.rho - rho, np.arctan2(np.sin(p.gamma - gamma), np.cos(p.gamma - gamma))]
        if torso is not None:
            r.append(float(torso @ pinq(x)) - torso_target)
        return np.array(r)

    def eq_jac(x):
        p = polar(x)
        rows = [grad_paper(p.jacobian_rho), grad_paper(p.jacobian_gamma)]
        if torso is not None:
            rows.append(grad_paper(torso))
        return np.vstack(rows)

    def ineq(x):  # >= 0
        h, _ = swing_foot_height(biped, pinq(x))
        return np.array([h - options.swing_foot_clearance, *(-x[knees])])

    def ineq_jac(x):
        _, g = swing_foot_height(biped, pinq(x))
        return np.vstack([grad_paper(g), knee_rows])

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
    links, knees = biped.link_coordinates, _knees(biped)
    reference = reference_posture(biped, options.posture)[links]
    straighter = reference.copy()  # both thighs along gamma, the knees nearly straight
    names = [biped.coordinate_names[i] for i in links]
    for name, value in (("q1", gamma), ("q2", -0.05), ("q3", gamma), ("q4", -0.5)):
        straighter[names.index(name)] = value
    for sign in (1.0, -1.0):
        best = None
        for start in (reference, straighter):

            def fun(x, sign=sign):
                p = com_polar(biped.model, biped.data, biped.to_pinocchio(link_posture(biped, x)), np.zeros(biped.n))
                return sign * -p.rho, p

            def gamma_c(x):
                p = fun(x)[1]
                return np.arctan2(np.sin(p.gamma - gamma), np.cos(p.gamma - gamma))

            def ineq(x):
                h, _ = swing_foot_height(biped, biped.to_pinocchio(link_posture(biped, x)))
                return np.array([h - options.swing_foot_clearance, *(-x[knees])])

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


def touchdown_velocity(
    biped,
    q_paper,
    com_velocity,
    zero_angular_momentum: bool = False,
    angular_momentum: float | None = None,
    torso_rate: float | None = 0.0,
) -> np.ndarray:
    """qd0 (paper coordinates): least kinetic energy with J_com qd = ``com_velocity`` [m/s], and
    the angular momentum about the CoM H_G = ``angular_momentum`` [kg m^2/s] when given (0 with
    ``zero_angular_momentum``); a robot with a torso also has its pitch rate = ``torso_rate``
    [rad/s] (None: free).

    Raises
    ------
    UnreachableError : at a singular posture no joint rates give that CoM velocity (straight
        legs, for one); the message names the posture.
    """
    q = biped.to_pinocchio(q_paper)
    M = pin.crba(biped.model, biped.data, q)
    J = pin.jacobianCenterOfMass(biped.model, biped.data, q)[:2]
    A, b = J, np.asarray(com_velocity, float)
    if zero_angular_momentum or angular_momentum is not None:
        Ag = pin.computeCentroidalMap(biped.model, biped.data, q)
        A = np.vstack([J, Ag[5]])
        b = np.append(b, 0.0 if angular_momentum is None else float(angular_momentum))
    torso = biped.torso_row is not None and torso_rate is not None
    if torso:  # a torso: its pitch rate too
        A = np.vstack([A, biped.torso_row])
        b = np.append(b, float(torso_rate))
    v, G = least_kinetic_energy_rates(M, A, b)
    if v is None:
        cond = np.linalg.cond(G)
        what = (
            "CoM velocity"
            + (", angular momentum" if zero_angular_momentum or angular_momentum is not None else "")
            + (", torso rate" if torso else "")
        )
        raise UnreachableError(
            f"posture q = ({', '.join(f'{x:.4g}' for x in np.asarray(q_paper)[biped.link_coordinates])}) rad is singular: the "
            f"{what} conditions have rank {np.linalg.matrix_rank(G, tol=1e-10 * np.max(np.abs(G)))} of {len(b)} "
            f"(condition {cond:.2g}), so no joint rates give the SLIP's CoM velocity; bend a knee "
            "(q2 or q4 < 0) or tilt a leg"
        )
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
        links = biped.link_coordinates
        if q0.shape == links.shape and biped.is_series:
            q0 = link_posture(biped, q0)
        if q0.shape != (biped.n,) or not np.all(np.isfinite(q0)):
            names = ", ".join(biped.coordinate_names[i] for i in links)
            raise ParameterError(f"q0 = {q0}: it needs {links.size} finite angles [rad] ({names})")
    vc = polar_to_cartesian(l, alpha, l_dot, alpha_dot)[2:]
    qd0 = touchdown_velocity(biped, q0, vc, options.zero_angular_momentum)
    return q0, qd0
