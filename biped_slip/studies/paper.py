"""The paper's study (section IV) in one call: five cases, figures, tables and trajectories.

Cases: parallel springs and no springs, each with and without rotor inertia, at the default
gait (10 m/s, touchdown angle 0.33 rad), and the series variant (reported not synchronizable,
with the norm of B'). :func:`run_study` returns the results, :func:`run_beyond` adds the series robot synchronized by the
dynamic extension (:mod:`biped_slip.studies.series_stiffness`);
:func:`biped_slip.studies.reproduce.reproduce` writes the figures, tables and trajectories.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import defaults
from ..control.pinv import b_prime
from ..errors import ParameterError, SynchronizationImpossible
from ..robot.model import build_biped
from ..running import simulate_step
from ..sim import SimulationOptions
from ..template.gait import PeriodicGait, find_periodic_gait
from .series_stiffness import BEYOND, series_biped, series_stiffness_study

#: The paper's headline numbers (section IV).
PAPER = {
    "nospring_peak_with_rotor_Nm": 74.0,
    "nospring_peak_without_rotor_Nm": 27.0,
    "parallel_vs_nospring_with_rotor_percent_lower": 11.0,
    "parallel_without_vs_with_rotor_percent_lower": 80.0,
}


def _sci(x: float) -> str:
    """1.5e-3, 1e-9: a number in short scientific notation."""
    mantissa, exponent = f"{x:e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


#: Assumptions that are not in the paper (listed in results.md beside the table).
ASSUMPTIONS = (
    f"Touchdown angle {defaults.TOUCHDOWN_ANGLE:g} rad at {defaults.SPEED:g} m/s (the paper gives no fixed "
    "point); the SLIP fixed point is the time-symmetric one with the lowest apex.",
    f"Rotor inertia {_sci(defaults.ROTOR_INERTIA)} kg m^2 and gear ratio {defaults.GEAR_RATIO:g} (ATRIAS); "
    "'with rotor inertia' = reflected inertia "
    f"Ir Kg^2 = {defaults.ROTOR_INERTIA * defaults.GEAR_RATIO**2:g} kg m^2 on each actuated relative coordinate "
    "(gyroscopic terms neglected).",
    "Initial posture: least-squares IK putting the CoM at (l0, alpha_td), closest to the SRDF 'touchdown' "
    "posture (q = 0.85, -1.05, -0.2, -1.3 rad), swing foot >= 2 cm above ground, no knee hyperextension; "
    "initial rates: minimum kinetic energy (rotors included) with the SLIP's CoM velocity.",
    "gamma is measured from the vertical (atan2(-x_c, y_c)), consistent with the SLIP's alpha (the paper's "
    "eq. 12 measures from the horizontal).",
    "Peak torque = max |u| over the stance of the motor (rotor-side) torque; joint torque = Kg u.",
    "Flight: zero motor torque, springs still acting, stance/swing knee stiffness unchanged until touchdown.",
    f"Integration: RK45, rtol = atol = {_sci(defaults.RTOL)}, max step {defaults.MAX_STEP * 1e3:g} ms "
    "(the paper's ode45 settings).",
)


@dataclass(frozen=True)
class StudyConfig:
    """The study's parameters (SI units)."""

    speed: float = defaults.SPEED
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE
    rotor_inertia: float = defaults.ROTOR_INERTIA  # of the "with rotor inertia" cases [kg m^2]
    gear_ratio: float = defaults.GEAR_RATIO
    options: SimulationOptions = field(default_factory=SimulationOptions)

    def __post_init__(self):
        if not (math.isfinite(self.rotor_inertia) and self.rotor_inertia > 0):
            raise ParameterError(f"rotor_inertia = {self.rotor_inertia} kg m^2: the study needs a value > 0")


@dataclass(frozen=True)
class Case:
    name: str
    variant: str
    with_rotor: bool

    @property
    def label(self) -> str:
        springs = {"parallel": "parallel springs", "nospring": "no springs", "series": "series springs"}[self.variant]
        return f"{springs}, {'with' if self.with_rotor else 'without'} rotor inertia"


CASES = (
    Case("parallel_rotor", "parallel", True),
    Case("parallel_norotor", "parallel", False),
    Case("nospring_rotor", "nospring", True),
    Case("nospring_norotor", "nospring", False),
    Case("series_rotor", "series", True),
)


@dataclass
class Study:
    config: StudyConfig
    gait: PeriodicGait
    results: dict  # case name -> Result (one step)
    series: dict  # case name -> verdict dict
    bipeds: dict
    seconds: dict
    beyond: dict = field(default_factory=dict)  # beyond the paper: name -> Result (dynamic extension)
    stiffness_study: list = field(default_factory=list)  # rows of series_stiffness_study

    def summaries(self) -> dict:
        out = {}
        for case in CASES:
            if case.name in self.results:
                out[case.name] = {"label": case.label, **self.results[case.name].step_summary()}
            elif case.name in self.series:
                out[case.name] = {"label": case.label, **self.series[case.name]}
        return out

    def comparison(self) -> list[dict]:
        """Rows: quantity, paper, ours (numbers), ours_text."""
        s = self.summaries()

        def peak(name):
            return max(s[name]["peak_torque"])

        rows = []
        nr, nn = peak("nospring_rotor"), peak("nospring_norotor")
        pr, pn = peak("parallel_rotor"), peak("parallel_norotor")
        rows.append(
            dict(
                quantity="No springs, peak motor torque with rotor inertia [N m]",
                paper=f"{PAPER['nospring_peak_with_rotor_Nm']:.0f}",
                ours=f"{nr:.1f}",
                value=nr,
            )
        )
        rows.append(
            dict(
                quantity="No springs, peak motor torque without rotor inertia [N m]",
                paper=f"{PAPER['nospring_peak_without_rotor_Nm']:.0f}",
                ours=f"{nn:.1f}",
                value=nn,
            )
        )
        lower = 100 * (1 - pr / nr)
        rows.append(
            dict(
                quantity="Parallel vs no springs, peak torque with rotor inertia",
                paper="11% lower",
                ours=f"{lower:.1f}% lower",
                value=lower,
            )
        )
        lower = 100 * (1 - pn / pr)
        rows.append(
            dict(
                quantity="Parallel springs, peak torque without vs with rotor inertia",
                paper="about 80% lower",
                ours=f"{lower:.1f}% lower",
                value=lower,
            )
        )
        names = s["parallel_rotor"]["motors"]
        motor = names[int(np.argmax(s["parallel_rotor"]["peak_torque"]))]
        pmotor = names[int(np.argmax(s["parallel_rotor"]["peak_power"]))]
        rows.append(
            dict(
                quantity="Parallel with rotor inertia: motor with the largest torque / power",
                paper="stance knee / stance knee",
                ours=f"{motor} / {pmotor}",
                value=None,
            )
        )
        ser = s["series_rotor"]
        rows.append(
            dict(
                quantity="Series springs: B'",
                paper="B' = 0, not synchronizable",
                ours=f"norm of B' = {ser['b_prime_norm']:.1e}, not synchronizable",
                value=ser["b_prime_norm"],
            )
        )
        return rows


def run_case(case: Case, config: StudyConfig, gait):
    """Simulate one case; for the series variant return its verdict dict instead."""
    ir = config.rotor_inertia if case.with_rotor else 0.0
    biped = build_biped(case.variant, rotor_inertia=ir, gear_ratio=config.gear_ratio)
    try:
        return biped, simulate_step(biped, gait, options=config.options)
    except SynchronizationImpossible as exc:
        rng = np.random.default_rng(0)
        norms = []
        for _ in range(20):  # B' at random link postures too, not only at touchdown
            q = np.concatenate([rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 3)])
            norms.append(np.linalg.norm(b_prime(biped.model, biped.data, biped.to_pinocchio(q), biped.B)))
        return biped, {
            "variant": case.variant,
            "synchronizable": False,
            "rotor_inertia": ir,
            "reason": str(exc),
            "b_prime_norm": exc.b_prime_norm,
            "b_prime_norm_max_random_states": float(max(norms)),
        }


def run_study(config: StudyConfig = StudyConfig(), progress=None) -> Study:
    """Run every case of :data:`CASES`; ``progress(line)`` receives one line per case."""
    t0 = time.perf_counter()
    gait = find_periodic_gait(config.speed, touchdown_angle=config.touchdown_angle)
    seconds = {"gait": time.perf_counter() - t0}
    if progress:
        progress(
            f"SLIP gait at {config.speed:g} m/s, touchdown angle {config.touchdown_angle:g} rad: "
            f"stance {1e3 * gait.stance_time:.2f} ms, flight {1e3 * gait.flight_time:.2f} ms, {gait.verdict}"
        )
    results, series, bipeds = {}, {}, {}
    for case in CASES:
        t = time.perf_counter()
        biped, out = run_case(case, config, gait)
        seconds[case.name] = time.perf_counter() - t
        bipeds[case.name] = biped
        if isinstance(out, dict):
            series[case.name] = out
            line = f"{case.label}: not synchronizable, ||B'|| = {out['b_prime_norm']:.1e}"
        else:
            results[case.name] = out
            s = out.step_summary()
            line = (
                f"{case.label}: stance {1e3 * s['stance_time']:.2f} ms ({s['stance_end']}), "
                f"sync error {max(s['sync_error'].values()):.1e}, peak torque "
                f"{max(s['peak_torque']):.1f} N m, peak power {max(s['peak_power']) / 1e3:.1f} kW"
            )
        if progress:
            progress(f"{line}  [{seconds[case.name]:.2f} s]")
    return Study(config, gait, results, series, bipeds, seconds)


def run_beyond(study: Study, progress=None) -> None:
    """Add the dynamic-extension cases and the stiffness study to ``study``."""
    for name, k, label in BEYOND:
        t = time.perf_counter()
        c = study.config
        biped = series_biped(k, c.rotor_inertia, c.gear_ratio)
        study.beyond[name] = simulate_step(biped, study.gait, law="dynamic-extension", options=c.options)
        study.seconds[name] = time.perf_counter() - t
        d = study.beyond[name].step_summary()
        if progress:
            progress(
                f"{label}: sync error {max(d['sync_error'].values()):.1e}, peak torque {max(d['peak_torque']):.1f} N m, "
                f"peak deflection {max(d['spring_deflection_peak']):.2f} rad  [{study.seconds[name]:.2f} s]"
            )
    t = time.perf_counter()
    c = study.config
    study.stiffness_study = series_stiffness_study(
        study.gait, rotor_inertia=c.rotor_inertia, gear_ratio=c.gear_ratio, options=c.options
    )
    study.seconds["series_stiffness_study"] = time.perf_counter() - t
    if progress:
        progress(
            f"series stiffness study: {len(study.stiffness_study)} stiffnesses  [{study.seconds['series_stiffness_study']:.1f} s]"
        )
