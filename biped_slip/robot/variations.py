"""How a built robot differs from its files: :class:`ModelOptions` (rotor inertia, gear ratio,
stiffness overrides), the model a controller with a model error believes in, and spring
stiffnesses from one value or one per spring."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Mapping

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from .records import NO_LIMITS, ActuatorLimits, TorsoTask

if TYPE_CHECKING:  # model.py imports ModelOptions from here
    from .model import Biped


@dataclass(frozen=True)
class ModelOptions:
    """Parameters that rebuild a variant's models without editing its files.

    Attributes
    ----------
    rotor_inertia : float | None
        Rotor inertia Ir in [kg m^2] of every motor; None keeps the SRDF value (1.5e-3).
        0 removes the rotors ("without rotor inertia").
    gear_ratio : float | None
        Gear ratio Kg (dimensionless, > 0) of every motor; None keeps the description's value (50).
    stiffness : tuple of (spring name, [N m/rad]) pairs
        Stiffness overrides for the stance phase, by spring name (hip_spring,
        stance_knee_spring, swing_knee_spring).
    limits : tuple of (motor name, ActuatorLimits) pairs
        The motors' limits (rotor side) instead of the description's, by motor name ("*": every
        motor); an ActuatorLimits or a {name: ActuatorLimits} mapping is accepted too.
    torso : TorsoTask | None
        A robot with a torso: the torso pitch's reference and PD, the law's second task (None:
        upright, 40 rad/s, critically damped).
    """

    rotor_inertia: float | None = None
    gear_ratio: float | None = None
    stiffness: tuple = ()
    limits: tuple = ()
    torso: TorsoTask | None = None

    def __post_init__(self):
        if self.rotor_inertia is not None and not (math.isfinite(self.rotor_inertia) and self.rotor_inertia >= 0):
            raise ParameterError(f"rotor_inertia = {self.rotor_inertia} kg m^2: it must be finite and >= 0")
        if self.gear_ratio is not None and not (math.isfinite(self.gear_ratio) and self.gear_ratio > 0):
            raise ParameterError(f"gear_ratio = {self.gear_ratio}: it must be finite and > 0")
        if isinstance(self.stiffness, Mapping):
            object.__setattr__(self, "stiffness", tuple(sorted(self.stiffness.items())))
        for name, value in self.stiffness:
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"stiffness of {name} = {value} N m/rad: it must be finite and >= 0")
        limits = self.limits
        if isinstance(limits, ActuatorLimits):
            limits = (("*", limits),)
        elif isinstance(limits, Mapping):
            limits = tuple(limits.items())
        for name, value in limits:
            if not isinstance(value, ActuatorLimits):
                raise ParameterError(f"limits of motor {name!r}: {value!r} is not an ActuatorLimits")
        object.__setattr__(self, "limits", tuple(limits))
        if self.torso is not None and not isinstance(self.torso, TorsoTask):
            raise ParameterError(f"torso = {self.torso!r}: a TorsoTask (pitch [rad], frequency [rad/s], damping)")

    @property
    def torso_task(self) -> TorsoTask:
        """The torso task in force (:attr:`torso`, or the default one)."""
        return self.torso or TorsoTask()

    def limits_of(self, motor: str, default: ActuatorLimits) -> ActuatorLimits:
        """The limits of ``motor``: its override, else every motor's ("*"), else ``default``."""
        table: dict[str, ActuatorLimits] = dict(self.limits)
        return table.get(motor) or table.get("*") or default


def with_hip_mass_error(biped: Biped, fraction: float, link: str = "hip_mass") -> Biped:
    """A copy of ``biped`` whose point mass on ``link`` (the hip mass) is off by ``fraction`` (0.05:
    5 % heavier): the model a controller with a model error believes in. Both the stance and the
    flight model change; the mass is added where the link's frame sits on its parent joint."""
    if not (math.isfinite(fraction) and fraction > -1):
        raise ParameterError(f"model error = {fraction!r}: the hip mass fraction must be finite and > -1")
    masses = {b.link: b.mass for b in biped.description.bodies}
    if link not in masses:
        raise ParameterError(f"no body {link!r} with mass in {biped.variant}; bodies: {', '.join(masses)}")
    extra = fraction * masses[link]

    def changed(model):
        model = pin.Model(model)
        frame = model.frames[model.getFrameId(link)]
        joint = frame.parentJoint
        model.inertias[joint] = model.inertias[joint] + pin.Inertia(
            extra, frame.placement.translation, np.zeros((3, 3))
        )
        return model

    stance, flight = changed(biped.model), changed(biped.flight_model)
    return replace(
        biped,
        model=stance,
        data=stance.createData(),
        flight_model=flight,
        flight_data=flight.createData(),
        total_mass=biped.total_mass + extra,
    )


def without_limits(biped: Biped) -> Biped:
    """``biped`` with motors that have no limits (the same models otherwise)."""
    if not biped.limited:
        return biped
    return replace(biped, motors=tuple(replace(m, limits=NO_LIMITS) for m in biped.motors))


def stiffness_overrides(biped: Biped, values) -> dict:
    """{spring name: stiffness [N m/rad]} from one value for every spring or one per spring, in the
    description's order (``biped.spring_names``); each must be finite and > 0."""
    values = [float(v) for v in np.atleast_1d(values)]
    names = biped.spring_names
    if len(values) == 1:
        values = values * len(names)
    if len(values) != len(names):
        raise ParameterError(
            f"{len(values)} stiffnesses for {len(names)} springs ({', '.join(names)}): give one for all, or one each"
        )
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ParameterError(f"stiffness {values} N m/rad: every stiffness must be > 0 and finite")
    return dict(zip(names, values))
