"""The motors of a built robot: what each drives, through which gear, what it can do, and the matrix B
from the motor (rotor-side) torques u to generalized forces.

A motor's limits (:class:`ActuatorLimits`, rotor side, SI units; inf: no limit):

* a torque bound ``peak_torque`` (the drive's current limit): abs(u) <= peak_torque;
* a torque-speed line (a voltage-limited DC motor) through the stall torque ``stall_torque`` at
  zero speed and the no-load speed ``no_load_speed`` at zero torque. The back-EMF shifts the
  available torque with the rotor speed omega: u in stall_torque (-1 - omega/w0 .. 1 - omega/w0).
  Driving with the motion (u omega > 0) the torque falls to zero at omega = w0; braking against it
  more is available;
* a power bound ``peak_power``: abs(u omega) <= peak_power;
* a speed bound ``max_speed``: abs(omega) <= max_speed. No torque enforces it at an instant; the
  results report the time it is exceeded.

A URDF's ``<limit effort velocity>`` is joint-side (the ROS convention): rotor side, peak torque =
effort / Kg and max speed = velocity x Kg. The shipped descriptions' 1000 / 1000 are placeholders
that the URDF format requires, not limits; their SRDFs say so (``<motor_limits urdf_limits="placeholders">``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .records import NO_LIMITS, ActuatorLimits, MotorSpec


def bounds_at(limits, omega) -> tuple[list, list]:
    """(lo, hi) [N m] per motor (lists of floats) at the rotor speeds ``omega`` [rad/s], one
    :class:`ActuatorLimits` per motor.

    Far past the no-load speed the torque-speed line and the peak torque leave no torque in common
    (the back-EMF drives a braking current beyond the drive's limit): the motor then gives the
    line's end nearest zero, lo = hi (the drive cannot hold the current down)."""
    lo, hi = [], []
    for lim, w in zip(limits, omega):
        a, b = lim.torque_bounds(float(w))
        if a > b:
            a = b = b if b < 0 else a
        lo.append(a)
        hi.append(b)
    return lo, hi


def clipping_limits(limits) -> tuple:
    """The limits a tracking law clips its torques to: ``limits`` (one :class:`ActuatorLimits`
    per motor) where any bounds a torque, else () (nothing to clip)."""
    return tuple(limits) if any(lim.torque_limited for lim in limits) else ()


def clip_to_bounds(limits, u, omega) -> tuple[list, list]:
    """(``u`` [N m] clipped to the bounds at the rotor speeds ``omega`` [rad/s], which entries it
    clipped), as lists of floats and bools, one per motor."""
    lo, hi = bounds_at(limits, omega)
    u = [float(x) for x in u]
    clipped = [min(max(x, a), b) for x, a, b in zip(u, lo, hi)]
    return clipped, [c != x for c, x in zip(clipped, u)]


def utilization(limits, u, omega) -> np.ndarray:
    """(N, nu) how much of each motor its torque u [N m] at rotor speed omega [rad/s] (both (N, nu))
    takes: the largest of abs(u) / peak_torque, abs(u omega) / peak_power and, on the torque-speed
    line, abs(u) / stall_torque + sign(u) omega / no_load_speed (with u = 0: abs(omega) /
    no_load_speed). Each is 1 on its bound and above 1 beyond it (finite everywhere, also past the
    no-load speed); 0 for a motor without torque limits."""
    u, omega = np.atleast_2d(np.asarray(u, float)), np.atleast_2d(np.asarray(omega, float))
    out = np.zeros_like(u)
    for i, lim in enumerate(limits):
        ui, wi = u[:, i], omega[:, i]
        parts = [np.zeros_like(ui)]
        if math.isfinite(lim.peak_torque):
            parts.append(np.abs(ui) / lim.peak_torque)
        if math.isfinite(lim.peak_power):
            parts.append(np.abs(ui * wi) / lim.peak_power)
        if math.isfinite(lim.stall_torque):
            line = np.abs(ui) / lim.stall_torque
            if math.isfinite(lim.no_load_speed):
                direction = np.where(ui != 0, np.sign(ui), np.sign(wi))
                line = line + direction * wi / lim.no_load_speed
            parts.append(line)
        out[:, i] = np.max(parts, axis=0)
    return out


@dataclass(frozen=True)
class Motor(MotorSpec):
    """One motor of a built robot (SI units): the description's
    :class:`~biped_slip.robot.records.MotorSpec` (name, joint, gear ratio, rotor inertia, URDF limits)
    as built (overrides applied; its ``limits`` rotor side) and the paper coordinate it acts on.

    sense : +1 or -1, the driven joint's angle sense against ``acts_on``.
    acts_on : the relative paper coordinate the motor torque u acts on ("q3 - q1", "q2").
    """

    sense: int = 1
    acts_on: str = ""


def set_pinocchio_limits(model: pin.Model, motors) -> None:
    """Pinocchio's effortLimit / velocityLimit of each motor's joint: the joint-side values of its
    rotor-side limits (effort = largest torque x Kg, velocity = max speed / Kg; inf: none)."""
    effort, velocity = np.array(model.effortLimit), np.array(model.velocityLimit)
    for m in motors:
        iv = model.joints[model.getJointId(m.joint)].idx_v
        effort[iv] = m.limits.largest_torque * m.gear_ratio
        velocity[iv] = m.limits.max_speed / m.gear_ratio
    model.effortLimit, model.velocityLimit = effort, velocity


def actuation_matrix(model: pin.Model, joints, gear_ratios, senses) -> np.ndarray:
    """(nv, nu): generalized forces on ``model``'s coordinates per unit motor torque [N m], one
    column per motor driving ``joints[i]`` through ``gear_ratios[i]`` with joint sense ``senses[i]``."""
    B = np.zeros((model.nv, len(joints)))
    for i, (j, kg, sense) in enumerate(zip(joints, gear_ratios, senses)):
        B[model.joints[model.getJointId(j)].idx_v, i] = kg * sense
    return B


__all__ = [
    "NO_LIMITS",
    "ActuatorLimits",
    "Motor",
    "actuation_matrix",
    "bounds_at",
    "set_pinocchio_limits",
    "utilization",
]
