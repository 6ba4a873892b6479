"""``biped-slip gait`` (a periodic SLIP gait and its stability) and ``biped-slip gait-map`` (the map)."""

from __future__ import annotations

from pathlib import Path

from .. import defaults
from ..defaults import SLIP_POLICIES as POLICIES
from .common import add_gait_args, option, print_json, value_range


def add_parser(sub) -> None:
    p = sub.add_parser("gait", help="find a periodic SLIP gait and its stability")
    add_gait_args(p)
    p.add_argument("--apex-height", type=float, default=None, help="apex height [m] instead of the touchdown angle")
    option(
        p,
        "--policy",
        source=defaults,
        field="SLIP_POLICY",
        choices=POLICIES,
        help="touchdown-angle policy (default %(default)s)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)

    p = sub.add_parser("gait-map", help="SLIP self-stability map (PNG)")
    p.add_argument("--out", default="map.png", help="the PNG to write (default %(default)s)")
    option(
        p,
        "--resolution",
        source=defaults,
        field="MAP_RESOLUTION",
        type=int,
        help="cells per axis (default %(default)s)",
    )
    p.add_argument("--axis", default="speed", choices=("speed", "stiffness"), help="the map's second axis")
    option(
        p,
        "--angle-range",
        source=defaults,
        field="MAP_ANGLE_RANGE",
        type=value_range,
        help="touchdown angles [rad], min,max",
    )
    option(
        p,
        "--speed-range",
        source=defaults,
        field="MAP_SPEED_RANGE",
        type=value_range,
        help="speeds [m/s], min,max (default %(default)s)",
    )
    option(
        p,
        "--stiffness-range",
        source=defaults,
        field="MAP_STIFFNESS_RANGE",
        type=value_range,
        help="stiffness [N/m], min,max (default %(default)s)",
    )
    option(
        p,
        "--speed",
        source=defaults,
        field="SPEED",
        type=float,
        help="speed [m/s] of the stiffness map (default %(default)g)",
    )
    option(
        p,
        "--policy",
        source=defaults,
        field="SLIP_POLICY",
        choices=POLICIES,
        help="touchdown-angle policy (default %(default)s)",
    )
    p.add_argument("--processes", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run_map)


def run(args) -> int:
    from ..template.gait import find_periodic_gait
    from ..template.slip import SlipParams

    params = SlipParams(stiffness=args.stiffness)
    if args.apex_height is not None:
        gait = find_periodic_gait(args.speed, apex_height=args.apex_height, params=params, policy=args.policy)
    else:
        gait = find_periodic_gait(args.speed, touchdown_angle=args.touchdown_angle, params=params, policy=args.policy)
    d = gait.to_dict()
    if args.json:
        print_json(d)
        return 0
    td = d["touchdown"]
    print(
        f"periodic SLIP gait at {d['speed']} m/s, touchdown angle {d['touchdown_angle']:.4f} rad ({d['policy']} policy)"
    )
    print(f"  touchdown: l_dot {td['l_dot']:.4f} m/s, alpha_dot {td['alpha_dot']:.4f} rad/s, vy {td['vy']:.4f} m/s")
    print(
        f"  stance {d['stance_time'] * 1e3:.2f} ms, flight {d['flight_time'] * 1e3:.2f} ms, "
        f"apex {d['apex_height']:.4f} m, peak force {d['peak_force']:.0f} N, residual {d['residual']:.1e}"
    )
    print(f"  |eigenvalues| {', '.join(f'{m:.4f}' for m in d['eigenvalue_magnitudes'])}: {d['verdict']}")
    return 0


def run_map(args) -> int:
    import numpy as np

    from ..errors import OutputError, ParameterError
    from ..parallel import process_pool
    from ..plots import save
    from ..plots import stability_map as plot_stability_map
    from ..progress import progress_bar
    from ..template.gait import stability_map

    if not 2 <= args.resolution <= defaults.MAP_MAX_RESOLUTION:
        raise ParameterError(
            f"--resolution {args.resolution}: cells per axis in [2, {defaults.MAP_MAX_RESOLUTION}] "
            f"({defaults.MAP_MAX_RESOLUTION**2} cells at most)"
        )
    angles = np.linspace(*args.angle_range, args.resolution)
    axis = (
        {"speeds": np.linspace(*args.speed_range, args.resolution)}
        if args.axis == "speed"
        else {"stiffnesses": np.linspace(*args.stiffness_range, args.resolution), "speed": args.speed}
    )
    cells = args.resolution**2
    with progress_bar(cells, f"stability map ({args.axis})", not args.quiet, "cell") as bar:
        with process_pool(args.processes) as executor:
            smap = stability_map(angles, policy=args.policy, executor=executor, progress=bar.update, **axis)
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        save(plot_stability_map(smap), out)
    except OSError as exc:
        raise OutputError(f"cannot write {out}: {exc.strerror or exc}") from None
    if not args.quiet:
        c = smap.counts()
        print(
            f"wrote {out}: {int(smap.exists.sum())} of {smap.exists.size} cells have a periodic gait, "
            f"{c['stable']} stable, {c['neutral']} neutral, {c['unstable']} unstable; "
            f"{c['not_converged']} searches did not converge"
        )
    return 0
