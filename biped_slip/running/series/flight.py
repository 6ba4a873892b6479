"""A series robot's planned flight: planned on its link side, flown by its motors.

:class:`SeriesFlight` is :class:`~biped_slip.running.flight.PlannedFlight` with the link robot as
the controller's model (:class:`~biped_slip.running.series.parts.SeriesParts`): each plan starts from the
link side's state, accelerations and spring torque rates (:class:`~biped_slip.running.series.jerks.EndJerks`
gives it the jerks that keep the spring torques' rates continuous at both ends); the motors fly it
by the flight's theta*(t) (:func:`~biped_slip.running.series.flight_motor_plan`, tracked by
:class:`~biped_slip.control.series.SeriesTracking`), each plan fitted to the motors' limits where
they have some. A landing foot still above the ground at the planned touchdown holds
(:meth:`SeriesFlight.late`). The landing foot is not guided on the way (a foot task would act
through the springs only with the motors' lag).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ...control.series import SeriesTracking
from ...errors import ParameterError
from ..flight import PlannedFlight
from ..planning import FlightPlan, MotorFit, plan_controller_flight
from ..stance import polar_state
from .jerks import EndJerks
from .motor_plans import flight_motor_plan, hold_motor_plan, predict_motor_torques

#: [s] how long a late landing's motor plan reaches (a foot still up then has fallen).
LATE_SPAN = 0.3
#: [s] "hold": how long the motors take to come to rest.
HOLD_STOP = 0.02


class SeriesFlight(PlannedFlight):
    """A planned flight of a series robot (``controller.series``); see the module's docstring."""

    def __init__(self, robot, controller, state, ground, pushes=()):
        super().__init__(robot, controller, state, ground, pushes)
        self.parts = controller.series
        self.motor_plans: list = []  # each plan's theta*(t), as flown

    def model_state(self, q, v):
        return self.parts.flight_link_state(q, v)

    def model_accelerations(self, law, q, v, t: float):
        return self.parts.flight_link_v(law(q, v, t))

    def plan(self, qf, vf, a, target) -> FlightPlan:
        parts, controller = self.parts, self.controller
        ql, vl = self.model_state(qf, vf)
        al = parts.flight_link_v(a)
        rate, acceleration = parts.spring_torque_rate(vf), parts.spring_torque_rate(a)
        jerks = EndJerks(
            parts, self._next_slip, rate, acceleration, ql, vl, al, snaps=self.controller.plan.motor_torque_continuous
        )
        motors = None
        if self.robot.limited:  # the plan fits the motors behind the springs, not the link side's
            motors = MotorFit(tuple(self.robot.motor_limits), lambda c: predict_motor_torques(parts, c, ql, vl))
        return plan_controller_flight(
            controller, ql, vl, al, *target, end_jerks=jerks, touchdown_slip=self._next_slip, motors=motors
        )

    def tracking(self, plan: FlightPlan, qf, vf, t0: float):
        p = self.controller.plan
        motors = flight_motor_plan(self.parts, plan.shape, *self.model_state(qf, vf))
        self.motor_plans.append(motors)
        law = SeriesTracking(self.robot, motors, p.motor_frequency, p.motor_damping, flight=True, t0=t0)
        return law, lambda q, v, t: self.parts.flight_link_v(law(q, v, t))

    def on_robot(self, law):
        raise ParameterError("a series robot's flight is flown by its motor plans: no link law acts on it alone")

    def late(self, plan: FlightPlan, y, t: float, t0: float, law, target, guided: bool):
        """A late landing ("hold", the only one :func:`~biped_slip.running.runs.run` lets a series
        robot fly): the motors come to rest in :data:`HOLD_STOP` and hold, the links hang on the
        springs."""
        p, nf = self.controller.plan, self.nf
        q, v = y[:nf], y[nf : 2 * nf]
        sp = self.robot.flight_springs
        a = np.asarray(law(q, v, t), float)
        motors = hold_motor_plan(q[sp.motor_q], v[sp.motor_v], a[sp.motor_v], HOLD_STOP, LATE_SPAN)
        self.motor_plans.append(motors)
        return SeriesTracking(self.robot, motors, p.motor_frequency, p.motor_damping, flight=True, t0=t)

    def _next_slip(self, q_t, qd_t):
        """The next stance's SLIP from the planned touchdown state (the link robot's paper
        coordinates): the terrain policy's for that CoM state and H_G, else the controller's."""
        controller = self.controller
        if controller.policy is None:
            return controller.slip
        links = self.parts.links
        qp, vp = links.to_pinocchio(q_t, qd_t)
        H = pin.computeCentroidalMomentum(links.model, links.model.createData(), qp, vp).angular[2]
        return controller.policy.stance_slip(controller.slip, polar_state(links, qp, vp), float(H))


def flight_class(controller):
    """The planned flight's class for ``controller``'s robot."""
    return SeriesFlight if controller.series is not None else PlannedFlight


__all__ = ["SeriesFlight", "flight_class"]
