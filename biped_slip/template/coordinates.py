"""The template's coordinates: the CoM's polar coordinates (rho, gamma) about a foot and their
rates, from the vertical (``CONVENTIONS.md``: gamma = atan2(-x, y), counter-clockwise positive),
and the maps between the SLIP's stance state (l, alpha, l_dot, alpha_dot) and the CoM's Cartesian
state relative to the foot. Pure formulas on floats or numpy arrays: the robot's
(:mod:`biped_slip.robot.com_polar`) and the SLIP's coordinates are the same ones."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError


def _polar(x, y, vx, vy, ax, ay, sqrt, atan2):
    r2 = x * x + y * y
    rho = sqrt(r2)
    rho_dot = (x * vx + y * vy) / rho
    gamma_dot = (-y * vx + x * vy) / r2
    drift_rho = (x * ax + y * ay + vx * vx + vy * vy - rho_dot * rho_dot) / rho
    drift_gamma = (-y * ax + x * ay) / r2 - 2.0 * rho_dot * gamma_dot / rho
    return rho, atan2(-x, y), rho_dot, gamma_dot, drift_rho, drift_gamma


def polar_scalars(x: float, y: float, vx: float, vy: float, ax: float, ay: float):
    """(rho, gamma, rho_dot, gamma_dot, drift_rho, drift_gamma) from the CoM's planar position,
    velocity and drift acceleration relative to the contact point (floats): the one place these
    formulas are written (:func:`~biped_slip.robot.com_polar.polar_from_cartesian`, the synchronization law and the SLIP's
    :func:`cartesian_to_polar` use it; :func:`polar_arrays` is the same for arrays)."""
    if not x * x + y * y > 0:
        raise ParameterError("the CoM coincides with the contact point: rho = 0, gamma undefined")
    return _polar(x, y, vx, vy, ax, ay, math.sqrt, math.atan2)


def polar_arrays(x, y, vx, vy, ax, ay):
    """:func:`polar_scalars` for numpy arrays (elementwise; NaN where rho = 0)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return _polar(*(np.asarray(a, float) for a in (x, y, vx, vy, ax, ay)), np.sqrt, np.arctan2)


def polar_to_cartesian(l, alpha, l_dot, alpha_dot):
    """Stance state -> CoM position and velocity relative to the foot: (x, y, vx, vy).

    Floats or numpy arrays of one shape (the result then has a leading axis of 4)."""
    s, c = np.sin(alpha), np.cos(alpha)
    return np.array([-l * s, l * c, -l_dot * s - l * alpha_dot * c, l_dot * c - l * alpha_dot * s])


def polar_to_cartesian_jacobian(l, alpha, l_dot, alpha_dot) -> np.ndarray:
    """(4, 4) derivative of :func:`polar_to_cartesian` with respect to (l, alpha, l_dot, alpha_dot)."""
    s, c = math.sin(alpha), math.cos(alpha)
    return np.array(
        [
            [-s, -l * c, 0.0, 0.0],
            [c, -l * s, 0.0, 0.0],
            [-alpha_dot * c, -l_dot * c + l * alpha_dot * s, -s, -l * c],
            [-alpha_dot * s, -l_dot * s - l * alpha_dot * c, c, -l * s],
        ]
    )


def cartesian_to_polar(x, y, vx, vy):
    """CoM position and velocity relative to the foot -> (l, alpha, l_dot, alpha_dot).

    Floats or numpy arrays; the formulas are :func:`polar_scalars`' (one copy)."""
    if all(isinstance(v, (int, float)) for v in (x, y, vx, vy)):
        return np.array(polar_scalars(float(x), float(y), float(vx), float(vy), 0.0, 0.0)[:4])
    return np.array(polar_arrays(x, y, vx, vy, 0.0, 0.0)[:4])
