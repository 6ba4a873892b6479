"""The synchronized stance: robot and SLIP in one state vector, integrated side by side.

State y = [q (n), v (n), l, alpha, l_dot, alpha_dot]: the stance model's Pinocchio coordinates
and the SLIP's stance state. The robot's accelerations come from a
:class:`~biped_slip.control.ControlLaw` (default: the paper's law); the phase ends at take-off,
when the robot's normal ground force m (a_c + g) . y reaches zero, or at another terminal event
(:mod:`biped_slip.sim.events`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..control import ControlLaw
from ..control.laws import biped_law
from ..errors import ParameterError
from ..robot.com_polar import com_polar
from ..robot.dynamics import frame_position, ground_force
from ..robot.model import Biped
from ..template.slip import (
    SlipParams,
    rest_length_at,
    simulate_slip_stance,
    slip_accelerations,
    stance_accelerations,
    unloads_at_once,
)
from ..terrain.ground import FLAT, Ground
from .events import Event, EventSpec, first_time, occurrences, violated_at_start
from .options import SimulationOptions


class StanceSystem:
    """Robot + SLIP stance right-hand side and events; the law is evaluated once per state.

    Events compute what they need with the system's own ``pinocchio.Data`` (the swing foot's
    height) or ask the law (normal force from its CoM acceleration, its condition number).
    """

    def __init__(
        self,
        biped: Biped,
        slip: SlipParams,
        options: SimulationOptions,
        law: ControlLaw | None = None,
        on_slip_state=None,
        ground: Ground = FLAT,
        foot=(0.0, 0.0),
    ):
        self.biped, self.slip, self.options = biped, slip, options
        self.ground, self.foot = ground, (float(foot[0]), float(foot[1]))
        self.on_slip_state = on_slip_state
        self.record = None  # a dict to fill with (t, state bytes) -> (u, CoM acceleration), if wanted
        self.mass = biped.total_mass  # the simulated robot's (the law may run on another model)
        self.n = biped.n
        self.law = biped_law(biped, slip) if law is None else law
        self._data = biped.model.createData()
        self._key = None
        self._qdd = np.zeros(biped.model.nv)
        self._foot = biped.frame_id("swing_foot")
        self._knees = tuple(_flexion(biped, name) for name in ("q2", "q4"))
        self._slip_constants = (slip.stiffness / slip.mass, slip.leg_length, slip.gravity)
        self._extended = slip.extended
        self._out = np.empty(2 * self.n + 4)
        self.nfev = 0

    def evaluate(self, y, t: float = 0.0) -> np.ndarray:
        """qdd at state ``y`` and time ``t`` [s]; the law then holds its u, CoM acceleration and
        condition there (evaluated once per (t, y))."""
        key = (t, y.tobytes())
        if key != self._key:
            n = self.n
            if self.on_slip_state is not None:
                self.on_slip_state(y[2 * n :])
            self._qdd = self.law(y[:n], y[n : 2 * n], t)
            self._key = key
        return self._qdd

    def normal_force(self, y, t: float = 0.0) -> float:
        """Normal ground force [N] on the robot, m (a_c + g) . y."""
        self.evaluate(y, t)
        return float(ground_force(self.mass, self.law.com_acceleration)[1])

    def swing_foot_height(self, y) -> float:
        """Height [m] of the swing foot D above the ground under it (forward kinematics on the
        system's own data; on flat ground, above the stance foot)."""
        p = frame_position(self.biped.model, self._data, self._foot, y[: self.n])
        if self.ground.flat:
            return float(p[1])
        x0, y0 = self.foot
        return float(p[1]) + y0 - self.ground.height(x0 + float(p[0]))

    def condition_margin(self, y, t: float = 0.0) -> float:
        """log(max condition) - log(condition of the law's input map): falls through 0."""
        self.evaluate(y, t)
        return math.log(self.options.max_condition) - math.log(max(self.law.condition, 1e-300))

    def rhs(self, t, y):
        self.nfev += 1
        n = self.n
        values = y.tolist()
        if not math.isfinite(sum(values)):  # NaN and inf propagate through the sum
            return np.full_like(y, np.nan)
        qdd = self.evaluate(y, t)
        if self.record is not None:
            self.record[(t, y.tobytes())] = (np.array(self.law.u, float), np.array(self.law.com_acceleration, float))
        l, a, ld, ad = values[2 * n :]
        out = self._out.copy()
        out[:n] = y[n : 2 * n]
        out[n : 2 * n] = qdd
        if self._extended:
            l_ddot, a_ddot = stance_accelerations(self.slip, l, a, ld, ad, t)
        else:
            l_ddot, a_ddot = slip_accelerations(l, a, ld, ad, *self._slip_constants)
        out[2 * n :] = (ld, ad, l_ddot, a_ddot)
        return out

    def events(self) -> list[EventSpec]:
        n = self.n
        (knee, knee_sign), (swing_knee, swing_sign) = self._knees
        return [
            # a positive normal force at touchdown is the normal case; not a start condition
            EventSpec("takeoff", lambda t, y: self.normal_force(y, t), check_at_start=False),
            EventSpec(
                "slip_takeoff", lambda t, y: y[2 * n] - rest_length_at(self.slip, t), terminal=False, direction=1.0
            ),
            EventSpec("swing_foot_scuff", lambda t, y: self.swing_foot_height(y)),
            # -q2 and -q4 from the one Pinocchio angle that measures each (stance_knee = -q2, swing_knee = q4)
            EventSpec("stance_knee_hyperextension", lambda t, y: knee_sign * y[knee]),
            EventSpec("swing_knee_hyperextension", lambda t, y: swing_sign * y[swing_knee]),
            EventSpec("b_prime_ill_conditioned", lambda t, y: self.condition_margin(y, t)),
        ]


def _flexion(biped: Biped, coordinate: str) -> tuple[int, float]:
    """(index, sign) such that sign * q_pin[index] = -coordinate: the Pinocchio joint angle that
    measures a knee's paper coordinate alone."""
    i = biped.coordinate_names.index(coordinate)
    for joint, terms in biped.description.coordinate_map.items():
        if set(terms) == {i}:
            return biped.model.joints[biped.model.getJointId(joint)].idx_q, -1.0 / terms[i]
    raise ParameterError(f"no joint of {biped.variant} measures {coordinate} alone (the knee events need one)")


@dataclass
class StanceSolution:
    """One integrated stance: samples ``t`` [s] and states ``y`` (2n + 4, N) (Pinocchio
    coordinates, then the SLIP), the events, the one that ended it, the raw ``OdeResult`` (None
    when the start state already violated a condition) and the SLIP's own take-off."""

    t: np.ndarray
    y: np.ndarray
    events: list
    end: str
    ode: object
    slip_takeoff_state: np.ndarray | None
    slip_takeoff_time: float | None
    nfev: int
    record: dict | None = None  # (t, state bytes) -> (u, CoM acceleration) where the law was evaluated

    def law_outputs(self, i: int):
        """(u [N m], CoM acceleration [m/s^2]) at sample i if recorded (RK45 evaluates the end of
        every accepted step), else None."""
        return None if self.record is None else self.record.get((float(self.t[i]), self.y[:, i].tobytes()))

    @property
    def slip_stance_end(self) -> float:
        """When the SLIP's stance ended [s]: its own take-off (which may be at t = 0.0), or the
        robot's last sample when the SLIP did not take off."""
        return float(self.t[-1]) if self.slip_takeoff_time is None else float(self.slip_takeoff_time)

    def outputs(self, law, on_slip_state=None):
        """(u (N, nu) [N m], CoM acceleration (N, 2) [m/s^2]) at every sample: as recorded during
        the integration, else ``law`` evaluated again there (an event's interpolated state;
        ``on_slip_state`` first receives the sample's SLIP state, as in the integration)."""
        n, N = (self.y.shape[0] - 4) // 2, self.t.size
        u, acc = None, np.empty((N, 2))
        for i in range(N):
            known = self.law_outputs(i)
            if known is None:
                y = self.y[:, i]
                if on_slip_state is not None:
                    on_slip_state(y[2 * n :])
                law(y[:n], y[n : 2 * n], float(self.t[i]))
                known = (law.u, law.com_acceleration)
            if u is None:
                u = np.empty((N, len(known[0])))
            u[i], acc[i] = known
        return u, acc


def simulate_robot_stance(
    biped: Biped,
    q0,
    qd0,
    slip_state0,
    slip: SlipParams,
    options: SimulationOptions = SimulationOptions(),
    law: ControlLaw | None = None,
    on_slip_state=None,
    record: bool = False,
    ground: Ground = FLAT,
    foot=(0.0, 0.0),
    t_end: float | None = None,
) -> StanceSolution:
    """Integrate the synchronized stance from the robot state (q0, qd0) (paper coordinates)
    and the SLIP state [l, alpha, l_dot, alpha_dot].

    Parameters
    ----------
    law : the control law (default the paper's, :func:`~biped_slip.control.biped_law`).
    on_slip_state : called with the SLIP's state before each evaluation of the law (a feedback
        law's reference can read the SLIP integrated beside the robot: smooth and exact).
    ground, foot : the world's ground and the stance foot's place on it [m] (the swing foot scuffs
        the ground under it; default: flat, the foot at the origin).
    t_end : [s] stop there (a push; ``end`` is then "push") unless the stance ended before.

    Raises
    ------
    SynchronizationImpossible : from the law at the initial state (series variant).
    """
    system = StanceSystem(biped, slip, options, law, on_slip_state, ground, foot)
    system.record = {} if record else None
    q, v = biped.to_pinocchio(q0, qd0)
    y0 = np.concatenate([q, v, np.asarray(slip_state0, float)])
    system.evaluate(y0, 0.0)  # raises SynchronizationImpossible before integrating
    specs = system.events()
    broken = violated_at_start(specs, 0.0, y0)
    if broken is not None:
        return StanceSolution(
            np.array([0.0]),
            y0[:, None],
            [Event(broken.name, 0.0, "stance")],
            broken.name,
            None,
            None,
            None,
            system.nfev,
        )
    if unloads_at_once(slip, y0[2 * biped.n :]):
        # the SLIP's rest length shrinks faster than its leg: it leaves the ground at once, and so does
        # the robot that follows it (its normal force is zero there and negative just after; left to
        # the event, a dip of the force inside the solver's first step went unseen and the ground
        # pulled the robot for a whole stance)
        t0 = np.array([0.0])
        events = [Event("slip_takeoff", 0.0, "stance"), Event("takeoff", 0.0, "stance")]
        return StanceSolution(
            t0, y0[:, None], events, "takeoff", None, y0[2 * biped.n :], 0.0, system.nfev, system.record
        )
    limit = options.stance_time_limit if t_end is None else min(options.stance_time_limit, t_end)
    sol = solve_ivp(system.rhs, (0.0, limit), y0, events=specs, **options.ivp())
    events = occurrences(specs, sol, "stance")
    slip_time, slip_state = first_time(specs, sol, "slip_takeoff")
    if slip_state is not None:
        slip_state = slip_state[2 * biped.n :]
    terminal = {s.name for s in specs if s.terminal}
    if sol.status == 1:
        last = max((e for e in events if e.name in terminal), key=lambda e: e.time)
        end = last.name
        if end == "takeoff":
            # a vanishing normal force is a take-off only where the SLIP leg unloads too
            qe, ve = sol.y[: biped.n, -1], sol.y[biped.n : 2 * biped.n, -1]
            rho = com_polar(biped.model, system._data, qe, ve).rho
            if abs(rho - rest_length_at(slip, float(sol.t[-1]))) > options.takeoff_tolerance:
                end = "normal_force_negative"
                events = [Event(end, e.time, e.phase) if e is last else e for e in events]
    elif sol.status == 0:
        end = "stance_time_limit" if limit == options.stance_time_limit else "push"
        events.append(Event(end, float(sol.t[-1]), "stance"))
    else:
        end = "non_finite_state"
        events.append(Event(end, float(sol.t[-1]), "stance"))
    if slip_state is None and end == "takeoff":
        # the robot took off a hair before the SLIP: finish the SLIP's stance alone
        rest = simulate_slip_stance(slip, sol.y[2 * biped.n :, -1], options)
        slip_state, slip_time = rest.takeoff, float(sol.t[-1] + rest.duration)
        events.append(Event("slip_takeoff", slip_time, "stance"))
    events.sort(key=lambda e: e.time)
    return StanceSolution(sol.t, sol.y, events, end, sol, slip_state, slip_time, system.nfev, system.record)
