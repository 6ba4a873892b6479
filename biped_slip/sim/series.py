"""One step of the series-elastic robot, synchronized by the dynamic extension of the law.

The touchdown link state is the other variants' (the IK posture, the least-kinetic-energy link
rates with the SLIP's CoM velocity, computed on the link side without rotor inertia, which is
what the series robot's links are); the motors start at theta*(0) and theta*'(0) (plus an offset
if asked), so the springs carry, at touchdown, the pre-load tau_s*(0) that the paper's law asks of
the no-spring robot's motors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..com_polar import com_polar
from ..control.series import MOTOR_DAMPING, MOTOR_FREQUENCY, SeriesTracking, link_model, plan_motor_angles
from ..errors import ParameterError
from ..gait import PeriodicGait, find_periodic_gait
from ..initial_state import InitialStateOptions, solve_touchdown_posture
from ..model import Biped, symmetric_from_upper
from ..slip import polar_to_cartesian
from .options import SimulationOptions
from .results import StepResult
from .step import step_from_state


@dataclass
class SeriesStep:
    """A series-elastic step: the StepResult, its motor plan and the spring pre-load [N m]."""

    result: StepResult
    plan: object
    preload: np.ndarray  # spring torques at touchdown, per spring (hip, stance knee, swing knee)
    biped: Biped

    def summary(self) -> dict:
        """The step's summary plus the springs': peak deflection [rad] and peak elastic energy [J]."""
        s = self.result.summary()
        biped = self.biped
        q_pin = np.array([biped.to_pinocchio(q) for q in self.result.q])
        deflection = np.array([biped.springs.deflection(q) for q in q_pin])
        s["law"] = "dynamic-extension"
        s["series_stiffness"] = [float(k) for k in biped.springs.k]
        s["spring_deflection_peak"] = [float(x) for x in np.max(np.abs(deflection), axis=0)]
        s["spring_energy_peak"] = float(max(biped.springs.energy(q) for q in q_pin))
        s["spring_preload"] = [float(x) for x in self.preload]
        return s


def link_touchdown_state(biped: Biped, gait: PeriodicGait, initial: InitialStateOptions = InitialStateOptions()):
    """(q_link, v_link) in the link model's coordinates and the link posture q1..q4 [rad] with its
    rates: the IK posture and the least-kinetic-energy rates without rotor inertia."""
    links, _ = link_model(biped)
    slip = gait.params
    x = np.array([slip.leg_length, *gait.section_state])
    q_paper = solve_touchdown_posture(biped, x[0], x[1], initial)[:4]
    # the link model's joints are the series model's first four, same order and senses
    q = biped.to_pinocchio(np.concatenate([q_paper, np.zeros(3)]))[:4]
    d = links.createData()
    M = symmetric_from_upper(pin.crba(links, d, q))
    J = pin.jacobianCenterOfMass(links, d, q)[:2]
    Minv_Jt = np.linalg.solve(M, J.T)
    v = Minv_Jt @ np.linalg.solve(J @ Minv_Jt, polar_to_cartesian(*x)[2:])
    return q, v


def simulate_series_step(
    biped: Biped,
    gait: PeriodicGait | None = None,
    motor_offset: float = 0.0,
    options: SimulationOptions = SimulationOptions(),
    frequency: float = MOTOR_FREQUENCY,
    damping: float = MOTOR_DAMPING,
    with_flight: bool = True,
) -> SeriesStep:
    """One step of the series robot with the dynamic-extension law.

    motor_offset : [rad] added to every motor's initial angle (the motors then converge to theta*).
    frequency [rad/s], damping : the motor-side PD on theta - theta*.
    """
    if not biped.is_series:
        link_model(biped)  # raises the clear error
    if not np.isfinite(motor_offset):
        raise ParameterError(f"motor_offset = {motor_offset!r} rad: it must be finite")
    if np.any(biped.springs.k <= 0):
        raise ParameterError(
            f"series stiffness {np.asarray(biped.springs.k).tolist()} N m/rad: every spring needs K > 0 "
            "(a slack spring leaves its link unactuated)"
        )
    gait = gait or find_periodic_gait()
    slip = gait.params
    q_link, v_link = link_touchdown_state(biped, gait)
    plan = plan_motor_angles(biped, slip, q_link, v_link, duration=max(3.0 * gait.stance_time, 0.06))
    theta, theta_dot, _ = plan(0.0)
    q = np.concatenate([q_link, np.zeros(3)])
    v = np.concatenate([v_link, np.zeros(3)])
    q[biped.springs.motor_q] = theta + motor_offset
    v[biped.springs.motor_v] = theta_dot
    q0, qd0 = biped.to_paper(q, v)
    p = com_polar(biped.model, biped.model.createData(), q, v)
    slip_td = np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])
    law = SeriesTracking(biped, plan, frequency, damping)
    result = step_from_state(biped, gait, q0, qd0, slip_td, law, options, with_flight)
    return SeriesStep(result, plan, plan.spring_torque(0.0), biped)
