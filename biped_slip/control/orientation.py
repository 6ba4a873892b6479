"""The flight's orientation: H_G is conserved, so the base's rotation follows from the shape's
motion (:func:`flight_orientation`, by quadrature), and a plan's bump on one coordinate can be chosen
so that the orientation at touchdown is the target's (:func:`close_orientation`)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from ..defaults import (
    MAX_ORIENTATION_BUMP,
    ORIENTATION_NODES,
)
from ..robot.dynamics import (
    angular_momentum_row,
    orientation_rate,
)
from ..robot.model import Biped
from .plans import QuinticPlan


def flight_angular_momentum(biped: Biped, qf, vf) -> float:
    """H_G [kg m^2/s] of the flight model's state (qf, vf)."""
    m = biped.flight_model
    return float(angular_momentum_row(m, m.createData(), qf) @ vf)


@functools.lru_cache(maxsize=8)
def _gauss_legendre(nodes: int):
    return np.polynomial.legendre.leggauss(nodes)


def flight_orientation(
    biped: Biped,
    plan: QuinticPlan,
    theta0: float,
    H: float,
    nodes: int = ORIENTATION_NODES,
    until: float | None = None,
) -> float:
    """The base orientation (stance-shank angle, Pinocchio's root rotation [rad]) at the end of
    ``plan`` (or at ``until`` [s] from take-off), from H_G conservation: theta_dot = (H - A_s .
    sigma_dot) / A_theta along the plan, integrated by Gauss-Legendre quadrature (the integrand
    does not depend on theta itself)."""
    s = biped.shape_joints
    T = plan.duration if until is None else float(until)
    x, w = _gauss_legendre(nodes)
    m = biped.flight_model
    d = m.createData()
    q = pin.neutral(m)
    sig, sig_dot, _ = plan.at_many(0.5 * T * (x + 1.0))
    total = 0.0
    for i, wi in enumerate(w):
        q[s] = sig[i]
        total += wi * orientation_rate(m, d, q, s, sig_dot[i], H)
    return float(theta0 + 0.5 * T * total)


def close_orientation(
    biped: Biped,
    plan: QuinticPlan,
    theta0: float,
    H: float,
    theta_target: float,
    coordinate: int = 1,
    tolerance: float = 1e-12,
    max_bump: float = MAX_ORIENTATION_BUMP,
):
    """The plan with the bump on shape ``coordinate`` (0: stance knee, 1: hip, 2: swing knee) that
    makes the orientation at touchdown ``theta_target`` [rad] (secant iterations).

    Returns (plan, orientation miss [rad]); the miss is not zero where no bump within
    +-``max_bump`` [rad] (:data:`~biped_slip.defaults.MAX_ORIENTATION_BUMP`) closes it (the
    caller then lands with an impact).
    """

    def with_b(b):
        bump = np.array(plan.bump, float)  # the other coordinates' bumps stay as they are
        bump[coordinate] = b
        return plan.with_bump(bump)

    def miss(b):
        return flight_orientation(biped, with_b(b), theta0, H) - theta_target

    b0, b1 = 0.0, 0.05
    f0, f1 = miss(b0), miss(b1)
    for _ in range(30):
        if abs(f1) <= tolerance or f1 == f0:
            break
        b0, b1, f0 = b1, b1 - f1 * (b1 - b0) / (f1 - f0), f1
        b1 = float(np.clip(b1, -max_bump, max_bump))
        f1 = miss(b1)
    if abs(f0) < abs(f1):
        b1, f1 = b0, f0
    return with_b(b1), float(f1)


# ---------------------------------------------------------------------------- the landing foot, guided
