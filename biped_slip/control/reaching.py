"""The reaching leg: a landing foot held at the touchdown angle from the ballistic CoM while the
ground is not there yet (a blind controller over a lower ground)."""

from __future__ import annotations

import numpy as np

from ..defaults import SHAPE_DAMPING, SHAPE_FREQUENCY
from ..robot.model import Biped
from .plans import QuinticPlan
from .tracking import FootGuidedTracking


class ReachingTracking(FootGuidedTracking):
    """The landing foot held at ``reach`` = l (sin alpha, -cos alpha) [m] from the ballistic CoM
    (a reaching leg waiting for a ground that is lower than planned), from ``t_start`` [s] on.

    The CoM in flight is ballistic, so the foot's target is a parabola: ``com_state`` = [x, y, vx, vy]
    at ``t_start`` carried along under ``gravity``, plus ``reach``. :meth:`anchor` blends the foot's
    state at ``t_start`` into that target over ``hold``'s duration (a quintic); ``hold`` also
    brings the trailing knee to rest (its plan). The leg's angle from the vertical is then held in
    the world, whatever the body's rotation (the trailing leg takes up H_G): the angle the policy
    chose, less the retraction while the foot, at rest at the planned touchdown, comes up to the
    body's speed (about v T / (2 l0) rad).
    """

    def __init__(
        self,
        biped: Biped,
        hold: QuinticPlan,
        com_state,
        reach,
        t_start: float,
        gravity: float,
        frequency: float = SHAPE_FREQUENCY,
        damping: float = SHAPE_DAMPING,
        horizon: float = 2.0,
    ):
        from scipy.interpolate import make_interp_spline

        x, y, vx, vy = (float(c) for c in com_state)
        tau = np.linspace(0.0, horizon, 5)
        points = np.column_stack([x + vx * tau + reach[0], y + vy * tau - 0.5 * gravity * tau**2 + reach[1]])
        path = make_interp_spline(tau, points, k=3)  # a parabola, exactly, and beyond the horizon too
        super().__init__(biped, hold, path, t_start, t_start, frequency, damping, descent_speed=0.0)

    def anchor(self, q, v, qdd) -> np.ndarray:
        """Start from the foot's state at ``t_start``: its offset from the target (position,
        velocity, acceleration) goes to rest over ``hold``'s duration T without coming back, ending
        at offset + velocity offset * T / 2 (the foot never overtakes the body to make up for the
        distance it lost while at rest: a blend back to the target made it fly at 1.5 times the
        body's speed). Returns the offset at ``t_start`` [m]."""
        p, J, drift = self._foot_kinematics(q, v)
        e = p - self.foot_path(0.0)
        e_dot = J @ v - self.foot_velocity(0.0)
        e_ddot = J @ qdd + drift - self.foot_acceleration(0.0)
        T = self.plan.duration
        self._end = e + 0.5 * T * e_dot
        self._offset = QuinticPlan.between(T, (e, e_dot, e_ddot), (self._end, np.zeros(2), np.zeros(2)))
        return e

    def _target(self, tau: float):
        p, v, a = self.foot_path(tau), self.foot_velocity(tau), self.foot_acceleration(tau)
        if self._offset is not None:
            if tau < self.plan.duration:
                dp, dv, da = self._offset(tau)
                p, v, a = p + dp, v + dv, a + da
            else:
                p = p + self._end
        return p, v, a
