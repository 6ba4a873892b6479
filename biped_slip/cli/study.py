"""``biped-slip study NAME``: a design study (gear ratio, speed, springs, the paper's posture)."""

from __future__ import annotations

from .. import defaults
from ..studies import STUDIES
from .common import LIMIT_FLAGS, add_limit_args, numbers, option, print_json, writable


def add_parser(sub) -> None:
    p = sub.add_parser("study", help="a design study: " + ", ".join(STUDIES))
    p.add_argument("name", choices=STUDIES)
    p.add_argument("--out", default="results/studies", help="folder for the JSON and the figure (default %(default)s)")
    option(
        p, "--workers", source=defaults, field="STUDY_WORKERS", type=int, help="local processes (default %(default)s)"
    )
    add_limit_args(
        p,
        "the studies' motor (rotor side, every joint the same; none given: for the gear-ratio and speed studies "
        f"the paper's {defaults.MOTOR_PEAK_POWER / 1e3:g} kW as the peak of a line from a "
        f"{defaults.MOTOR_STALL_TORQUE:g} N m stall torque, for the robustness and random-ground studies no limits)",
        default_text="the paper's motor",
    )
    p.add_argument(
        "--speeds",
        type=numbers,
        default=None,
        metavar="V1,V2,...",
        help="the speed and robustness studies' speeds [m/s] (default: their own, 3 to 12 and 5, 7, 10, 12)",
    )
    p.add_argument(
        "--variants",
        type=lambda text: tuple(x.strip() for x in text.split(",") if x.strip()),
        default=None,
        metavar="V1,V2,...",
        help="the robustness and random-ground studies' robots: parallel, nospring, series (3000 N m/rad springs) "
        "(default: parallel,nospring)",
    )
    p.add_argument("--small", action="store_true", help="a shrunk study (for tests and a quick look)")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar (none is drawn where stderr is not a terminal)"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def study_motor(args):
    """The motor the limit arguments describe (one value each: every joint the same), or None
    (the studies' default, :func:`~biped_slip.studies.motors.paper_motor`)."""
    from ..errors import ParameterError
    from ..robot.records import ActuatorLimits

    given = {}
    for flag, field, _ in LIMIT_FLAGS:
        values = getattr(args, field, None)
        if values is None:
            continue
        if len(values) != 1:
            raise ParameterError(f"{flag}: a study's motor takes one value (every joint the same), got {len(values)}")
        given[field] = values[0]
    return ActuatorLimits(**given) if given else None


def run(args) -> int:
    """One design study: its JSON and its figure into --out."""
    from .. import plots
    from ..json_tools import plain, write_json
    from ..progress import progress_bar
    from ..studies.registry import describe_study, design_study, study_figure

    motor = study_motor(args)
    with progress_bar(None, f"study {args.name}", not args.quiet, "case") as bar:
        raw = design_study(
            args.name,
            small=args.small,
            workers=args.workers,
            motor=motor,
            speeds=args.speeds,
            tick=bar.update,
            variants=args.variants,
        )
    name = args.name.replace("-", "_")
    out = writable(args.out)
    figure = plots.save(study_figure(args.name, raw), out / f"study_{name}.png")
    d = plain(raw)
    d["figure"] = str(figure)
    d["json"] = str(write_json(out / f"study_{name}.json", d))
    if args.json:
        print_json(d)
    else:
        print(f"{args.name}: {describe_study(args.name, d)}\n  wrote {d['figure']} and {d['json']}")
    return 0
