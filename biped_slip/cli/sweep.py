"""``biped-slip sweep``: a grid of cases (one step or a run each) into one Parquet table, resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import defaults
from ..sweeps.cases import CONTROLLERS, PARAMETERS
from .common import add_law_arg, option, print_json


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="a grid of cases (one step or a run each) into a Parquet table")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=START:STOP:COUNT",
        help="a swept parameter, as start:stop:count or v1,v2,...; repeat for a grid. Names: "
        + ", ".join(PARAMETERS)
        + " (model_error: runs only)",
    )
    option(p, "--variant", source=defaults, field="VARIANT", help="variants, comma-separated (default %(default)s)")
    p.add_argument("--urdf", default=None, metavar="FILE", help="your own biped's URDF (SRDF beside it)")
    option(
        p,
        "--controller",
        source=defaults,
        field="SWEEP_CONTROLLER",
        choices=CONTROLLERS,
        help="one step with the paper's law (default), its dynamic extension, or a run of --param steps",
    )
    add_law_arg(p)
    p.add_argument("--out", default="sweep.parquet", help="the Parquet file (rerun into it to resume)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="a Dask scheduler to send the cases to")
    option(
        p,
        "--scheduler-timeout",
        source=defaults,
        field="SCHEDULER_TIMEOUT",
        type=float,
        metavar="S",
        help="[s] how long to try to reach the scheduler (default %(default)g)",
    )
    option(
        p,
        "--lock-timeout",
        source=defaults,
        field="SWEEP_LOCK_TIMEOUT",
        type=float,
        metavar="S",
        help="[s] how long to wait for another sweep writing the same --out (default %(default)g: refuse at once)",
    )
    p.add_argument("--command-line", default=None, help=argparse.SUPPRESS)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    """A grid of cases into one Parquet file, on local processes or a Dask cluster."""
    from ..errors import ParameterError
    from ..sweeps.cases import grid, parse_param
    from ..sweeps.execute import run_sweep

    if args.workers is not None and args.scheduler is not None:
        raise ParameterError("give --workers (local processes) or --scheduler (a Dask cluster), not both")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers {args.workers}: it must be >= 1")
    for name in ("scheduler_timeout", "lock_timeout"):
        if not getattr(args, name) >= 0:
            raise ParameterError(f"--{name.replace('_', '-')} {getattr(args, name)}: it must be >= 0 s")
    params = dict(parse_param(p) for p in args.param)
    variants = [v.strip() for v in args.variant.split(",") if v.strip()]
    fixed: dict = {"urdf": str(Path(args.urdf).resolve())} if args.urdf else {}
    if args.law != "paper":
        fixed["law"] = args.law
    cases = grid(params, variants, controller=args.controller, **fixed)  # every spec validated before any case runs
    report = run_sweep(
        cases,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.quiet,
        command=" ".join(["biped-slip", *sys.argv[1:]]) if args.command_line is None else args.command_line,
        lock_timeout=args.lock_timeout,
        scheduler_timeout=args.scheduler_timeout,
    )
    if args.json:
        print_json(report.to_dict())
    elif not args.quiet:
        print(
            f"{report.cases} cases ({report.computed} computed, {report.skipped} already in {report.out}, "
            f"{report.failed} failed) in {report.seconds:.1f} s"
        )
    return 0
