"""Options of the robot simulation: the integration options plus the phases' limits."""

from __future__ import annotations

from dataclasses import dataclass

from ..defaults import IntegrationOptions


@dataclass(frozen=True)
class SimulationOptions(IntegrationOptions):
    """Integration and event options (SI units). Defaults: the paper's ode45 settings.

    rtol, atol, max_step [s] : forwarded to ``solve_ivp(method="RK45")`` (from
        :class:`~biped_slip.defaults.IntegrationOptions`, the one integration options class).
    stance_time_limit, flight_time_limit [s] : phase time limits.
    max_condition : B' condition number (rows scaled to rad/s^2) above which stance stops.
    takeoff_tolerance [m] : |rho - l0| within which a vanishing normal force is a take-off.
    """

    stance_time_limit: float = 1.0
    flight_time_limit: float = 2.0
    max_condition: float = 1e6
    takeoff_tolerance: float = 1e-5
