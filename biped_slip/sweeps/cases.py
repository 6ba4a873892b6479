"""The cases of a sweep: one frozen :class:`CaseSpec` per case, validated before any runs, and the
grid of swept parameters."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass

from .. import defaults
from ..errors import ParameterError
from ..robot.assets import VARIANTS
from ..robot.records import ActuatorLimits

#: The parameters a sweep can vary (CaseSpec fields), with their units.
PARAMETERS = {
    "speed": "m/s",
    "touchdown_angle": "rad",
    "gear_ratio": "1",
    "rotor_inertia": "kg m^2",
    "hip_stiffness": "N m/rad",
    "knee_stiffness_stance": "N m/rad",
    "knee_stiffness_swing": "N m/rad",
    "series_stiffness": "N m/rad",
    "steps": "1",
    "model_error": "1",
    "torque_limit": "N m",
    "speed_limit": "rad/s",
    "power_limit": "W",
    "stall_torque": "N m",
    "no_load_speed": "rad/s",
}
CONTROLLERS = ("paper", "dynamic-extension", "run")
#: The stance laws a case may use (the paper's law, or the QP within the limits).
LAWS = ("paper", "qp")
#: The motor-limit fields of a case (every motor the same; inf: none) and their ActuatorLimits names.
LIMIT_FIELDS = {
    "torque_limit": "peak_torque",
    "speed_limit": "max_speed",
    "power_limit": "peak_power",
    "stall_torque": "stall_torque",
    "no_load_speed": "no_load_speed",
}


@dataclass(frozen=True)
class CaseSpec:
    """One case of a sweep (SI units; NaN stiffness = the description's).

    Attributes
    ----------
    controller : str
        "paper" (one step, the paper's law), "dynamic-extension" (series springs) or "run"
        (``steps`` running steps).
    model_error : float
        (runs only) the controller's hip mass is off by this fraction from the robot's.
    torque_limit, speed_limit, power_limit, stall_torque, no_load_speed : float
        every motor's limits, rotor side (:class:`~biped_slip.robot.records.ActuatorLimits`; inf: none).
    law : str
        the stance law, "paper" (clipped to the limits) or "qp".
    enforce_limits : bool
        False: the robot runs without the limits, and the row's ``peak_utilization`` says how much
        of them its motion needs (above 1: more than the motors give).
    """

    variant: str = defaults.VARIANT
    speed: float = defaults.SPEED
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE
    gear_ratio: float = defaults.GEAR_RATIO
    rotor_inertia: float = defaults.ROTOR_INERTIA
    hip_stiffness: float = math.nan
    knee_stiffness_stance: float = math.nan
    knee_stiffness_swing: float = math.nan
    series_stiffness: float = math.nan
    controller: str = defaults.SWEEP_CONTROLLER
    steps: int = 1
    model_error: float = 0.0
    torque_limit: float = math.inf
    speed_limit: float = math.inf
    power_limit: float = math.inf
    stall_torque: float = math.inf
    no_load_speed: float = math.inf
    law: str = "paper"
    enforce_limits: bool = True
    urdf: str = ""  # a user's kneed-biped URDF (its SRDF beside it) instead of the variant's files

    def __post_init__(self):
        if self.urdf:
            from pathlib import Path as _Path

            if not _Path(self.urdf).is_file():
                raise ParameterError(f"urdf {self.urdf!r}: no such file")
        elif self.variant not in VARIANTS:
            raise ParameterError(f"unknown variant {self.variant!r}: valid variants are {', '.join(VARIANTS)}")
        if self.controller not in CONTROLLERS:
            raise ParameterError(f"unknown controller {self.controller!r}: valid are {', '.join(CONTROLLERS)}")
        for name in ("speed", "gear_ratio"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                unit = "" if PARAMETERS[name] == "1" else f" {PARAMETERS[name]}"
                raise ParameterError(f"{name} = {value!r}{unit}: it must be finite and > 0")
        if not 0 < self.touchdown_angle < math.pi / 2:
            raise ParameterError(f"touchdown_angle = {self.touchdown_angle!r} rad: it must be in (0, pi/2)")
        if not (math.isfinite(self.rotor_inertia) and self.rotor_inertia >= 0):
            raise ParameterError(f"rotor_inertia = {self.rotor_inertia!r} kg m^2: it must be finite and >= 0")
        for name in ("hip_stiffness", "knee_stiffness_stance", "knee_stiffness_swing", "series_stiffness"):
            value = getattr(self, name)
            if not (math.isnan(value) or (math.isfinite(value) and value >= 0)):
                raise ParameterError(f"{name} = {value!r} N m/rad: it must be >= 0 (NaN: the description's)")
        if not (isinstance(self.steps, int) and self.steps >= 1):
            raise ParameterError(f"steps = {self.steps!r}: an integer >= 1")
        object.__setattr__(self, "steps", int(self.steps))
        if not (math.isfinite(self.model_error) and self.model_error > -1):
            raise ParameterError(f"model_error = {self.model_error!r}: the hip mass fraction must be finite and > -1")
        if self.law not in LAWS:
            raise ParameterError(f"unknown law {self.law!r}: valid are {', '.join(LAWS)}")
        if self.law != "paper" and self.controller == "dynamic-extension":
            raise ParameterError("the dynamic-extension controller has its own law (law paper)")
        if self.controller == "dynamic-extension" and not self.urdf and self.variant != "series":
            raise ParameterError(
                f"the dynamic-extension controller synchronizes springs in series: variant series, not {self.variant}"
            )
        _ = self.limits  # validates the limits (ActuatorLimits raises the clear error)
        if self.model_error and self.controller != "run":
            raise ParameterError(f"model_error = {self.model_error!r}: only a run (--controller run) has a model error")

    @property
    def limits(self):
        """Every motor's :class:`~biped_slip.robot.records.ActuatorLimits`."""
        return ActuatorLimits(**{name: float(getattr(self, f)) for f, name in LIMIT_FIELDS.items()})

    def key(self) -> str:
        """A stable identity of the case (its fields as JSON, hashed): what a resumed sweep skips."""
        fields_ = asdict(self)
        if not fields_["model_error"]:  # added later: keys of cases without one stay what they were
            del fields_["model_error"]
        for f in LIMIT_FIELDS:  # so are those of cases without limits
            if math.isinf(fields_[f]):
                del fields_[f]
        if fields_["law"] == "paper":
            del fields_["law"]
        if fields_["enforce_limits"]:
            del fields_["enforce_limits"]
        return hashlib.sha1(json.dumps(fields_, sort_keys=True).encode()).hexdigest()[:16]


def _values(name: str, text: str) -> list:
    """``start:stop:count`` (linspace) or ``v1,v2,...``."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n, lo, hi = int(count), float(start), float(stop)
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(f"--param {name}={text}: give start:stop:count or comma-separated numbers") from None
    if ":" in text:
        if n < 1:
            raise ParameterError(f"--param {name}={text}: the range is empty (count {n}); give a count >= 1")
        return [lo] if n == 1 else [lo + (hi - lo) * i / (n - 1) for i in range(n)]
    if not values:
        raise ParameterError(f"--param {name}={text}: no values")
    return values


def parse_param(text: str) -> tuple[str, list]:
    """``name=start:stop:count`` or ``name=v1,v2`` -> (name, values); names: :data:`PARAMETERS`."""
    if "=" not in text:
        raise ParameterError(
            f"--param {text!r}: write name=start:stop:count or name=v1,v2 (parameters: {', '.join(PARAMETERS)})"
        )
    name, spec = text.split("=", 1)
    name = name.strip().replace("-", "_")
    if name not in PARAMETERS:
        raise ParameterError(f"unknown sweep parameter {name!r}; parameters: {', '.join(PARAMETERS)}")
    values = _values(name, spec)
    if name == "steps":
        values = [int(round(v)) for v in values]
    return name, values


def grid(params: dict, variants=("parallel",), controller: str = "paper", **fixed) -> list[CaseSpec]:
    """The cartesian product of ``params`` {name: values} and ``variants``; ``fixed`` sets other
    fields. Every spec is validated here, before any case runs."""
    unknown = [n for n in params if n not in PARAMETERS]
    if unknown:
        raise ParameterError(f"unknown sweep parameter(s) {', '.join(unknown)}; parameters: {', '.join(PARAMETERS)}")
    names = list(params)
    cases = []
    for variant in variants:
        for combo in itertools.product(*(params[n] for n in names)):
            cases.append(CaseSpec(variant=variant, controller=controller, **fixed, **dict(zip(names, combo))))
    if not cases:
        raise ParameterError("the sweep has no cases")
    return cases
