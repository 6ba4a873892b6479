"""``biped-slip reproduce``: the paper's study, beyond it (the series robot, the torso robot) and its
claim answered, written into one folder: ``fig3a.png`` ... ``fig5b.png``, ``fig_sync_error.png``,
``fig_series*.png``, ``fig_claim.png``, ``results.json``, ``results.md``, one ``.npz`` (and ``.json``)
per case and the meshcat ``step.html``."""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict
from pathlib import Path

from .. import defaults
from ..errors import OutputError, ParameterError
from ..outputs import check_folder, staged
from ..progress import reporting
from .claim import add_claim
from .paper import ASSUMPTIONS, CASES, PAPER, Study, StudyConfig, run_beyond, run_study
from .series_stiffness import BEYOND
from .torso import TORSO_CASES, add_torso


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


def check_reproduce(speed, touchdown_angle, rotor_inertia, gear_ratio, claim_speeds, claim_steps) -> tuple:
    """A clear error for inputs the study cannot take (before anything runs or is written); returns
    the claim's speeds as a tuple of floats."""
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError(f"speed {speed!r} m/s: it must be finite and > 0")
    if not 0 < touchdown_angle < math.pi / 2:
        raise ParameterError(f"touchdown angle {touchdown_angle!r} rad: it must be in (0, pi/2)")
    if not (math.isfinite(rotor_inertia) and rotor_inertia >= 0):
        raise ParameterError(f"rotor inertia {rotor_inertia!r} kg m^2: it must be finite and >= 0")
    if not (math.isfinite(gear_ratio) and gear_ratio > 0):
        raise ParameterError(f"gear ratio {gear_ratio!r}: it must be finite and > 0")
    speeds = tuple(float(v) for v in claim_speeds)
    if not speeds or not all(math.isfinite(v) and v > 0 for v in speeds):
        raise ParameterError(
            f"claim speeds {', '.join(f'{v:g}' for v in speeds) or 'none'} m/s: one or more, each finite and > 0"
        )
    if not (isinstance(claim_steps, int) and not isinstance(claim_steps, bool) and claim_steps >= 1):
        raise ParameterError(f"claim steps {claim_steps!r}: an integer >= 1")
    return speeds


#: Every file :func:`reproduce` writes into its folder (a new call replaces them all).
REPRODUCE_FILES = (
    *OUR_FILES,
    "step.html",
    *(f"{c.name}.{ext}" for c in CASES for ext in ("npz", "json")),
)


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
    :mod:`biped_slip.studies.claim`). Returns the :class:`Study`. Every input is checked before
    anything runs, and the files are written into a staging folder that replaces ``out``'s own
    files only once all are written (:func:`~biped_slip.outputs.staged`): a failed call leaves
    ``out`` as it was. Unless ``quiet``, a line per part goes to stderr (and a progress bar where
    stderr is a terminal)."""
    claim_speeds = check_reproduce(speed, touchdown_angle, rotor_inertia, gear_ratio, claim_speeds, claim_steps)
    check_folder(out)
    t0 = time.perf_counter()
    total = len(CASES) + 1 + len(BEYOND) + 1 + len(TORSO_CASES) + 1 + (4 * len(claim_speeds) + 1 if claim else 0)
    with reporting(total, "reproduce", quiet) as report:

        def say(line: str) -> None:
            report.say(line)
            report.tick()

        study = run_study(StudyConfig(speed, touchdown_angle, rotor_inertia, gear_ratio), say)
        run_beyond(study, say)
        with staged(out, REPRODUCE_FILES) as tmp:
            try:
                write_outputs(study, tmp, html=html)
            except OSError as exc:
                raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
            report.tick(stage="reproduce: torso")
            if not quiet:
                print(markdown_table(study))
            add_torso(study, tmp, say if not quiet else None)
            if claim:
                report.bar.set_description_str("reproduce: the paper's claim")
                add_claim(tmp, say if not quiet else None, claim_speeds, claim_steps, tick=report.tick)
            study.seconds["total"] = time.perf_counter() - t0
    if not quiet:
        report.say(
            f"wrote the figures, tables and {len(study.results)} trajectories into {out} in {study.seconds['total']:.1f} s"
        )
    return study
