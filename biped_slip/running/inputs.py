"""What reruns a result: the robot and the gait as plain JSON, and both built back from it.

A shipped variant is recorded by name (its files are the installed package's, wherever that is);
a user's description by the paths of its URDF and SRDF.
"""

from __future__ import annotations

from ..errors import ParameterError
from ..robot.assets import VARIANTS
from ..robot.model import Biped, build_biped
from ..robot.records import ActuatorLimits, TorsoTask
from ..template.gait import PeriodicGait, find_periodic_gait
from ..template.slip import SlipParams


def robot_inputs(biped: Biped) -> dict:
    """The arguments of :func:`~biped_slip.robot.model.build_biped` that rebuild ``biped``."""
    shipped = biped.description.urdf_path in {f.urdf_path for f in VARIANTS.values()}
    o = biped.options
    return {
        "variant": biped.variant if shipped else None,
        "urdf": None if shipped else str(biped.description.urdf_path),
        "srdf": None if shipped else str(biped.description.srdf_path),
        "rotor_inertia": o.rotor_inertia,
        "gear_ratio": o.gear_ratio,
        "stiffness": dict(o.stiffness),
        "limits": {name: lim.to_dict() for name, lim in o.limits},
        "torso": o.torso.to_dict() if o.torso is not None else None,
    }


def build_robot(inputs: dict) -> Biped:
    """The robot that :func:`robot_inputs` recorded."""
    try:
        limits = {name: ActuatorLimits.from_dict(d) for name, d in (inputs.get("limits") or {}).items()}
        return build_biped(
            inputs.get("variant") or "parallel",
            rotor_inertia=inputs.get("rotor_inertia"),
            gear_ratio=inputs.get("gear_ratio"),
            stiffness=inputs.get("stiffness") or None,
            urdf_path=inputs.get("urdf"),
            srdf_path=inputs.get("srdf"),
            limits=limits or None,
            torso=TorsoTask(**inputs["torso"]) if inputs.get("torso") else None,
        )
    except TypeError as exc:
        raise ParameterError(f"the recorded robot {inputs!r} cannot be rebuilt: {exc}") from None


def gait_inputs(gait: PeriodicGait) -> dict:
    """The arguments of :func:`~biped_slip.template.gait.find_periodic_gait` that find ``gait`` again."""
    p = gait.params
    return {
        "speed": gait.speed,
        "touchdown_angle": gait.touchdown_angle,
        "policy": gait.policy,
        "slip": {"mass": p.mass, "leg_length": p.leg_length, "stiffness": p.stiffness, "gravity": p.gravity},
    }


def build_gait(inputs: dict) -> PeriodicGait:
    """The SLIP gait that :func:`gait_inputs` recorded."""
    return find_periodic_gait(
        inputs["speed"],
        touchdown_angle=inputs["touchdown_angle"],
        params=SlipParams(**inputs["slip"]),
        policy=inputs.get("policy", "fixed"),
    )
