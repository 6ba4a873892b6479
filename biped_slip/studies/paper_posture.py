"""The paper's posture: which touchdown posture reproduces both of the paper's no-spring peaks (74 N m
with rotor inertia, 27 N m without) at once."""

from __future__ import annotations

import math

import numpy as np

from ..control.laws import biped_law
from ..errors import ParameterError
from ..robot.com_polar import com_polar
from ..robot.initial_state import touchdown_velocity
from ..robot.model import build_biped
from ..sim import simulate_robot_stance
from ..template.coordinates import polar_to_cartesian
from ..template.gait import find_periodic_gait


def _posture_for_swing_leg(biped, q3, q4, rho, gamma, guess):
    """q1, q2 [rad] putting the CoM at (rho, gamma) with the swing leg at (q3, q4) (Gauss-Newton)."""
    x = np.array(guess, float)
    data = biped.model.createData()
    for _ in range(30):
        q = biped.to_pinocchio(np.array([x[0], x[1], q3, q4]))
        p = com_polar(biped.model, data, q, np.zeros(4))
        r = np.array([p.rho - rho, p.gamma - gamma])
        if np.max(np.abs(r)) < 1e-12:
            return x
        J = np.vstack([p.jacobian_rho @ biped.T, p.jacobian_gamma @ biped.T])[:, :2]
        x = x - np.linalg.lstsq(J, r, rcond=None)[0]
    return None


def paper_posture_study(
    n: int = 16, q3_range=(-0.8, 0.4), q4_range=(-2.2, -0.2), targets=(74.0, 27.0), tick=None
) -> dict:
    """Over touchdown postures with the CoM at the SLIP's touchdown point, parametrized by the swing
    leg (q3, q4) on an n x n grid (q1, q2 then solved), the no-spring robot's peak motor torque with
    rotor inertia and without (the paper's 74 and 27 N m): both maps, the posture whose two peaks
    are nearest the paper's (relative residuals), and how sensitive they are there [N m/rad]."""
    gait = find_periodic_gait()
    slip = gait.params
    x = np.array([slip.leg_length, *gait.section_state])
    v = polar_to_cartesian(*x)[2:]
    robots = {"with": build_biped("nospring"), "without": build_biped("nospring", rotor_inertia=0.0)}
    Q3, Q4 = np.linspace(*q3_range, n), np.linspace(*q4_range, n)
    peaks = {k: np.full((n, n), np.nan) for k in robots}
    postures = np.full((n, n, 4), np.nan)
    guess = (0.85, -1.05)

    def peak(b, q):
        try:
            qd = touchdown_velocity(b, q, v)
            st = simulate_robot_stance(b, q, qd, x, slip, law=biped_law(b, slip), record=True)
        except Exception:  # noqa: BLE001 - an unreachable or singular posture is a gap in the map
            return math.nan
        if st.end != "takeoff":
            return math.nan
        return float(np.max(np.abs(st.outputs(biped_law(b, slip))[0])))

    for i, q3 in enumerate(Q3):
        for j, q4 in enumerate(Q4):
            if tick is not None:
                tick()
            sol = _posture_for_swing_leg(robots["with"], q3, q4, x[0], x[1], guess)
            if sol is None or sol[1] > 0:
                continue
            q = np.array([sol[0], sol[1], q3, q4])
            postures[i, j] = q
            for k, b in robots.items():
                peaks[k][i, j] = peak(b, q)
    res = np.hypot(peaks["with"] / targets[0] - 1, peaks["without"] / targets[1] - 1)
    if not np.any(np.isfinite(res)):
        raise ParameterError("no posture on the grid completes a stance")
    i, j = np.unravel_index(np.nanargmin(res), res.shape)
    # refine the best cell: Nelder-Mead on (q3, q4)
    from scipy.optimize import minimize

    def residual(z):
        sol = _posture_for_swing_leg(robots["with"], z[0], z[1], x[0], x[1], postures[i, j, :2])
        if sol is None or sol[1] > 0:
            return 10.0
        q = np.array([sol[0], sol[1], z[0], z[1]])
        a, b = peak(robots["with"], q), peak(robots["without"], q)
        return float(np.hypot(a / targets[0] - 1, b / targets[1] - 1)) if math.isfinite(a + b) else 10.0

    fine = minimize(residual, [Q3[i], Q4[j]], method="Nelder-Mead", options={"maxiter": 60, "xatol": 1e-4})
    sol = _posture_for_swing_leg(robots["with"], fine.x[0], fine.x[1], x[0], x[1], postures[i, j, :2])
    best_q = np.array([sol[0], sol[1], fine.x[0], fine.x[1]])
    best = [peak(robots["with"], best_q), peak(robots["without"], best_q)]
    dq3, dq4 = Q3[1] - Q3[0], Q4[1] - Q4[0]
    sens = {
        k: [float(np.gradient(peaks[k], dq3, axis=0)[i, j]), float(np.gradient(peaks[k], dq4, axis=1)[i, j])]
        for k in peaks
    }
    return {
        "targets": list(targets),
        "q3": Q3.tolist(),
        "q4": Q4.tolist(),
        "peak_with_rotor": peaks["with"].tolist(),
        "peak_without_rotor": peaks["without"].tolist(),
        "best_posture": best_q.tolist(),
        "best_peaks": best,
        "best_relative_residuals": [best[0] / targets[0] - 1, best[1] / targets[1] - 1],
        "sensitivity_N_m_per_rad": sens,
    }
