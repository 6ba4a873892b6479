"""Beyond the paper: the series robot synchronized by the dynamic extension of the law
(:mod:`biped_slip.control.series`), at the paper's stiffnesses, at an ATRIAS-like 3000 N m/rad, and
against the stiffness (the same on the three springs)."""

from __future__ import annotations

import math

import numpy as np

from .. import defaults
from ..errors import ParameterError
from ..robot.model import build_biped
from ..running import simulate_step
from ..sim import SimulationOptions

#: Beyond the paper: the series robot synchronized by the dynamic extension of the law, at the
#: paper's stiffnesses and at an ATRIAS-like 3000 N m/rad on every spring.
BEYOND = (
    ("series_de_paper", None, "series springs 200/1000/500 N m/rad, dynamic extension"),
    ("series_de_3000", 3000.0, "series springs 3000 N m/rad, dynamic extension"),
)
#: The stiffness study's grid [N m/rad] (the same stiffness on the three springs).
STIFFNESS_GRID = tuple(float(k) for k in np.geomspace(100.0, 1e5, 10))


def series_biped(
    stiffness=None, rotor_inertia: float = defaults.ROTOR_INERTIA, gear_ratio: float = defaults.GEAR_RATIO
):
    """The series robot with ``stiffness`` [N m/rad] on every spring (None: the description's)."""
    biped = build_biped("series", rotor_inertia=rotor_inertia, gear_ratio=gear_ratio)
    if stiffness is None:
        return biped
    k = dict.fromkeys(biped.spring_names, float(stiffness))
    return build_biped("series", rotor_inertia=rotor_inertia, gear_ratio=gear_ratio, stiffness=k)


def series_stiffness_study(
    gait,
    stiffnesses=STIFFNESS_GRID,
    rotor_inertia: float = defaults.ROTOR_INERTIA,
    gear_ratio: float = defaults.GEAR_RATIO,
    options: SimulationOptions = SimulationOptions(),
) -> list[dict]:
    """Peak motor torque [N m], peak power [W] and peak spring deflection [rad] of the series robot
    (dynamic extension) on ``gait`` against the series stiffness [N m/rad], the same on the three
    springs."""
    rows = []
    for k in stiffnesses:
        if not (math.isfinite(k) and k > 0):
            raise ParameterError(f"series stiffness {k} N m/rad: it must be > 0")
        biped = series_biped(k, rotor_inertia, gear_ratio)
        d = simulate_step(biped, gait, law="dynamic-extension", options=options, with_flight=False).step_summary()
        rows.append(
            {
                "stiffness": float(k),
                "stance_end": d["stance_end"],
                "peak_torque": d["peak_torque"],
                "peak_power": d["peak_power"],
                "spring_deflection_peak": d["spring_deflection_peak"],
                "sync_error": max(d["sync_error"].values()),
            }
        )
    return rows
