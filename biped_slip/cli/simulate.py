"""``biped-slip simulate``: one synchronized step (the paper's law, the law as a QP within the motor
limits and the friction cone, or its dynamic extension)."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import defaults
from ..sim.options import SimulationOptions
from .common import (
    EXIT_NOT_SYNCHRONIZABLE,
    add_gait_args,
    add_integration_args,
    add_law_arg,
    add_limit_args,
    add_model_args,
    add_plant_args,
    add_series_stiffness_arg,
    add_stance_args,
    add_torso_args,
    build_robot,
    control_rate,
    find_gait,
    float_list,
    option,
    print_json,
)


def add_parser(sub) -> None:
    p = sub.add_parser("simulate", help="simulate one synchronized running step")
    add_model_args(p)
    add_gait_args(p)
    p.add_argument(
        "--q0",
        type=lambda s: float_list(s, 4, "--q0"),
        default=None,
        metavar="Q1,Q2,Q3,Q4",
        help="touchdown posture [rad] instead of the IK",
    )
    p.add_argument("--zero-angular-momentum", action="store_true", help="also zero angular momentum about the CoM")
    add_law_arg(p, series=True)
    add_stance_args(p)
    add_torso_args(p)
    add_plant_args(p)
    add_limit_args(p)
    add_series_stiffness_arg(p)
    option(
        p,
        "--motor-offset",
        source=defaults,
        field="MOTOR_OFFSET",
        type=float,
        metavar="RAD",
        help="dynamic extension: start the motors this far off their target [rad] (default %(default)g)",
    )
    add_integration_args(p, SimulationOptions())
    p.add_argument("--out", default="results", help="folder for the .npz, CSV and JSON (default %(default)s/)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..errors import SynchronizationImpossible
    from ..robot.initial_state import InitialStateOptions
    from ..running import simulate_step

    biped = build_robot(args)
    gait = find_gait(args)
    options = SimulationOptions(rtol=args.rtol, atol=args.atol, max_step=args.max_step)
    initial = InitialStateOptions(zero_angular_momentum=args.zero_angular_momentum)
    rate = control_rate(args)
    try:
        if rate is not None:
            result = _sampled_step(biped, gait, args, rate)
        else:
            result = simulate_step(
                biped,
                gait,
                q0=args.q0,
                law=args.law,
                options=options,
                initial=initial,
                motor_offset=args.motor_offset,
                allocation=args.allocation,
                friction=args.friction,
                feedback_frequency=args.feedback_frequency,
            )
    except SynchronizationImpossible as exc:
        verdict = {
            "variant": biped.variant,
            "synchronizable": False,
            "reason": str(exc),
            "b_prime_norm": exc.b_prime_norm,
            "rotor_inertia": biped.rotor_inertia,
            "hint": "the dynamic extension of the law synchronizes it: --law dynamic-extension",
        }
        if args.json:
            print_json(verdict)
        sys.stderr.write(
            f"biped-slip: the {biped.variant} variant cannot be synchronized by the paper's law "
            f"(||B'|| = {exc.b_prime_norm:.3g}); try --law dynamic-extension\n"
        )
        return EXIT_NOT_SYNCHRONIZABLE
    out = Path(args.out)
    stem = f"step_{biped.variant}"
    path = result.save(out / f"{stem}.npz")
    result.save_csv(out, stem)
    summary = {**result.step_summary(), "trajectory": str(path)}
    if args.json:
        print_json(summary)
    else:
        _print(biped, summary, path)
    return 0 if summary["stance_end"] == "takeoff" else 1


def _sampled_step(biped, gait, args, rate: float):
    """One step of the running controller sampled at ``rate`` [Hz] on ``args.plant``: it starts from
    the robot's periodic gait (not the IK of the continuous step) and plans its flight."""
    from ..errors import ParameterError
    from ..plant import run_sampled
    from ..running.options import RunOptions

    if args.q0 is not None or args.law == "dynamic-extension" or args.series_stiffness is not None:
        raise ParameterError(
            "--control-rate and --plant run the running controller from its periodic gait: not with --q0, "
            "--series-stiffness or the dynamic extension"
        )
    options = RunOptions(allocation=args.allocation, friction=args.friction)
    return run_sampled(biped, gait, steps=1, options=options, control_rate=rate, plant=args.plant, law=args.law)


def _print(biped, s: dict, path) -> None:
    print(
        f"{biped.variant}, rotor inertia {biped.rotor_inertia:g} kg m^2: stance {s['stance_time'] * 1e3:.2f} ms "
        f"({s['stance_end']}), sync error rho {s['sync_error']['rho']:.1e} m, gamma {s['sync_error']['gamma']:.1e} rad"
    )
    print("  peak motor torque [N m]: " + ", ".join(f"{n} {v:.1f}" for n, v in zip(s["motors"], s["peak_torque"])))
    print("  peak motor power [W]:    " + ", ".join(f"{n} {v:.0f}" for n, v in zip(s["motors"], s["peak_power"])))
    if any(s["saturated_time"]):
        print(
            "  at a torque bound [ms]:  "
            + ", ".join(f"{n} {1e3 * v:.2f}" for n, v in zip(s["motors"], s["saturated_time"]))
        )
    print(
        f"  friction ratio used: {s['friction_ratio_peak']:.3f}"
        if s.get("friction_ratio_peak") is not None
        else "  friction ratio used: none"
    )
    print("  events: " + ", ".join(f"{e['name']} at {e['time'] * 1e3:.2f} ms" for e in s["events"]))
    print(f"  wrote {path}")
