"""The springs study: "by optimizing springs stiffness the energy efficiency can be improved": the
parallel robot's stiffnesses that minimize peak torque, and separately positive motor work."""

from __future__ import annotations

import math

import numpy as np

from .. import defaults
from ..errors import ParameterError
from ..sweeps.cases import CaseSpec
from ..sweeps.evaluate import evaluate_case
from .motors import _peaks


def springs_study(
    objective: str = "peak_torque",
    speed: float = defaults.SPEED,
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE,
    maxiter: int = 120,
    tick=None,
) -> dict:
    """The parallel robot's hip, stance-knee and swing-knee stiffnesses [N m/rad] (free angles as
    in the description) that minimize ``objective``: "peak_torque" (the largest peak abs(u) [N m]) or
    "positive_work" (positive motor work per step [J]); Nelder-Mead on log-stiffness from the
    paper's 200 / 1000 / 500."""
    from scipy.optimize import minimize

    if objective not in ("peak_torque", "positive_work"):
        raise ParameterError(f"objective {objective!r}: peak_torque or positive_work")
    which = 0 if objective == "peak_torque" else 2

    def row(log_k):
        k = np.exp(log_k)
        return evaluate_case(
            CaseSpec(
                variant="parallel",
                speed=speed,
                touchdown_angle=touchdown_angle,
                hip_stiffness=float(k[0]),
                knee_stiffness_stance=float(k[1]),
                knee_stiffness_swing=float(k[2]),
            )
        )

    def cost(log_k):
        if tick is not None:
            tick()
        value = _peaks(row(log_k))[which]
        return value if math.isfinite(value) else 1e9

    x0 = np.log([200.0, 1000.0, 500.0])
    paper = _peaks(row(x0))
    res = minimize(cost, x0, method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-3, "fatol": 1e-4})
    best = _peaks(row(res.x))
    return {
        "objective": objective,
        "speed": speed,
        "touchdown_angle": touchdown_angle,
        "paper_stiffness": [200.0, 1000.0, 500.0],
        "optimal_stiffness": np.exp(res.x).tolist(),
        "paper": {"peak_torque": paper[0], "peak_power": paper[1], "positive_work": paper[2]},
        "optimum": {"peak_torque": best[0], "peak_power": best[1], "positive_work": best[2]},
        "evaluations": int(res.nfev),
        "converged": bool(res.success),
    }
