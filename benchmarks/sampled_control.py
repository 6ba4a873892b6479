#!/usr/bin/env python
"""Convergence of the sampled controller toward the ideal (continuous) run, and MuJoCo's first step.

    python benchmarks/sampled_control.py [--steps 20] [--out benchmarks/sampled_control.json]

For the parallel and the no-spring robot (10 m/s, 0.33 rad) it runs the controller sampled at
500 Hz to 4 kHz on the project's engine, with the torque evaluated at the sample ("sample") and
at the predicted mid-period state ("midpoint", the default), beside the continuous run, and
prints a markdown table (the README's) of the largest synchronization error, the peak motor
torque against the ideal run's, the apex heights and the landing impulses; then MuJoCo at 1 kHz
for timesteps and contact stiffnesses down to the issue's finest. It writes the numbers (JSON)
and the figure ``sampled_control.png`` beside the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

RATES = (500.0, 1000.0, 2000.0, 4000.0)
MUJOCO = ((2e-4, 2e-3), (1e-4, 1e-3), (5e-5, 5e-4))  # (timestep [s], contact time constant [s])


def summary(result, ideal_peak=None) -> dict:
    done = [s for s in result.steps if s.completed]
    apex = [s.apex_height for s in done if s.apex_height is not None]
    impulses = [s.impulse for s in done if s.impulse is not None]
    peak = max((max(s.peak_torque) for s in done), default=float("nan"))
    first = result.steps[0]
    return {
        "end": result.end,
        "steps_completed": len(done),
        "sync_rho_m": max((s.sync_error_rho for s in result.steps if np.isfinite(s.sync_error_rho)), default=None),
        "sync_gamma_rad": max(
            (s.sync_error_gamma for s in result.steps if np.isfinite(s.sync_error_gamma)), default=None
        ),
        "first_stance_sync_rho_m": first.sync_error_rho,
        "peak_torque_Nm": peak,
        "peak_over_ideal": None if ideal_peak is None else peak / ideal_peak,
        "apex_min_m": min(apex, default=None),
        "apex_max_m": max(apex, default=None),
        "impulse_max_Ns": max(impulses, default=None),
        "foot_slip_max_m": max((s.foot_slip for s in result.steps if s.foot_slip is not None), default=None),
        "penetration_max_m": max(
            (s.penetration_peak for s in result.steps if s.penetration_peak is not None), default=None
        ),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--out", default=str(Path(__file__).with_name("sampled_control.json")))
    ap.add_argument("--figure-only", action="store_true", help="redraw the figure from the JSON")
    args = ap.parse_args(argv)
    if args.figure_only:
        figure(json.loads(Path(args.out).read_text()), Path(args.out).with_suffix(".png"))
        return 0

    from biped_slip.plant import MujocoOptions, run_sampled
    from biped_slip.robot.model import build_biped
    from biped_slip.running import find_robot_gait, run
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait()
    rows = []
    for variant in ("parallel", "nospring"):
        biped = build_biped(variant)
        robot_gait = find_robot_gait(biped, gait)
        ideal = run(biped, gait, steps=args.steps, robot_gait=robot_gait)
        base = summary(ideal)
        ideal_peak = base["peak_torque_Nm"]
        rows.append(
            {"variant": variant, "plant": "ideal", "rate_Hz": None, "hold": "continuous", **summary(ideal, ideal_peak)}
        )
        for hold in ("midpoint", "sample"):
            for rate in RATES:
                t = time.perf_counter()
                r = run_sampled(biped, gait, steps=args.steps, control_rate=rate, robot_gait=robot_gait, hold=hold)
                rows.append(
                    {
                        "variant": variant,
                        "plant": "pinocchio",
                        "rate_Hz": rate,
                        "hold": hold,
                        "wall_s": time.perf_counter() - t,
                        **summary(r, ideal_peak),
                    }
                )
                print(f"{variant} {hold} {rate:g} Hz: {rows[-1]['end']}", file=sys.stderr, flush=True)
        for dt, tc in MUJOCO:
            mj = MujocoOptions(timestep=dt, contact_time_constant=tc)
            r = run_sampled(
                biped, gait, steps=args.steps, control_rate=1000.0, robot_gait=robot_gait, plant="mujoco", mujoco=mj
            )
            rows.append(
                {
                    "variant": variant,
                    "plant": f"mujoco dt {dt * 1e3:g} ms, solref {tc * 1e3:g} ms",
                    "rate_Hz": 1000.0,
                    "hold": "midpoint",
                    **summary(r, ideal_peak),
                }
            )
    Path(args.out).write_text(json.dumps(rows, indent=2))

    def f(x, fmt):
        return "-" if x is None else format(x, fmt)

    print(
        "| robot | plant | control | hold | steps | sync rho [m] | sync gamma [rad] | peak torque [N m] (/ ideal) "
        "| apex [m] | landing impulse [N s] | foot travel [mm] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        rate = "continuous" if r["rate_Hz"] is None else f"{r['rate_Hz'] / 1e3:g} kHz"
        steps = f"{r['steps_completed']}" + ("" if r["end"] == "completed" else f" ({r['end']})")
        peak = f"{r['peak_torque_Nm']:.1f}" + ("" if r["peak_over_ideal"] is None else f" ({r['peak_over_ideal']:.2f})")
        apex = "-" if r["apex_min_m"] is None else f"{r['apex_min_m']:.4f}-{r['apex_max_m']:.4f}"
        slip = "-" if r["foot_slip_max_m"] is None else f"{1e3 * r['foot_slip_max_m']:.2f}"
        print(
            f"| {r['variant']} | {r['plant']} | {rate} | {r['hold']} | {steps} | {f(r['sync_rho_m'], '.1e')} | "
            f"{f(r['sync_gamma_rad'], '.1e')} | {peak} | {apex} | {f(r['impulse_max_Ns'], '.2g')} | {slip} |"
        )
    figure(rows, Path(args.out).with_suffix(".png"))
    return 0


def figure(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.0), gridspec_kw={"width_ratios": [1, 1, 0.8]})
    styles = {"parallel": "o", "nospring": "s"}
    for variant, marker in styles.items():
        for hold, ls in (("midpoint", "-"), ("sample", "--")):
            sel = [r for r in rows if r["variant"] == variant and r["plant"] == "pinocchio" and r["hold"] == hold]
            rate = [r["rate_Hz"] for r in sel]
            axes[0].loglog(rate, [r["sync_rho_m"] for r in sel], ls, marker=marker, label=f"{variant}, {hold}")
            axes[1].loglog(rate, [r["peak_over_ideal"] for r in sel], ls, marker=marker, label=f"{variant}, {hold}")
    r0 = np.array(RATES)
    axes[0].loglog(r0, 4e-5 * (1e3 / r0), "k:", lw=0.8, label="first order")
    axes[0].loglog(r0, 3e-5 * (1e3 / r0) ** 2, "k-.", lw=0.8, label="second order")
    axes[0].axhline(2e-4, color="C3", lw=0.8, label="issue's bound, 2e-4 m")
    axes[0].set_ylabel("largest |rho - l| over 20 stances [m]")
    axes[1].axhline(1.0, color="k", lw=0.8)
    axes[1].axhspan(0.8, 1.2, color="0.9", label="within 20 % of the ideal run")
    axes[1].set_ylabel("peak motor torque / ideal run's\n(the held-sample runs run away)")
    axes[1].set_ylim(0.7, 30)
    for ax in axes[:2]:
        ax.set_xlabel("control rate [Hz] (own engine, torques held)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks(RATES, [f"{r / 1e3:g} k" for r in RATES])
    # MuJoCo at 1 kHz: the CoM's largest distance from the SLIP [m] as its timestep shrinks
    ax = axes[2]
    for variant, marker in styles.items():
        sel = [r for r in rows if r["variant"] == variant and r["plant"].startswith("mujoco")]
        dt = [float(r["plant"].split("dt ")[1].split(" ms")[0]) for r in sel]
        ax.plot(dt, [1e3 * r["sync_rho_m"] for r in sel], "-", marker=marker, label=f"{variant}: rho")
        ax.plot(
            dt, [1e3 * 0.69 * r["sync_gamma_rad"] for r in sel], "--", marker=marker, label=f"{variant}: l0 x gamma"
        )
    ax.axhline(1.0, color="C3", lw=0.8, label="issue's bound, 1 mm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks([0.05, 0.1, 0.2], ["0.05\n(solref 0.5)", "0.1\n(1)", "0.2\n(2)"])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("MuJoCo timestep [ms] (solref [ms]), 1 kHz")
    ax.set_ylabel("largest CoM error from the SLIP [mm]")
    ax.set_title("MuJoCo, 20 steps", fontsize=9)
    ax.set_ylim(0.05, 2.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("The sampled controller approaches the continuous one (10 m/s, 0.33 rad, 20 steps)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
