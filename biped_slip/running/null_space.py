"""The null space of B' planned over the whole stance ("minimax-planned").

Instant by instant, the minimax allocation makes the largest weighted motor torque as small as the
null space allows at that state; but the null-space motion also steers the robot's internal
motion (the one degree of freedom the CoM's two constraints leave), so what the allocation does
early changes the states the peak comes from. :func:`plan_shift_profile` adds to the minimax
shift a profile delta(t) [N m] along the same null direction (a cubic spline through ``knots``
values over the SLIP's stance time, zero at touchdown, held after the last knot) and chooses its
values by Nelder-Mead on the stance's peak, each candidate a closed-loop stance integrated with
samples at most 1/``samples`` of the stance apart (a peak between two samples would hide).
Any shift keeps the synchronization exact; only the peak changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..control.allocation import allocation_weights
from ..robot.model import Biped
from ..sim.stance import simulate_robot_stance
from ..template.slip import simulate_slip_stance
from .controller import Controller
from .state import StepState


class ShiftProfile:
    """delta(t) [N m]: a cubic spline through (times, values), held at its ends outside them."""

    def __init__(self, times, values):
        from scipy.interpolate import CubicSpline

        self.times, self.values = np.asarray(times, float), np.asarray(values, float)
        self._spline = CubicSpline(self.times, self.values)
        self._t0, self._t1 = float(self.times[0]), float(self.times[-1])

    def __call__(self, t: float) -> float:
        return float(self._spline(min(max(t, self._t0), self._t1)))


@dataclass(frozen=True)
class ShiftPlan:
    """The planned profile, the stance's peak weighted torque without it and with it (sampled at
    the planning's spacing), and the stances integrated to find it."""

    profile: ShiftProfile
    peak_instant: float
    peak_planned: float
    evaluations: int


def plan_shift_profile(
    robot: Biped,
    controller: Controller,
    state: StepState,
    slip_start,
    knots: int = 6,
    samples: int = 200,
    maxiter: int = 250,
) -> ShiftPlan:
    """The null-space shift profile that lowers the stance's peak weighted motor torque
    max_i abs(u_i) / w_i (w: :func:`~biped_slip.control.allocation.allocation_weights`) below the
    instant-by-instant minimax's; see the module's docstring. ``knots`` >= 2 spline knots (the first
    at touchdown, zero), ``maxiter`` Nelder-Mead iterations."""
    from scipy.optimize import minimize

    slip = controller.slip
    T = simulate_slip_stance(slip, np.asarray(slip_start, float), controller.plan.simulation).duration
    if not (math.isfinite(T) and T > 0):
        T = 0.05
    times = np.linspace(0.0, T, max(int(knots), 2))
    opts = replace(controller.plan.simulation, max_step=T / samples)
    w = np.array(allocation_weights(controller.model.motor_limits, robot.n_motors))
    count = [0]

    def peak(values) -> float:
        count[0] += 1
        profile = None if values is None else ShiftProfile(times, np.r_[0.0, values])
        law, on_slip = controller.stance_law(robot, shift_profile=profile)
        st = simulate_robot_stance(
            robot, state.q, state.qd, slip_start, slip, opts, law, on_slip_state=on_slip, record=True
        )
        if st.end != "takeoff":
            return 1e3
        u, _ = st.outputs(law, on_slip)
        return float(np.max(np.abs(u) / w))

    instant = peak(None)
    x0 = np.zeros(times.size - 1)
    scale = 0.05 * instant * float(np.mean(w))  # a first step of 5 % of the peak
    res = minimize(
        peak,
        x0,
        method="Nelder-Mead",
        options={
            "maxiter": maxiter,
            "xatol": 1e-3,
            "fatol": 1e-5,
            "initial_simplex": np.vstack([x0, scale * np.eye(x0.size)]),
        },
    )
    if not res.fun < instant:  # nothing better than instant by instant: no profile
        return ShiftPlan(ShiftProfile(times, np.zeros(times.size)), instant, instant, count[0])
    return ShiftPlan(ShiftProfile(times, np.r_[0.0, res.x]), instant, float(res.fun), count[0])
