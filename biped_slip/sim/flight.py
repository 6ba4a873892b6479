"""The flight: the floating robot and the ballistic SLIP, side by side, until touchdown.

State y = [q (nf), v (nf), x, y, vx, vy]: the flight model's Pinocchio coordinates
(q = x_A, y_A, shank angle, the other joints; v = dq/dt) and the SLIP's CoM. The robot's
accelerations come from a :class:`~biped_slip.control.ControlLaw` on the flight model (default:
motors off, springs acting). The robot's phase ends when its swing foot reaches the ground; the
SLIP touches down at its touchdown angle (continued alone if the robot lands first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from ..control import ControlLaw
from ..control.plant import MotorsOff
from ..robot.dynamics import frame_position
from ..robot.model import Biped
from ..template.slip import SlipParams, simulate_slip_flight
from ..terrain.ground import FLAT, Ground
from .events import Event, EventSpec, first_time, occurrences
from .options import SimulationOptions


class FlightSystem:
    """Robot (flight model) + ballistic SLIP right-hand side and events."""

    def __init__(self, biped: Biped, slip: SlipParams, law: ControlLaw | None = None, ground: Ground = FLAT):
        self.biped, self.slip, self.ground = biped, slip, ground
        self.m = biped.flight_model.nv
        self.law = MotorsOff(biped.flight_model, biped.flight_springs.torque, biped.n_motors) if law is None else law
        self._data = biped.flight_model.createData()
        self._foot = biped.frame_id("swing_foot", flight=True)
        self.nfev = 0
        self.torques = None  # a dict to fill with (t, state bytes) -> u at every evaluation, if wanted

    def rhs(self, t, y):
        self.nfev += 1
        m = self.m
        out = np.empty_like(y)
        out[:m] = y[m : 2 * m]
        out[m : 2 * m] = self.law(y[:m], y[m : 2 * m], t)
        out[2 * m :] = (y[2 * m + 2], y[2 * m + 3], 0.0, -self.slip.gravity)
        if self.torques is not None:
            self.torques[(t, y.tobytes())] = np.array(self.law.u, float)
        return out

    def swing_foot(self, y) -> np.ndarray:
        """Position [m] of the swing foot D in the world."""
        return frame_position(self.biped.flight_model, self._data, self._foot, y[: self.m])

    def com(self, y) -> np.ndarray:
        """The robot's CoM [m] in the world."""
        return pin.centerOfMass(self.biped.flight_model, self._data, y[: self.m])[:2].copy()

    def foot_height(self, y) -> float:
        """[m] the swing foot D above the ground under it."""
        foot = self.swing_foot(y)
        return float(foot[1]) if self.ground.flat else float(foot[1]) - self.ground.height(foot[0])

    def events(
        self,
        touchdown_angle: float,
        trailing_foot_terminal: bool = False,
        touchdown_margin: float = 0.0,
        slip_ground: float = 0.0,
    ) -> list[EventSpec]:
        """The flight's events; ``slip_ground`` [m]: the ground the SLIP beside lands on (the one
        the controller believes in)."""
        h = slip_ground + self.slip.leg_length * math.cos(touchdown_angle)
        m, ground = self.m, self.ground
        trailing = (lambda t, y: y[1] + 1e-3) if ground.flat else (lambda t, y: y[1] - ground.height(y[0]) + 1e-3)
        return [
            EventSpec("robot_touchdown", lambda t, y: self.foot_height(y) + touchdown_margin),
            EventSpec("slip_touchdown", lambda t, y: y[2 * m + 1] - h, terminal=False),
            EventSpec("stance_foot_below_ground", trailing, terminal=trailing_foot_terminal),
        ]


@dataclass
class FlightSolution:
    """One integrated flight: samples ``t`` [s], states ``y`` (2 nf + 4, N), events, its end, the
    raw ``OdeResult`` and the SLIP's flight on its own time base until its touchdown."""

    t: np.ndarray
    y: np.ndarray
    events: list
    end: str
    ode: object
    slip_t: np.ndarray
    slip_y: np.ndarray  # (4, K): x, y, vx, vy
    nfev: int
    torques: dict = None  # (t, state bytes) -> u [N m] where the law was evaluated

    def u(self, i: int):
        """The motor torques [N m] at sample i if the law was evaluated there (RK45 evaluates the
        end of every accepted step), else None."""
        return (self.torques or {}).get((float(self.t[i]), self.y[:, i].tobytes()))


def simulate_robot_flight(
    biped: Biped,
    q,
    v,
    slip_com_state,
    slip: SlipParams,
    touchdown_angle: float,
    options: SimulationOptions = SimulationOptions(),
    t0: float = 0.0,
    law: ControlLaw | None = None,
    t_end: float | None = None,
    trailing_foot_terminal: bool = False,
    touchdown_margin: float = 0.0,
    record: bool = False,
    complete_slip: bool = True,
    ground: Ground = FLAT,
    slip_ground: float = 0.0,
) -> FlightSolution:
    """Integrate the flight from the flight model's (q, v) (Pinocchio coordinates, see
    :meth:`~biped_slip.robot.model.Biped.stance_to_flight`) and the SLIP CoM [x, y, vx, vy]; times
    from ``t0`` [s]. ``law`` drives the motors (default: off).

    t_end : stop there [s] (the planned touchdown; ``end`` is then "planned_touchdown") unless the
        swing foot reaches the ground first. trailing_foot_terminal : the trailing foot dipping
        1 mm below the ground ends the flight (running), instead of being only reported.
    touchdown_margin : [m] the swing foot's contact event fires this far below the ground (a planned
        landing arrives at zero height with zero speed, a tangency the event must not catch early).
    record : keep the law's u at every evaluation (``FlightSolution.u``), so outputs need not
        evaluate the law again.
    complete_slip : a SLIP still in the air when the robot's phase ends is flown on alone to its
        touchdown (``slip_t``, ``slip_y``); False keeps only what was integrated beside the robot
        (a piece of a flight that another piece continues).
    ground : the world's ground (:class:`~biped_slip.terrain.ground.Ground`; default flat at 0 m):
        the swing foot lands on it, the trailing foot must stay above it. ``slip_ground`` [m]: the
        height the SLIP beside lands at (the ground the controller believes in).
    """
    system = FlightSystem(biped, slip, law, ground)
    system.torques = {} if record else None
    y0 = np.concatenate([q, v, slip_com_state])
    specs = system.events(touchdown_angle, trailing_foot_terminal, touchdown_margin, slip_ground)
    stop = t0 + options.flight_time_limit if t_end is None else t_end
    sol = solve_ivp(system.rhs, (t0, stop), y0, events=specs, **options.ivp())
    events = occurrences(specs, sol, "flight")
    if sol.status == 1:
        end = next(
            e.name for e in sorted(events, key=lambda e: -e.time) if next(s for s in specs if s.name == e.name).terminal
        )
    elif sol.status == 0:
        end = "flight_time_limit" if t_end is None else "planned_touchdown"
    else:
        end = "non_finite_state"
    if end in ("flight_time_limit", "non_finite_state", "planned_touchdown"):
        events.append(Event(end, float(sol.t[-1]), "flight"))
    m = system.m
    slip_rows = sol.y[2 * m :]
    h_td = slip_ground + slip.leg_length * math.cos(touchdown_angle)
    t_td, y_td = first_time(specs, sol, "slip_touchdown")
    if t_td is not None:
        keep = sol.t < t_td
        slip_t = np.append(sol.t[keep], t_td)
        slip_y = np.column_stack([slip_rows[:, keep], y_td[2 * m :]])
    elif not complete_slip or (slip_rows[1, -1] < h_td and slip_rows[3, -1] < 0):
        # not asked for, or the SLIP is already below its touchdown height (it landed before this
        # piece of flight): only what was integrated beside the robot
        slip_t, slip_y = sol.t, slip_rows
    else:
        rows = slip_rows[:, -1] - np.array([0.0, slip_ground, 0.0, 0.0])
        t_rest, y_rest, _ = simulate_slip_flight(slip, rows, touchdown_angle, options)
        y_rest[1] += slip_ground
        slip_t = np.concatenate([sol.t, sol.t[-1] + t_rest[1:]])
        slip_y = np.column_stack([slip_rows, y_rest[:, 1:]])
        events.append(Event("slip_touchdown", float(slip_t[-1]), "flight"))
    events.sort(key=lambda e: e.time)
    return FlightSolution(sol.t, sol.y, events, end, sol, slip_t, slip_y, system.nfev, system.torques)
