"""The robots the robustness and random-ground studies take, and what every row reports of the
torque a run took."""

from __future__ import annotations

from .. import defaults
from ..errors import ParameterError
from ..robot.model import Biped, build_biped

#: The robots the terrain studies take: the shipped rigid ones, and the series robot with
#: :data:`~biped_slip.defaults.SERIES_STUDY_STIFFNESS` on every spring.
STUDY_ROBOTS = ("parallel", "nospring", "series")


def study_robot(variant: str, motor=None) -> Biped:
    """The terrain studies' robot ``variant`` (one of :data:`STUDY_ROBOTS`), every motor with
    ``motor`` (an :class:`~biped_slip.robot.records.ActuatorLimits`; None: no limits). The series
    robot's springs all take :data:`~biped_slip.defaults.SERIES_STUDY_STIFFNESS` [N m/rad]: the
    paper's knee springs differ and cannot swap legs at touchdown."""
    if variant not in STUDY_ROBOTS:
        raise ParameterError(f"robot {variant!r}: the terrain studies take {', '.join(STUDY_ROBOTS)}")
    if variant != "series":
        return build_biped(variant, limits=motor)
    springs = build_biped("series").spring_names
    stiffness = dict.fromkeys(springs, defaults.SERIES_STUDY_STIFFNESS)
    return build_biped("series", stiffness=stiffness, limits=motor)


def torque_fields(result, motor) -> dict:
    """A study row's torque record of the run ``result``: whether it ran within a motor
    (``within_motor``: ``motor`` given) and the largest motor torque it took over all its steps
    (``peak_torque`` [N m], rotor side)."""
    peaks = [max(s.peak_torque) for s in result.steps if s.peak_torque]
    return {"within_motor": motor is not None, "peak_torque": max(peaks) if peaks else None}
