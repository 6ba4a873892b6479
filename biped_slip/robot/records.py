"""The records a robot description is made of: springs, transmissions, rotors, motors, bodies."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from ..errors import ParameterError


@dataclass(frozen=True)
class Spring:
    """A torsion spring from the URDF ``<spring>`` extension.

    Attributes
    ----------
    name : str
    joint : str
        The link joint the spring acts on (URDF name).
    motor_joint : str | None
        For a series spring, the motor output joint at its other end; None for a parallel spring.
    stiffness_stance, stiffness_swing : float
        Stiffness in [N m / rad] when the spring's leg is the stance leg / the swing leg.
        A hip spring has one value (both fields equal).
    role : str
        "stance", "swing" or "both": which value applies in the description's stance phase.
    free_angle : float
        Free angle in [rad], in the URDF coordinate of ``joint`` (for a series spring, an
        offset of the deflection motor angle - link angle).
    """

    name: str
    joint: str
    motor_joint: str | None
    stiffness_stance: float
    stiffness_swing: float
    role: str
    free_angle: float

    @property
    def stiffness(self) -> float:
        """Stiffness in [N m / rad] in the description's stance phase."""
        return self.stiffness_swing if self.role == "swing" else self.stiffness_stance


@dataclass(frozen=True)
class Transmission:
    """A URDF simple transmission: motor ``actuator`` drives ``joint`` through ``reduction``."""

    name: str
    joint: str
    actuator: str
    reduction: float


@dataclass(frozen=True)
class Rotor:
    """SRDF rotor parameters of one joint: inertia in [kg m^2] and gear ratio."""

    joint: str
    inertia: float
    gear_ratio: float


_LIMIT_FIELDS = ("peak_torque", "stall_torque", "no_load_speed", "peak_power", "max_speed")
_UNITS = {
    "peak_torque": "N m",
    "stall_torque": "N m",
    "no_load_speed": "rad/s",
    "peak_power": "W",
    "max_speed": "rad/s",
}


@dataclass(frozen=True)
class ActuatorLimits:
    """One motor's limits, rotor side (inf: none).

    Attributes
    ----------
    peak_torque : float
        [N m] abs(u) at most this (the drive's current limit).
    stall_torque, no_load_speed : float
        [N m], [rad/s] the torque-speed line: u within stall_torque (-1 - omega / no_load_speed,
        1 - omega / no_load_speed) at rotor speed omega. A finite stall torque with an infinite
        no-load speed is a second torque bound.
    peak_power : float
        [W] abs(u omega) at most this.
    max_speed : float
        [rad/s] abs(omega) at most this (reported, not enforced: see the module's docstring).
    """

    peak_torque: float = math.inf
    stall_torque: float = math.inf
    no_load_speed: float = math.inf
    peak_power: float = math.inf
    max_speed: float = math.inf

    def __post_init__(self):
        for name in _LIMIT_FIELDS:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0) or math.isnan(value):
                raise ParameterError(f"motor limit {name} = {value!r} {_UNITS[name]}: it must be > 0 (inf: no limit)")
            object.__setattr__(self, name, float(value))
        if math.isfinite(self.no_load_speed) and not math.isfinite(self.stall_torque):
            raise ParameterError(
                f"no_load_speed = {self.no_load_speed} rad/s without a stall_torque: the torque-speed line needs both"
            )

    @property
    def limited(self) -> bool:
        """Whether any limit is finite."""
        return any(math.isfinite(getattr(self, n)) for n in _LIMIT_FIELDS)

    @property
    def torque_limited(self) -> bool:
        """Whether any limit bounds the torque (all but the speed bound)."""
        return any(math.isfinite(getattr(self, n)) for n in ("peak_torque", "stall_torque", "peak_power"))

    @property
    def largest_torque(self) -> float:
        """[N m] the largest torque the motor gives at any speed (inf: unbounded)."""
        return min(self.peak_torque, self.stall_torque * (2.0 if math.isfinite(self.no_load_speed) else 1.0))

    def torque_bounds(self, omega: float) -> tuple[float, float]:
        """(lo, hi) [N m]: the motor torques the limits allow at rotor speed ``omega`` [rad/s]. Past
        the torque-speed line's reach the interval may be empty (lo > hi)."""
        lo, hi = -self.peak_torque, self.peak_torque
        if math.isfinite(self.stall_torque):
            shift = omega / self.no_load_speed if math.isfinite(self.no_load_speed) else 0.0
            lo, hi = max(lo, self.stall_torque * (-1.0 - shift)), min(hi, self.stall_torque * (1.0 - shift))
        if math.isfinite(self.peak_power) and omega != 0.0:
            m = self.peak_power / abs(omega)
            lo, hi = max(lo, -m), min(hi, m)
        return lo, hi

    def to_dict(self) -> dict:
        """JSON (inf as null: "no limit")."""
        return {k: (v if math.isfinite(v) else None) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict | None) -> "ActuatorLimits":
        """The limits :meth:`to_dict` wrote (null: no limit)."""
        return cls(**{k: (math.inf if v is None else float(v)) for k, v in (d or {}).items()})


NO_LIMITS = ActuatorLimits()


@dataclass(frozen=True)
class MotorSpec:
    """One motor of a description: a transmission, its rotor and its joint's URDF limits.

    Attributes
    ----------
    name : str
        The driven joint's name without a ``_motor`` suffix ("hip", "stance_knee", ...): the
        motor's name in results, tables and figure legends.
    joint : str
        The URDF joint it drives (for series springs, the motor output joint).
    gear_ratio : float
        The transmission's reduction Kg.
    rotor_inertia : float
        [kg m^2] from the SRDF's ``rotor_params`` (0 without one).
    effort_limit, velocity_limit : float
        The joint's URDF ``<limit effort velocity>``, joint side [N m], [rad/s] (ROS convention;
        inf where the URDF gives none, and where the SRDF calls them placeholders).
    limits : ActuatorLimits
        The motor's limits, rotor side: the URDF's (effort / Kg, velocity x Kg) with the SRDF's
        ``<motor_limits>`` (the tighter of the two where both give one).
    """

    name: str
    joint: str
    gear_ratio: float
    rotor_inertia: float
    effort_limit: float = math.inf
    velocity_limit: float = math.inf
    limits: ActuatorLimits = field(default_factory=lambda: NO_LIMITS)

    @property
    def label(self) -> str:
        """The name with spaces ("stance knee"), for text."""
        return self.name.replace("_", " ")


@dataclass(frozen=True)
class Body:
    """One link with mass, at the description's zero posture (all URDF joint angles 0).

    Attributes
    ----------
    link : str
    mass : [kg]
    com : (3,) centre of mass in the root (stance foot) frame [m]
    izz : inertia about the z axis through the centre of mass [kg m^2] (the only one a planar
        model with joints about z uses)
    """

    link: str
    mass: float
    com: tuple[float, float, float]
    izz: float


@dataclass(frozen=True)
class TorsoTask:
    """The torso pitch's reference and PD (the second task of the law).

    Attributes
    ----------
    pitch : float
        [rad] the reference torso pitch theta_T (absolute, from the upward vertical,
        counter-clockwise positive: > 0 leans back); 0 is upright.
    frequency : float
        [rad/s] the PD's natural frequency w: the pitch error obeys
        e_ddot + 2 zeta w e_dot + w^2 e = 0 while the task is reachable.
    damping : float
        zeta, the PD's damping ratio (1: critical).
    """

    pitch: float = 0.0
    frequency: float = 40.0
    damping: float = 1.0

    def __post_init__(self):
        if not math.isfinite(self.pitch) or abs(self.pitch) >= math.pi / 2:
            raise ParameterError(f"torso pitch = {self.pitch} rad: it must be finite, within (-pi/2, pi/2)")
        if not (math.isfinite(self.frequency) and self.frequency >= 0):
            raise ParameterError(f"torso frequency = {self.frequency} rad/s: it must be >= 0 and finite")
        if not (math.isfinite(self.damping) and self.damping >= 0):
            raise ParameterError(f"torso damping = {self.damping}: it must be >= 0 and finite")

    def error_decay(self, e0: float, e0_dot: float, t):
        """The pitch error [rad] the PD gives at time(s) ``t`` [s] from error ``e0`` [rad] and its
        rate ``e0_dot`` [rad/s]: the closed-form solution of the PD's error equation."""
        w, z = self.frequency, self.damping
        import numpy as np

        t = np.asarray(t, float)
        if w == 0:
            return e0 + e0_dot * t
        if math.isclose(z, 1.0):
            return (e0 + (e0_dot + w * e0) * t) * np.exp(-w * t)
        if z < 1:
            wd = w * math.sqrt(1 - z * z)
            return np.exp(-z * w * t) * (e0 * np.cos(wd * t) + (e0_dot + z * w * e0) / wd * np.sin(wd * t))
        s = w * math.sqrt(z * z - 1)
        r1, r2 = -z * w + s, -z * w - s
        c2 = (e0_dot - r1 * e0) / (r2 - r1)
        return (e0 - c2) * np.exp(r1 * t) + c2 * np.exp(r2 * t)

    def to_dict(self) -> dict:
        return asdict(self)
