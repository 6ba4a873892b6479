"""The ``biped-slip`` command line.

Every error the library raises on purpose (``biped_slip.errors``) becomes one line on stderr and
exit code 2; bad arguments also exit 2. ``simulate --variant series`` prints its JSON verdict and
exits with :data:`EXIT_NOT_SYNCHRONIZABLE` (3); ``simulate`` exits 1 when the stance ended by another
event than take-off (its JSON names the event). Heavy modules are imported only by the
subcommand that needs them.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_ERROR = 2
#: Exit code of ``simulate`` when the variant cannot be synchronized (series springs).
EXIT_NOT_SYNCHRONIZABLE = 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not argparse's usage block
        sys.stderr.write(f"biped-slip: error: {message}\n")
        raise SystemExit(EXIT_ERROR)


def _float_list(text: str, n: int, what: str):
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{what} must be {n} finite comma-separated numbers, got {text!r}")
    return values


def _range(text: str):
    return _float_list(text, 2, "a range")


def _print_json(obj) -> None:
    from .json_tools import json_default

    print(json.dumps(obj, indent=2, default=json_default))


def _add_model_args(p, own_robot: bool = True):
    from . import defaults

    p.add_argument("--variant", default="parallel", help="parallel, nospring or series (default parallel)")
    if own_robot:
        p.add_argument(
            "--urdf",
            default=None,
            metavar="FILE",
            help="your own kneed-biped URDF instead of a shipped variant (same joint names)",
        )
        p.add_argument(
            "--srdf",
            default=None,
            metavar="FILE",
            help="its SRDF (rotors, postures; default: the URDF's path with .srdf)",
        )
    p.add_argument(
        "--rotor-inertia",
        type=float,
        default=None,
        metavar="KGM2",
        help=f"rotor inertia Ir [kg m^2] (default: the SRDF's, {defaults.ROTOR_INERTIA:g} in the "
        "shipped ones; 0 = no rotors)",
    )
    p.add_argument(
        "--gear-ratio",
        type=float,
        default=None,
        help=f"gear ratio Kg (default: the description's, {defaults.GEAR_RATIO:g} in the shipped ones)",
    )


def _build_biped(args):
    from .model import build_biped

    return build_biped(
        args.variant,
        rotor_inertia=args.rotor_inertia,
        gear_ratio=args.gear_ratio,
        urdf_path=getattr(args, "urdf", None),
        srdf_path=getattr(args, "srdf", None),
    )


def _add_gait_args(p):
    from . import defaults

    p.add_argument(
        "--speed", type=float, default=defaults.SPEED, help=f"forward speed [m/s] (default {defaults.SPEED:g})"
    )
    p.add_argument(
        "--touchdown-angle",
        type=float,
        default=defaults.TOUCHDOWN_ANGLE,
        help=f"touchdown angle [rad] (default {defaults.TOUCHDOWN_ANGLE:g})",
    )
    p.add_argument(
        "--stiffness",
        type=float,
        default=defaults.SLIP_STIFFNESS,
        help=f"SLIP leg stiffness [N/m] (default {defaults.SLIP_STIFFNESS:g})",
    )


def _gait(args):
    from .gait import find_periodic_gait
    from .slip import SlipParams

    return find_periodic_gait(
        args.speed, touchdown_angle=args.touchdown_angle, params=SlipParams(stiffness=args.stiffness)
    )


# ---------------------------------------------------------------------------- commands
def cmd_model(args) -> int:
    biped = _build_biped(args)
    s = biped.summary()
    if args.json:
        _print_json(s)
    else:
        print(
            f"variant {s['variant']}: {s['n_stance_coordinates']} stance coordinates, mass {s['total_mass']} kg, "
            f"gear ratio {s['gear_ratio']:g}, rotor inertia {s['rotor_inertia']:g} kg m^2"
        )
        for j, a in s["armature"].items():
            print(f"  armature {j:20s} {a:8.4f} kg m^2")
        for sp in s["springs"]:
            print(
                f"  spring {sp['name']:20s} on {sp['coordinate']:10s} k = {sp['stiffness']:7.1f} N m/rad, "
                f"free angle {sp['free_angle']:+.4f} rad"
            )
        print(f"  URDF {s['urdf']}\n  SRDF {s['srdf']}")
    return 0


def cmd_gait(args) -> int:
    from .gait import find_periodic_gait
    from .slip import SlipParams

    params = SlipParams(stiffness=args.stiffness)
    if args.apex_height is not None:
        gait = find_periodic_gait(args.speed, apex_height=args.apex_height, params=params, policy=args.policy)
    else:
        gait = find_periodic_gait(args.speed, touchdown_angle=args.touchdown_angle, params=params, policy=args.policy)
    d = gait.to_dict()
    if args.json:
        _print_json(d)
    else:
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


def cmd_gait_map(args) -> int:
    import numpy as np

    from .errors import OutputError, ParameterError
    from .gait import stability_map
    from .plots import save
    from .plots import stability_map as plot_stability_map

    if args.resolution < 2:
        raise ParameterError(f"--resolution {args.resolution}: it must be >= 2")
    if args.processes is not None and args.processes < 1:
        raise ParameterError(f"--processes {args.processes}: it must be >= 1")
    angles = np.linspace(*args.angle_range, args.resolution)
    axis = (
        {"speeds": np.linspace(*args.speed_range, args.resolution)}
        if args.axis == "speed"
        else {"stiffnesses": np.linspace(*args.stiffness_range, args.resolution), "speed": args.speed}
    )
    from tqdm.auto import tqdm

    bar = tqdm(
        total=args.resolution**2, desc=f"stability map ({args.axis})", unit="cell", disable=args.quiet, leave=False
    )
    with _executor(args.processes) as executor:
        smap = stability_map(angles, policy=args.policy, executor=executor, progress=bar.update, **axis)
    bar.close()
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


class _executor:
    """A process pool for ``processes`` > 1 (default: all cores), else no executor (serial)."""

    def __init__(self, processes):
        import os

        self.processes = processes or os.cpu_count() or 1
        self.pool = None

    def __enter__(self):
        if self.processes > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
            self.pool = ProcessPoolExecutor(self.processes, mp_context=ctx)
        return self.pool

    def __exit__(self, *exc):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
        return False


def _series_stiffness(text: str):
    """--series-stiffness K or K1,K2,K3 [N m/rad] (hip, stance knee, swing knee)."""
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--series-stiffness must be K or K1,K2,K3 in N m/rad, got {text!r}") from None
    if len(values) not in (1, 3) or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"--series-stiffness must be K or K1,K2,K3 in N m/rad, got {text!r}")
    return values * 3 if len(values) == 1 else values


def cmd_simulate(args) -> int:
    from .errors import ParameterError, SynchronizationImpossible
    from .initial_state import InitialStateOptions
    from .model import build_biped
    from .sim import SimulationOptions, simulate_robot_step

    stiffness = None
    if args.series_stiffness is not None:
        if any(k <= 0 for k in args.series_stiffness):
            raise ParameterError(f"--series-stiffness {args.series_stiffness} N m/rad: every stiffness must be > 0")
        stiffness = dict(zip(("hip_spring", "stance_knee_spring", "swing_knee_spring"), args.series_stiffness))
    biped = build_biped(
        args.variant,
        rotor_inertia=args.rotor_inertia,
        gear_ratio=args.gear_ratio,
        stiffness=stiffness,
        urdf_path=args.urdf,
        srdf_path=args.srdf,
    )
    if stiffness is not None and not biped.is_series:
        raise ParameterError(f"--series-stiffness applies to springs in series; the {biped.variant} robot has none")
    gait = _gait(args)
    options = SimulationOptions(rtol=args.rtol, atol=args.atol, max_step=args.max_step)
    initial = InitialStateOptions(zero_angular_momentum=args.zero_angular_momentum)
    if args.motor_offset and args.law != "dynamic-extension":
        raise ParameterError("--motor-offset applies to the dynamic-extension law (--law dynamic-extension)")
    try:
        if args.law == "dynamic-extension":
            from .sim.series import simulate_series_step

            series = simulate_series_step(biped, gait, motor_offset=args.motor_offset, options=options)
            result, summary = series.result, series.summary()
        else:
            result = simulate_robot_step(biped, gait, q0=args.q0, options=options, initial=initial)
            summary = result.summary()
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
            _print_json(verdict)
        sys.stderr.write(
            f"biped-slip: the {biped.variant} variant cannot be synchronized by the paper's law "
            f"(||B'|| = {exc.b_prime_norm:.3g}); try --law dynamic-extension\n"
        )
        return EXIT_NOT_SYNCHRONIZABLE
    out = Path(args.out)
    stem = f"step_{biped.variant}"
    path = result.save_npz(out / f"{stem}.npz")
    result.save_csv(out, stem)
    summary["trajectory"] = str(path)
    from .json_tools import write_json

    write_json(out / f"{stem}.json", summary)
    if args.json:
        _print_json(summary)
    else:
        print(
            f"{biped.variant}, rotor inertia {biped.rotor_inertia:g} kg m^2: stance {summary['stance_time'] * 1e3:.2f} ms "
            f"({summary['stance_end']}), sync error rho {summary['sync_error']['rho']:.1e} m, "
            f"gamma {summary['sync_error']['gamma']:.1e} rad"
        )
        print(
            "  peak motor torque [N m]: "
            + ", ".join(f"{n} {v:.1f}" for n, v in zip(summary["motors"], summary["peak_torque"]))
        )
        print(
            "  peak motor power [W]:    "
            + ", ".join(f"{n} {v:.0f}" for n, v in zip(summary["motors"], summary["peak_power"]))
        )
        print("  events: " + ", ".join(f"{e['name']} at {e['time'] * 1e3:.2f} ms" for e in summary["events"]))
        print(f"  wrote {path}")
    return 0 if summary["stance_end"] == "takeoff" else 1


def cmd_reproduce(args) -> int:
    from .study import reproduce

    reproduce(
        out=args.out,
        rotor_inertia=args.rotor_inertia,
        gear_ratio=args.gear_ratio,
        speed=args.speed,
        touchdown_angle=args.touchdown_angle,
        quiet=args.quiet,
        html=not args.no_html,
    )
    return 0


def cmd_show(args) -> int:
    """Simulate the step (or load a run), then write HTML or a GIF, or serve it live."""
    import time

    args.speed_factor_given = args.speed_factor is not None
    if args.speed_factor is None:
        args.speed_factor = 0.1
    from .sim import simulate_robot_step
    from .viz import RunPlayback, StepPlayback, export_html, start_viewer, stop_viewer

    if args.run is not None:  # a saved run: the robot it was run with
        from .model import build_biped
        from .sim.running import load_run

        summary, arrays = load_run(args.run)
        biped = (
            build_biped(summary["variant"]) if summary["variant"] in ("parallel", "nospring") else _build_biped(args)
        )
        result = RunPlayback(summary, arrays)
    else:
        biped = _build_biped(args)
        result = simulate_robot_step(biped, _gait(args))
    if args.gif:
        from .animation import save_gif

        playback = result if isinstance(result, RunPlayback) else StepPlayback(result)
        info = save_gif(
            playback, biped, args.gif, args.speed_factor if args.speed_factor_given else 0.5, min(args.fps, 25.0)
        )
        print(
            f"wrote {args.gif}: {info['frames']} frames at {info['fps']:g} fps ({info['duration']:.1f} s), "
            f"{info['bytes'] / 1e6:.2f} MB"
        )
        if not args.html:
            return 0
    if args.html:
        path = export_html(result, biped, args.html, args.speed_factor, args.fps)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB); open it in any browser, no server needed")
        return 0
    vis, url = start_viewer(result, biped, args.speed_factor, args.fps, args.port)
    print(f"meshcat viewer at {url} (Ctrl-C to stop)", flush=True)
    try:
        t_end = None if args.duration is None else time.monotonic() + args.duration
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        stop_viewer(vis)
    return 0


def cmd_run(args) -> int:
    """Run the robot for many steps; write run.npz, run.json and the figures; exit 1 if it fell."""
    from . import plots
    from .errors import OutputError
    from .sim.running import RunOptions, run

    if args.steps < 1:
        from .errors import ParameterError

        raise ParameterError(f"--steps {args.steps}: it must be >= 1")
    biped = _build_biped(args)
    gait = _gait(args)
    frequency = RunOptions().feedback_frequency if args.feedback_frequency is None else args.feedback_frequency
    options = RunOptions(
        feedback_frequency=0.0 if args.no_feedback else frequency,
        swing_fold=args.swing_fold,
        guide_foot=args.guide_foot,
        guide_foot_from=args.guide_foot_from,
    )
    result = run(
        biped, gait, steps=args.steps, options=options, perturb_apex=args.perturb_apex, model_error=args.model_error
    )
    out = Path(args.out)
    path = result.save_npz(out / "run.npz")
    summary = result.summary()
    summary["trajectory"] = str(path)
    arrays = result.arrays
    written = []
    if not args.no_figures and result.steps_completed:
        try:
            written = [
                plots.save(plots.run_com(summary, arrays), out / "run_com.png"),
                plots.save(plots.run_torques(summary, arrays), out / "run_torques.png"),
                plots.save(
                    plots.run_stride(summary, arrays, biped, step=min(1, result.steps_completed - 1)),
                    out / "run_stride.png",
                ),
                plots.save(plots.run_steps(summary), out / "run_steps.png"),
            ]
        except OSError as exc:
            raise OutputError(f"cannot write figures into {out}: {exc.strerror or exc}") from None
    summary["figures"] = [str(w) for w in written]
    from .json_tools import write_json

    write_json(out / "run.json", summary)
    if args.json:
        _print_json(summary)
    else:
        print(
            f"{biped.variant}: {result.steps_completed} of {args.steps} steps ({result.end}); "
            f"H_G {summary['angular_momentum_about_com']:.3f} kg m^2/s, periodic residual "
            f"{summary['periodic_residual']:.1e}"
        )
        for st in summary["steps"]:
            print(
                f"  step {st['index']:2d}: sync {st['sync_error']:.1e}, landing foot {st['landing_foot_speed']:.1e} m/s, "
                f"impulse {st['impulse']:.2g} N s, clearance {100 * st['min_swing_clearance']:.1f} cm, "
                f"apex {st['apex_height']:.4f} m, peak torque {max(st['peak_torque']):.1f} N m"
            )
        print(f"  wrote {path} and {len(written)} figures")
    return 0 if result.end == "completed" else 1


def cmd_sweep(args) -> int:
    """A grid of cases into one Parquet file, on local processes or a Dask cluster."""
    from .errors import ParameterError
    from .sweeps import grid, parse_param, run_sweep

    if args.workers is not None and args.scheduler is not None:
        raise ParameterError("give --workers (local processes) or --scheduler (a Dask cluster), not both")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers {args.workers}: it must be >= 1")
    params = dict(parse_param(p) for p in args.param)
    variants = [v.strip() for v in args.variant.split(",") if v.strip()]
    fixed = {"urdf": str(Path(args.urdf).resolve())} if args.urdf else {}
    cases = grid(params, variants, controller=args.controller, **fixed)  # every spec validated before any case runs
    report = run_sweep(
        cases,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.quiet,
        command=" ".join(["biped-slip", *sys.argv[1:]]) if args.command_line is None else args.command_line,
    )
    if args.json:
        _print_json(report.to_dict())
    elif not args.quiet:
        print(
            f"{report.cases} cases ({report.computed} computed, {report.skipped} already in {report.out}, "
            f"{report.failed} failed) in {report.seconds:.1f} s"
        )
    return 0


STUDIES = ("gear-ratio", "speed", "springs", "paper-posture")


def cmd_study(args) -> int:
    """One design study: its JSON and its figure into --out."""
    from . import design_studies as ds
    from . import plots
    from .json_tools import plain, write_json

    out = Path(args.out)
    small = args.small
    if args.name == "gear-ratio":
        d = ds.gear_ratio_study(ratios=[10.0, 25.0, 50.0, 100.0] if small else None, workers=args.workers)
        fig = plots.gear_ratio_study(d)
        line = ", ".join(
            f"{v}: Kg {r['optimal_gear_ratio']:.0f} -> {r['optimal_peak_torque']:.1f} N m"
            for v, r in d["variants"].items()
        )
    elif args.name == "speed":
        motor = ds.MotorModel(args.motor_power, args.motor_mass, args.motor_torque)
        d = ds.speed_study(
            speeds=[6.0, 10.0] if small else None,
            motor=motor,
            workers=args.workers,
            gear_ratios={"parallel": 25.0, "nospring": 34.0} if small else None,
        )
        fig = plots.speed_study(d)
        line = ", ".join(f"{v}: fastest {r['fastest_feasible_speed'] or 'none'}" for v, r in d["variants"].items())
    elif args.name == "springs":
        d = {"studies": [ds.springs_study(o, maxiter=10 if small else 400) for o in ("peak_torque", "positive_work")]}
        fig = plots.springs_study(d["studies"])
        line = "; ".join(
            f"min {r['objective']}: {[round(k) for k in r['optimal_stiffness']]} N m/rad" for r in d["studies"]
        )
    else:
        d = ds.paper_posture_study(n=4 if small else 16, q3_range=(-1.2, 0.9), q4_range=(-2.6, -0.1))
        fig = plots.paper_posture_study(d)
        line = (
            f"best posture {[round(q, 3) for q in d['best_posture']]} rad: peaks {d['best_peaks'][0]:.1f} / "
            f"{d['best_peaks'][1]:.1f} N m (paper 74 / 27)"
        )
    name = args.name.replace("-", "_")
    d = plain(d)
    d["figure"] = str(plots.save(fig, _writable(out) / f"study_{name}.png"))
    d["json"] = str(write_json(out / f"study_{name}.json", d))
    if args.json:
        _print_json(d)
    else:
        print(f"{args.name}: {line}\n  wrote {d['figure']} and {d['json']}")
    return 0


def _writable(out: Path) -> Path:
    from .errors import OutputError

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    return out


def cmd_check(args) -> int:
    """Pinocchio against the sympy derivation (and MuJoCo) on a description; exit 1 above the tolerance."""
    from .crosscheck import check_description

    biped = _build_biped(args)
    report = check_description(
        biped, states=args.states, seed=args.seed, tolerance=args.tolerance, mujoco=not args.no_mujoco
    )
    if args.json:
        _print_json(report)
    else:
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


# ---------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    from . import defaults
    from .sweeps import PARAMETERS as SWEEP_PARAMETERS

    parser = _Parser(prog="biped-slip", description="Synchronize kneed biped robots with the SLIP template.")
    from . import __version__

    parser.add_argument("--version", action="version", version=f"biped-slip {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    p = sub.add_parser("model", help="describe a robot variant")
    _add_model_args(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("gait", help="find a periodic SLIP gait and its stability")
    _add_gait_args(p)
    p.add_argument("--apex-height", type=float, default=None, help="apex height [m] instead of the touchdown angle")
    p.add_argument("--policy", default="fixed", help="touchdown-angle policy: fixed or mirror")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_gait)

    p = sub.add_parser("gait-map", help="SLIP self-stability map (PNG)")
    p.add_argument("--out", default="map.png")
    p.add_argument("--resolution", type=int, default=30, help="cells per axis (default 30)")
    p.add_argument("--axis", default="speed", choices=("speed", "stiffness"))
    p.add_argument("--angle-range", type=_range, default=(0.15, 0.45), help="touchdown angles [rad], min,max")
    p.add_argument("--speed-range", type=_range, default=(3.0, 12.0), help="speeds [m/s], min,max")
    p.add_argument("--stiffness-range", type=_range, default=(20e3, 150e3), help="stiffness [N/m], min,max")
    p.add_argument("--speed", type=float, default=defaults.SPEED, help="speed [m/s] of the stiffness map")
    p.add_argument("--policy", default="fixed")
    p.add_argument("--processes", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_gait_map)

    p = sub.add_parser("simulate", help="simulate one synchronized running step")
    _add_model_args(p)
    _add_gait_args(p)
    p.add_argument(
        "--q0",
        type=lambda s: _float_list(s, 4, "--q0"),
        default=None,
        metavar="Q1,Q2,Q3,Q4",
        help="touchdown posture [rad] instead of the IK",
    )
    p.add_argument("--zero-angular-momentum", action="store_true", help="also zero angular momentum about the CoM")
    p.add_argument(
        "--law",
        default="paper",
        choices=("paper", "dynamic-extension"),
        help="the stance law: the paper's (default), or its dynamic extension for series springs",
    )
    p.add_argument(
        "--series-stiffness",
        type=_series_stiffness,
        default=None,
        metavar="K|K1,K2,K3",
        help="series spring stiffness [N m/rad]: one value for all, or hip, stance knee, swing knee",
    )
    p.add_argument(
        "--motor-offset",
        type=float,
        default=0.0,
        metavar="RAD",
        help="dynamic extension: start the motors this far off their target [rad] (default 0)",
    )
    p.add_argument("--rtol", type=float, default=defaults.RTOL, help=f"(default {defaults.RTOL:g})")
    p.add_argument("--atol", type=float, default=defaults.ATOL, help=f"(default {defaults.ATOL:g})")
    p.add_argument("--max-step", type=float, default=defaults.MAX_STEP, help=f"[s] (default {defaults.MAX_STEP:g})")
    p.add_argument("--out", default="results", help="folder for the .npz, CSV and JSON (default results/)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("reproduce", help="the paper's study: figures, table, trajectories")
    p.add_argument("--out", default="results")
    p.add_argument(
        "--rotor-inertia",
        type=float,
        default=defaults.ROTOR_INERTIA,
        help=f"rotor inertia of the 'with' cases [kg m^2] (default {defaults.ROTOR_INERTIA:g})",
    )
    p.add_argument("--gear-ratio", type=float, default=defaults.GEAR_RATIO)
    p.add_argument("--speed", type=float, default=defaults.SPEED, help="[m/s]")
    p.add_argument("--touchdown-angle", type=float, default=defaults.TOUCHDOWN_ANGLE, help="[rad]")
    p.add_argument("--no-html", action="store_true", help="skip the meshcat step.html")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("show", help="play a step in meshcat (live viewer or offline HTML)")
    _add_model_args(p)
    _add_gait_args(p)
    p.add_argument(
        "--run",
        default=None,
        metavar="DIR",
        help="play a run written by 'biped-slip run --out DIR' (its run.npz) instead of one step",
    )
    p.add_argument("--html", default=None, help="write a self-contained HTML animation here instead of serving")
    p.add_argument(
        "--gif", default=None, help="write an animated GIF here (stick figure beside the SLIP; default half speed)"
    )
    p.add_argument(
        "--speed-factor",
        type=float,
        default=None,
        help="playback speed: 1 = real time (default 0.1 for meshcat, 0.5 for a GIF)",
    )
    p.add_argument("--fps", type=float, default=30.0, help="animation frames per second of playback (default 30)")
    p.add_argument("--port", type=int, default=None, help="zmq port of the live meshcat server (default: free)")
    p.add_argument(
        "--duration", type=float, default=None, help="live viewer: seconds to keep serving (default: until Ctrl-C)"
    )
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("run", help="run the robot on the SLIP for many steps (flight control, leg swap)")
    _add_model_args(p)
    _add_gait_args(p)
    p.add_argument("--steps", type=int, default=20, help="steps to run (default 20)")
    p.add_argument(
        "--perturb-apex",
        type=float,
        default=0.0,
        metavar="DY",
        help="raise the first apex by DY [m] at the same energy (default 0)",
    )
    p.add_argument(
        "--model-error",
        type=float,
        default=0.0,
        metavar="E",
        help="the controller's hip mass is off by the fraction E (default 0)",
    )
    p.add_argument(
        "--feedback-frequency", type=float, default=None, help="stance synchronization feedback [rad/s] (default 60)"
    )
    p.add_argument("--no-feedback", action="store_true", help="the paper's law alone in stance")
    p.add_argument(
        "--swing-fold", type=float, default=-0.3, help="extra landing-knee flexion at mid-flight [rad] (default -0.3)"
    )
    p.add_argument(
        "--guide-foot",
        choices=defaults.GUIDE_FOOT_MODES,
        default=defaults.GUIDE_FOOT,
        help=f"when the landing foot follows its predicted world path late in the flight (default {defaults.GUIDE_FOOT}: "
        "when it is above that path, as a wrong model makes it; on an exact model it never is)",
    )
    p.add_argument(
        "--guide-foot-from",
        type=float,
        default=defaults.GUIDE_FOOT_FROM,
        metavar="FRACTION",
        help=f"the fraction of each flight where the foot is checked and guidance may start (default {defaults.GUIDE_FOOT_FROM})",
    )
    p.add_argument("--out", default="results/run", help="folder for run.npz, run.json, figures (default results/run)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("sweep", help="a grid of cases (one step or a run each) into a Parquet table")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=START:STOP:COUNT",
        help="a swept parameter, as start:stop:count or v1,v2,...; repeat for a grid. Names: "
        + ", ".join(SWEEP_PARAMETERS)
        + " (model_error: runs only)",
    )
    p.add_argument("--variant", default="parallel", help="variants, comma-separated (default parallel)")
    p.add_argument("--urdf", default=None, metavar="FILE", help="your own kneed-biped URDF (SRDF beside it)")
    p.add_argument(
        "--controller",
        default="paper",
        choices=("paper", "dynamic-extension", "run"),
        help="one step with the paper's law (default), its dynamic extension, or a run of --param steps",
    )
    p.add_argument("--out", default="sweep.parquet", help="the Parquet file (rerun into it to resume)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="a Dask scheduler to send the cases to")
    p.add_argument("--command-line", default=None, help=argparse.SUPPRESS)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("study", help="a design study: gear-ratio, speed, springs or paper-posture")
    p.add_argument("name", choices=STUDIES)
    p.add_argument("--out", default="results/studies")
    p.add_argument("--workers", type=int, default=2, help="local processes (default 2)")
    p.add_argument(
        "--motor-power",
        type=float,
        default=50e3,
        help="speed study: the motor's peak power [W] (default the paper's 50 kW)",
    )
    p.add_argument("--motor-mass", type=float, default=36.3, help="speed study: the motor's mass [kg] (default 36.3)")
    p.add_argument(
        "--motor-torque",
        type=float,
        default=float("inf"),
        help="speed study: its peak torque [N m] (default: no limit)",
    )
    p.add_argument("--small", action="store_true", help="a shrunk study (for tests and a quick look)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("check", help="Pinocchio against the sympy derivation and MuJoCo, on any description")
    _add_model_args(p)
    p.add_argument("--states", type=int, default=50, help="random states per comparison (default 50)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--tolerance", type=float, default=1e-9, help="largest relative error accepted (default 1e-9)")
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo comparison")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_check)
    return parser


def main(argv=None) -> int:
    from .errors import BipedSlipError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_ERROR
    try:
        return args.func(args)
    except BipedSlipError as exc:
        sys.stderr.write(f"biped-slip: error: {exc}\n")
        return EXIT_ERROR
    except KeyboardInterrupt:
        sys.stderr.write("biped-slip: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
