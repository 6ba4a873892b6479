"""``biped-slip check``: Pinocchio against the sympy derivation and MuJoCo, on any description."""

from __future__ import annotations

from .. import defaults
from .common import add_model_args, build_robot, option, print_json


def add_parser(sub) -> None:
    p = sub.add_parser("check", help="Pinocchio against the sympy derivation and MuJoCo, on any description")
    add_model_args(p)
    option(
        p,
        "--states",
        source=defaults,
        field="CHECK_STATES",
        type=int,
        help="random states per comparison (default %(default)s)",
    )
    option(p, "--seed", source=defaults, field="CHECK_SEED", type=int, help="random seed (default %(default)s)")
    option(
        p,
        "--tolerance",
        source=defaults,
        field="CHECK_TOLERANCE",
        type=float,
        help="largest relative error accepted (default %(default)g)",
    )
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo comparison")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    """Pinocchio against the sympy derivation (and MuJoCo) on a description; exit 1 above the tolerance."""
    from ..verification.crosscheck import check_description

    report = check_description(
        build_robot(args), states=args.states, seed=args.seed, tolerance=args.tolerance, mujoco=not args.no_mujoco
    )
    if args.json:
        print_json(report)
        return 0 if report["ok"] else 1
    print(
        f"{report['robot']}: largest relative error over {report['states']} random states "
        f"(tolerance {report['tolerance']:g})"
    )
    print(f"| {'quantity':34s} | {'reference':9s} | {'max rel. error':>14s} | verdict |")
    for row in report["rows"]:
        print(
            f"| {row['quantity']:34s} | {row['reference']:9s} | {row['max_relative_error']:14.2e} | "
            f"{'ok' if row['ok'] else 'FAIL'} |"
        )
    for note in report["notes"]:
        print(f"  note: {note}")
    return 0 if report["ok"] else 1
