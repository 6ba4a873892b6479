"""``biped-slip reproduce``: the paper's study (figures, results.json, results.md, trajectories, step.html)."""

from __future__ import annotations

from .. import defaults
from .common import numbers, option


def add_parser(sub) -> None:
    c = defaults  # StudyConfig's defaults (the study module is heavy: it is imported when the command runs)
    p = sub.add_parser("reproduce", help="the paper's study: figures, table, trajectories")
    p.add_argument("--out", default="results", help="the folder to write into (default %(default)s)")
    option(
        p,
        "--rotor-inertia",
        source=c,
        field="ROTOR_INERTIA",
        type=float,
        help="rotor inertia of the 'with' cases [kg m^2] (default %(default)g)",
    )
    option(p, "--gear-ratio", source=c, field="GEAR_RATIO", type=float, help="gear ratio (default %(default)g)")
    option(p, "--speed", source=c, field="SPEED", type=float, help="[m/s] (default %(default)g)")
    option(p, "--touchdown-angle", source=c, field="TOUCHDOWN_ANGLE", type=float, help="[rad] (default %(default)g)")
    p.add_argument("--no-html", action="store_true", help="skip the meshcat step.html")
    p.add_argument(
        "--no-claim",
        action="store_true",
        help="skip the paper's claim (both variants run 20 steps at 4 to 10 m/s with a 50 kW-class motor; ~40 s)",
    )
    option(
        p,
        "--claim-speeds",
        source=c,
        field="CLAIM_SPEEDS",
        type=lambda text: tuple(numbers(text)),
        metavar="V1,V2,...",
        help="the claim's speeds [m/s] (default %(default)s)",
    )
    option(
        p, "--claim-steps", source=c, field="STEPS", type=int, help="the claim's steps per speed (default %(default)s)"
    )
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..studies.reproduce import reproduce

    reproduce(
        out=args.out,
        rotor_inertia=args.rotor_inertia,
        gear_ratio=args.gear_ratio,
        speed=args.speed,
        touchdown_angle=args.touchdown_angle,
        quiet=args.quiet,
        html=not args.no_html,
        claim=not args.no_claim,
        claim_speeds=args.claim_speeds,
        claim_steps=args.claim_steps,
    )
    return 0
