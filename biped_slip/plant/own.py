"""The project's own engine as a plant: rigid contact, exact switches, the motors' torques held.

Between two ticks the controller's torques are held (zero-order hold). The robot is either on one
foot (the stance model pinned at that foot) or in the air (the flight model), integrated by
scipy's RK45 with the switches as exact events of the physics: take-off where the normal force
m (a_c + g) . y under the held torques reaches zero, touchdown where the other foot reaches the
ground (inelastic impact, :func:`~biped_slip.sim.touchdown.touch_down`), a re-contact of the foot
that took off. The held torques stay on the same physical motors across a switch (a touchdown
relabels the legs: :class:`~biped_slip.plant.frames.LegFrames`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from ..robot.dynamics import frame_motion, ground_force
from ..robot.model import Biped
from ..sim.options import SimulationOptions
from ..sim.touchdown import touch_down
from .frames import Impact, LegFrames, Measurement, PlantEvent

#: [m] how far below the ground the foot that took off must come to touch down again.
RECONTACT_DEPTH = 1e-9
#: [m/s or rad/s] a flight speed beyond which the robot has run away (running needs < 50).
RUNAWAY_SPEED = 500.0
#: Contact switches within one control period beyond which the plant gives up ("contact_chatter").
MAX_SWITCHES = 50


class _Event:
    def __init__(self, fn, direction: float):
        self.fn, self.terminal, self.direction = fn, True, direction

    def __call__(self, t, y):
        return self.fn(t, y)


class OwnPlant:
    """The robot on the project's engine (see the module's docstring). ``events`` lists what
    happened (:class:`~biped_slip.plant.frames.PlantEvent`: "takeoff", "touchdown" with its
    :class:`~biped_slip.plant.frames.Impact`, "fell" with why).

    Parameters
    ----------
    biped : the simulated robot.
    q, qd : paper coordinates of a stance on foot 1 at time ``t0`` [s], foot 1 at ``foot`` [m].
    options : the integration's tolerances (rtol, atol) and the impact tolerance.
    """

    def __init__(
        self,
        biped: Biped,
        q,
        qd,
        foot=(0.0, 0.0),
        t0: float = 0.0,
        options: SimulationOptions = SimulationOptions(rtol=1e-8, atol=1e-8),
        impact_speed_tolerance: float = 1e-6,
    ):
        self.biped, self.options = biped, options
        self.frames = LegFrames(biped)
        self.impact_speed_tolerance = impact_speed_tolerance
        self.t = float(t0)
        self.root = 1  # the foot the state's coordinates are rooted at (the last stance foot)
        self.mode = "stance"
        self.foot = np.array(foot, float)
        self.qs, self.vs = biped.to_pinocchio(q, qd)  # stance model state (mode "stance")
        self.qf: Any = None  # flight model state rooted at ``root`` (mode "flight")
        self.vf: Any = None
        self.u = np.zeros(biped.n_motors)  # held torques, labelled for a stance on ``root``
        self.events: list = []
        self.fallen: str | None = None
        self._sd = biped.model.createData()
        self._fd = biped.flight_model.createData()
        self._swing = biped.frame_id("swing_foot")
        self._f_root = biped.frame_id("stance_foot", flight=True)
        self._f_other = biped.frame_id("swing_foot", flight=True)
        self.nfev = 0
        self._may_lift = True

    # ------------------------------------------------------------------ dynamics
    def _stance_qdd(self, q, v):
        b = self.biped
        return pin.aba(b.model, self._sd, q, v, b.springs.torque(q) + b.B @ self.u)

    def _normal_force(self, q, v) -> np.ndarray:
        a = self._stance_qdd(q, v)
        pin.centerOfMass(self.biped.model, self._sd, q, v, a)
        return ground_force(self.biped.total_mass, self._sd.acom[0][:2])

    def _flight_qdd(self, q, v):
        b = self.biped
        return pin.aba(b.flight_model, self._fd, q, v, b.flight_springs.torque(q) + b.flight_B @ self.u)

    # ------------------------------------------------------------------ the plant's interface
    def advance(self, u, dt: float, labels: int) -> None:
        """Hold the torques ``u`` [N m] (labelled for a stance on foot ``labels``) for ``dt`` [s]."""
        if self.fallen:
            self.t += dt
            return
        self.u = self.frames.torques(u, labels, self.root)
        self._may_lift = True
        t_end = self.t + dt
        switches = 0
        while self.t < t_end - 1e-15 and not self.fallen:
            switches += 1
            if switches > MAX_SWITCHES:  # a foot that chatters: no physics to follow any more
                self._fall("contact_chatter")
                break
            if self.mode == "stance":
                self._stance_until(t_end)
            else:
                self._flight_until(t_end)

    def _stance_until(self, t_end: float) -> None:
        b, n = self.biped, self.biped.n
        # new torques (or a landing under the old ones) that pull the foot up lift it; a foot that
        # came down again within the period stays down until its force crosses zero (else rigid
        # contact under held torques can chatter: both the pinned foot's force and the free foot's
        # acceleration point into the ground when friction couples them)
        if self._may_lift and self._normal_force(self.qs, self.vs)[1] <= 0.0:
            self._take_off()
            return

        def rhs(t, y):
            self.nfev += 1
            return np.concatenate([y[n:], self._stance_qdd(y[:n], y[n:])])

        takeoff = _Event(lambda t, y: self._normal_force(y[:n], y[n:])[1], -1.0)
        swing = _Event(
            lambda t, y: self.foot[1] + float(frame_motion(b.model, self._sd, self._swing, y[:n])[0][1]),
            -1.0,
        )
        o = self.options
        sol = solve_ivp(
            rhs, (self.t, t_end), np.concatenate([self.qs, self.vs]), events=[takeoff, swing], rtol=o.rtol, atol=o.atol
        )
        y, self.t = sol.y[:, -1], float(sol.t[-1])
        self.qs, self.vs = y[:n].copy(), y[n:].copy()
        if sol.status == 1 and sol.t_events[0].size:  # take-off: the same state, now in the air
            self._take_off()
        elif sol.status == 1:
            self._fall("swing_foot_scuff")
        elif sol.status < 0:
            self._fall("non_finite_state")

    def _take_off(self) -> None:
        self.qf, self.vf = self.biped.stance_to_flight(self.qs, self.vs, self.foot, (0.0, 0.0))
        self.mode = "flight"
        self.events.append(PlantEvent("takeoff", self.t, self.root))

    def _flight_until(self, t_end: float) -> None:
        b, nf = self.biped, self.biped.flight_model.nv

        def rhs(t, y):
            self.nfev += 1
            return np.concatenate([y[nf:], self._flight_qdd(y[:nf], y[nf:])])

        def height(frame):
            return lambda t, y: float(frame_motion(b.flight_model, self._fd, frame, y[:nf])[0][1])

        # the foot that took off comes down again once it is 1 nm below the ground (not at the
        # take-off itself, where it sits at zero height with zero normal force)
        again = _Event(lambda t, y: height(self._f_root)(t, y) + RECONTACT_DEPTH, -1.0)
        other = _Event(height(self._f_other), -1.0)
        o = self.options
        sol = solve_ivp(
            rhs, (self.t, t_end), np.concatenate([self.qf, self.vf]), events=[other, again], rtol=o.rtol, atol=o.atol
        )
        y, self.t = sol.y[:, -1], float(sol.t[-1])
        self.qf, self.vf = y[:nf].copy(), y[nf:].copy()
        if sol.status == 1 and sol.t_events[0].size:  # the other foot lands: impact, leg swap
            td = touch_down(b, self.qf, self.vf, self.impact_speed_tolerance)
            self.u = self.frames.torques(self.u, self.root, 3 - self.root)
            self.root = 3 - self.root
            self.qs, self.vs = b.to_pinocchio(td.q, td.qd)
            self.foot = np.array(td.foot, float)
            self.mode = "stance"
            impact = Impact(td.impulse, td.kinetic_energy_lost, td.landing_foot_velocity)
            self.events.append(PlantEvent("touchdown", self.t, self.root, impact))
        elif sol.status == 1:  # the foot that took off comes down again
            self._recontact()
        elif sol.status < 0:
            self._fall("non_finite_state")
        if self.mode == "flight" and self.qf[1] < -0.5:  # nowhere near a stance any more
            self._fall("fell")
        elif self.mode == "flight" and np.max(np.abs(self.vf)) > RUNAWAY_SPEED:
            self._fall("runaway")

    def _recontact(self) -> None:
        b = self.biped
        m = b.flight_model
        _, _, J = frame_motion(m, self._fd, self._f_root, self.qf, self.vf)
        v_after = pin.impulseDynamics(m, self._fd, self.qf, self.vf, J, 0.0).copy()
        foot, _, qs, vs = b.flight_to_stance(self.qf, v_after)
        self.qs, self.vs, self.foot = qs, vs, np.array(foot, float)
        self.mode = "stance"
        self._may_lift = False
        self.events.append(
            PlantEvent("touchdown", self.t, self.root, Impact(np.array(self._fd.impulse_c[:2]), 0.0, None))
        )

    def _fall(self, why: str) -> None:
        self.fallen = why
        self.events.append(PlantEvent("fell", self.t, None, why))

    def measure(self, root: int) -> Measurement:
        """The state rooted at foot ``root``, the contacts and the ground forces (the stance foot's
        m (a_c + g) under the held torques)."""
        b = self.biped
        force = np.zeros((2, 2))
        contact = [False, False]
        if self.mode == "stance":
            qf, vf = b.stance_to_flight(self.qs, self.vs, self.foot, (0.0, 0.0))
            force[self.root - 1] = self._normal_force(self.qs, self.vs)
            contact[self.root - 1] = True
        else:
            qf, vf = self.qf, self.vf
        q, v = self.frames.rooted(qf, vf, self.root, root)
        return Measurement(self.t, q, v, tuple(contact), force, np.zeros(2))

    def take_peaks(self):
        """(None, None, None): a rigid contact has no penetration and no impact window, and the
        step's force peak is its sampled ground force's (the plant interface's
        :meth:`MujocoPlant.take_peaks`)."""
        return None, None, None
