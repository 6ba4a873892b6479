"""The design studies by name (``biped-slip study NAME``): the paper's untested claims and the
terrain studies, each a function that returns a JSON-ready dict, its figure and a line that says
what it found.

* ``gear-ratio``, ``speed`` (:mod:`~biped_slip.studies.motors`) - peak torque and power against the
  gear ratio; what running needs against speed, and how far a motor runs it;
* ``springs`` (:mod:`~biped_slip.studies.springs`) - the parallel stiffnesses that minimize peak
  torque, and separately positive motor work;
* ``paper-posture`` (:mod:`~biped_slip.studies.paper_posture`) - the touchdown posture that
  reproduces both of the paper's no-spring peaks;
* ``robustness`` (:mod:`~biped_slip.studies.robustness`) - the largest single step down and up the
  robot survives, blind and with the ground known;
* ``random-ground`` (:mod:`~biped_slip.studies.random_ground`) - the largest amplitude of a random
  ground every seed's 100-step run survives.
"""

from __future__ import annotations

from .. import defaults
from ..errors import ParameterError
from ..robot.records import ActuatorLimits
from . import STUDIES, random_ground, robustness
from .motors import gear_ratio_study, paper_motor, speed_study
from .paper_posture import paper_posture_study
from .springs import springs_study


def design_study(
    name: str,
    small: bool = False,
    workers: int | None = defaults.STUDY_WORKERS,
    motor: ActuatorLimits | None = None,
    speeds=None,
    tick=None,
    variants=None,
) -> dict:
    """Run the design study ``name`` (one of :data:`STUDIES`); ``small`` shrinks it (for tests and
    a quick look: 4 gear ratios, 2 speeds with 3 steps, 10 Nelder-Mead iterations, a 4 x 4 posture
    grid; the terrain studies as :func:`~biped_slip.studies.robustness.terrain_study` shrinks them).
    ``motor``: the gear-ratio and speed studies' motor (default :func:`paper_motor`), and the
    terrain studies' (default none: no limits). ``speeds`` [m/s]: the speed and robustness
    studies' speeds instead of their own (the others have none to choose). ``tick()`` after each
    of its cases (a progress bar's update). ``variants``: the terrain studies' robots instead of
    their own (from :data:`~biped_slip.studies.robots.STUDY_ROBOTS`)."""
    given, motor = motor, motor or paper_motor()
    if variants is not None and name not in ("robustness", "random-ground"):
        raise ParameterError(f"variants: the {name} study has no robots to choose (the terrain ones do)")
    if speeds is not None:
        if name not in ("speed", "robustness"):
            raise ParameterError(f"speeds: the {name} study has no speeds to choose (the speed and robustness ones do)")
        speeds = robustness.check_speeds(speeds, name)
    if name == "gear-ratio":
        ratios = [10.0, 25.0, 50.0, 100.0] if small else None
        return gear_ratio_study(ratios=ratios, workers=workers, motor=motor, tick=tick)
    if name == "speed":
        return speed_study(
            speeds=list(speeds) if speeds is not None else ([8.0, 12.0] if small else None),
            motor=motor,
            workers=workers,
            steps=3 if small else defaults.STEPS,
            tick=tick,
        )
    if name == "springs":
        objectives = ("peak_torque", "positive_work")
        return {"studies": [springs_study(o, maxiter=10 if small else 400, tick=tick) for o in objectives]}
    if name == "paper-posture":
        return paper_posture_study(n=4 if small else 16, q3_range=(-1.2, 0.9), q4_range=(-2.6, -0.1), tick=tick)
    if name in ("robustness", "random-ground"):
        return robustness.terrain_study(name, small, workers, given, speeds, tick=tick, variants=variants)
    raise ParameterError(f"unknown study {name!r}: one of {', '.join(STUDIES)}")


def study_figure(name: str, d: dict):
    """The figure of study ``name`` from its result ``d``."""
    from .. import plots

    return {
        "gear-ratio": plots.gear_ratio_study,
        "speed": plots.speed_study,
        "springs": lambda x: plots.springs_study(x["studies"]),
        "paper-posture": plots.paper_posture_study,
        "robustness": plots.robustness_study,
        "random-ground": plots.random_ground_study,
    }[name](d)


def describe_study(name: str, d: dict) -> str:
    """One line that says what study ``name`` found."""
    if name == "gear-ratio":
        return ", ".join(
            f"{v}: Kg {r['optimal_gear_ratio']:.0f} -> {r['optimal_peak_torque']:.1f} N m"
            + (
                f", fits the motor for Kg {r['feasible_range_interpolated'][0]:.1f} to "
                f"{r['feasible_range_interpolated'][1]:.1f}"
                if r.get("feasible_range")
                else ", fits the motor nowhere"
            )
            for v, r in d["variants"].items()
        )
    if name == "speed":
        return ", ".join(
            f"{v}: fastest with the motor {r['fastest_feasible_speed'] or 'none'} m/s "
            f"(unsaturated {r['fastest_unsaturated_speed'] or 'none'})"
            for v, r in d["variants"].items()
        )
    if name in ("robustness", "random-ground"):
        return (robustness if name == "robustness" else random_ground).describe(d)
    if name == "springs":
        return "; ".join(
            f"min {r['objective']}: {[round(k) for k in r['optimal_stiffness']]} N m/rad" for r in d["studies"]
        )
    return (
        f"best posture {[round(q, 3) for q in d['best_posture']]} rad: peaks {d['best_peaks'][0]:.1f} / "
        f"{d['best_peaks'][1]:.1f} N m (paper 74 / 27)"
    )
