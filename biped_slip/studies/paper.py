"""The paper's study (section IV) in one call: five cases, figures, tables and trajectories.

Cases: parallel springs and no springs, each with and without rotor inertia, at the default
gait (10 m/s, touchdown angle 0.33 rad), and the series variant (reported not synchronizable,
with the norm of B'). :func:`run_study` returns the results; :func:`reproduce` also writes
``fig3a.png`` ... ``fig5b.png``, ``fig_sync_error.png``, ``results.json``, ``results.md``, one
``.npz`` per case and (optionally) the meshcat ``step.html``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import defaults
from ..control.pinv import b_prime
from ..errors import OutputError, ParameterError, SynchronizationImpossible
from ..robot.model import build_biped
from ..running import simulate_step
from ..sim import SimulationOptions
from ..template.gait import PeriodicGait, find_periodic_gait
from .claim import add_claim
from .torso import add_torso  # beyond the paper: the robot with a torso beside this one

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


#: Beyond the paper: the series robot synchronized by the dynamic extension of the law, at the
#: paper's stiffnesses and at an ATRIAS-like 3000 N m/rad on every spring.
BEYOND = (
    ("series_de_paper", None, "series springs 200/1000/500 N m/rad, dynamic extension"),
    ("series_de_3000", 3000.0, "series springs 3000 N m/rad, dynamic extension"),
)
#: The stiffness study's grid [N m/rad] (the same stiffness on the three springs).
STIFFNESS_GRID = tuple(float(k) for k in np.geomspace(100.0, 1e5, 10))


def _series_biped(stiffness, config: StudyConfig):
    """The series robot with ``stiffness`` [N m/rad] on every spring (None: the description's)."""
    biped = build_biped("series", rotor_inertia=config.rotor_inertia, gear_ratio=config.gear_ratio)
    if stiffness is None:
        return biped
    k = dict.fromkeys(biped.spring_names, float(stiffness))
    return build_biped("series", rotor_inertia=config.rotor_inertia, gear_ratio=config.gear_ratio, stiffness=k)


def series_stiffness_study(gait, config: StudyConfig = StudyConfig(), stiffnesses=STIFFNESS_GRID) -> list[dict]:
    """Peak motor torque [N m], peak power [W] and peak spring deflection [rad] of the series robot
    (dynamic extension) against the series stiffness [N m/rad], the same on the three springs."""
    rows = []
    for k in stiffnesses:
        if not (math.isfinite(k) and k > 0):
            raise ParameterError(f"series stiffness {k} N m/rad: it must be > 0")
        d = simulate_step(
            _series_biped(k, config), gait, law="dynamic-extension", options=config.options, with_flight=False
        ).step_summary()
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


def run_beyond(study: Study, progress=None) -> None:
    """Add the dynamic-extension cases and the stiffness study to ``study``."""
    for name, k, label in BEYOND:
        t = time.perf_counter()
        study.beyond[name] = simulate_step(
            _series_biped(k, study.config), study.gait, law="dynamic-extension", options=study.config.options
        )
        study.seconds[name] = time.perf_counter() - t
        d = study.beyond[name].step_summary()
        if progress:
            progress(
                f"{label}: sync error {max(d['sync_error'].values()):.1e}, peak torque {max(d['peak_torque']):.1f} N m, "
                f"peak deflection {max(d['spring_deflection_peak']):.2f} rad  [{study.seconds[name]:.2f} s]"
            )
    t = time.perf_counter()
    study.stiffness_study = series_stiffness_study(study.gait, study.config)
    study.seconds["series_stiffness_study"] = time.perf_counter() - t
    if progress:
        progress(
            f"series stiffness study: {len(study.stiffness_study)} stiffnesses  [{study.seconds['series_stiffness_study']:.1f} s]"
        )


def beyond_table(study: Study) -> str:
    """One row per synchronized case, the dynamic-extension series robot beside the others."""
    s = study.summaries()
    lines = [
        "| Case | Sync error [m, rad] | Peak torque hip / st. knee / sw. knee [N m] | Peak power [kW] "
        "| Peak spring deflection [rad] |",
        "|---|---|---|---|---|",
    ]
    rows = [(CASES[i].label, s[CASES[i].name]) for i in (0, 2)]
    rows += [(label, study.beyond[name].step_summary()) for name, _, label in BEYOND if name in study.beyond]
    for label, d in rows:
        defl = " / ".join(f"{x:.3f}" for x in d["spring_deflection_peak"]) if "spring_deflection_peak" in d else "-"
        lines.append(
            f"| {label} | {max(d['sync_error'].values()):.1e} | "
            f"{' / '.join(f'{x:.1f}' for x in d['peak_torque'])} | "
            f"{' / '.join(f'{x / 1e3:.1f}' for x in d['peak_power'])} | {defl} |"
        )
    return "\n".join(lines)


def markdown_table(study: Study) -> str:
    """The comparison table (Markdown), as in results.md and the README."""
    lines = ["| Quantity | Paper | biped_slip |", "|---|---|---|"]
    for row in study.comparison():
        lines.append(f"| {row['quantity']} | {row['paper']} | {row['ours']} |")
    return "\n".join(lines)


def cases_table(study: Study) -> str:
    s = study.summaries()
    lines = [
        "| Case | Stance [ms] | Sync error rho [m] / gamma [rad] | Peak torque hip / st. knee / sw. knee [N m] "
        "| Peak power [kW] | Motor work, positive and negative [J] |",
        "|---|---|---|---|---|---|",
    ]
    for case in CASES:
        d = s[case.name]
        if not d.get("synchronizable", True):
            lines.append(f"| {case.label} | - | not synchronizable (norm of B' {d['b_prime_norm']:.1e}) | - | - | - |")
            continue
        pt = " / ".join(f"{x:.1f}" for x in d["peak_torque"])
        pp = " / ".join(f"{x / 1e3:.1f}" for x in d["peak_power"])
        w = " / ".join(
            f"+{p:.0f} {n:.0f}".replace("-0", "0") if round(n) == 0 else f"+{p:.0f} {n:.0f}"
            for p, n in zip(d["positive_work"], d["negative_work"])
        )
        lines.append(
            f"| {case.label} | {1e3 * d['stance_time']:.2f} | {d['sync_error']['rho']:.1e} / "
            f"{d['sync_error']['gamma']:.1e} | {pt} | {pp} | {w} |"
        )
    return "\n".join(lines)


OUR_FILES = (
    *(f"fig{n}.png" for n in ("3a", "3b", "4a", "4b", "4c", "5a", "5b", "_sync_error", "_series", "_series_stiffness")),
    "fig_claim.png",
    "results.json",
    "results.md",
)


def _check_writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".biped_slip_write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None


def write_outputs(study: Study, out: Path, html: bool = True) -> list[Path]:
    """Write the figures, tables, trajectories (and step.html) into ``out``; only our own files."""
    from .. import plots

    written = []
    r = study.results
    written.append(plots.save(plots.com_trajectories(r["parallel_rotor"]), out / "fig3a.png"))
    written.append(
        plots.save(plots.stick_diagram(r["parallel_rotor"], study.bipeds["parallel_rotor"]), out / "fig3b.png")
    )
    figs = (
        ("fig4a.png", "parallel_rotor", "torque", "Fig. 4a: motor torques, parallel springs, with rotor inertia"),
        ("fig4b.png", "parallel_norotor", "torque", "Fig. 4b: motor torques, parallel springs, without rotor inertia"),
        ("fig4c.png", "parallel_rotor", "power", "Fig. 4c: motor powers, parallel springs, with rotor inertia"),
        ("fig5a.png", "nospring_rotor", "torque", "Fig. 5a: motor torques, no springs, with rotor inertia"),
        ("fig5b.png", "nospring_norotor", "torque", "Fig. 5b: motor torques, no springs, without rotor inertia"),
    )
    for name, case, quantity, title in figs:
        written.append(plots.save(plots.motor_series(r[case], quantity, title), out / name))
    labels = {c.name: c.label for c in CASES}
    written.append(plots.save(plots.sync_error({labels[k]: v for k, v in r.items()}), out / "fig_sync_error.png"))
    if study.beyond:
        written.append(
            plots.save(
                plots.series_torques({label: study.beyond[name] for name, _, label in BEYOND}),
                out / "fig_series.png",
            )
        )
    if study.stiffness_study:
        motors = study.bipeds["series_rotor"].motors
        written.append(
            plots.save(
                plots.series_stiffness(study.stiffness_study, [m.label for m in motors]),
                out / "fig_series_stiffness.png",
            )
        )
    for name, res in r.items():
        written.append(res.save(out / f"{name}.npz"))
    doc = {
        "config": {**asdict(study.config), "options": asdict(study.config.options)},
        "gait": study.gait.to_dict(),
        "cases": study.summaries(),
        "comparison": [{k: v for k, v in row.items()} for row in study.comparison()],
        "paper": PAPER,
        "assumptions": list(ASSUMPTIONS),
        "seconds": study.seconds,
        "beyond_the_paper": {name: study.beyond[name].step_summary() for name in study.beyond},
        "series_stiffness_study": study.stiffness_study,
    }
    (out / "results.json").write_text(json.dumps(doc, indent=2, default=float))
    written.append(out / "results.json")
    md = (
        [
            "# biped_slip: the paper's study, reproduced",
            "",
            f"Gait: {study.config.speed:g} m/s, touchdown angle {study.config.touchdown_angle:g} rad; rotor inertia "
            f"{study.config.rotor_inertia:g} kg m^2, gear ratio {study.config.gear_ratio:g}.",
            "",
            "## Comparison with the paper",
            "",
            markdown_table(study),
            "",
            "## Every case",
            "",
            cases_table(study),
            "",
            "## Beyond the paper: the series robot synchronized (dynamic extension of the law)",
            "",
            beyond_table(study),
            "",
            "## Assumptions not in the paper",
            "",
        ]
        + [f"- {a}" for a in ASSUMPTIONS]
        + [""]
    )
    (out / "results.md").write_text("\n".join(md))
    written.append(out / "results.md")
    if html:
        from ..viz.meshcat import export_html

        written.append(export_html(r["parallel_rotor"], study.bipeds["parallel_rotor"], out / "step.html"))
    return written


def reproduce(
    out="results",
    rotor_inertia: float = defaults.ROTOR_INERTIA,
    gear_ratio: float = defaults.GEAR_RATIO,
    speed: float = defaults.SPEED,
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE,
    quiet: bool = False,
    html: bool = True,
    claim: bool = True,
    claim_speeds=defaults.CLAIM_SPEEDS,
    claim_steps: int = defaults.STEPS,
) -> Study:
    """Run the study and write every output into ``out`` (``claim``: also the paper's claim,
    :mod:`biped_slip.studies.claim`). Returns the :class:`Study`."""
    out = Path(out)
    _check_writable(out)
    t0 = time.perf_counter()
    say = None if quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    study = run_study(StudyConfig(speed, touchdown_angle, rotor_inertia, gear_ratio), say)
    run_beyond(study, say)
    try:
        write_outputs(study, out, html=html)
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    if say:
        print(markdown_table(study))
    add_torso(study, out, say)
    if claim:
        add_claim(out, say, claim_speeds, claim_steps)
    study.seconds["total"] = time.perf_counter() - t0
    if say:
        say(
            f"wrote the figures, tables and {len(study.results)} trajectories into {out} in {study.seconds['total']:.1f} s"
        )
    return study
