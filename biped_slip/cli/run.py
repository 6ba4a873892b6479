"""``biped-slip run``: many steps (flight control, touchdown, leg swap); ``--replay DIR`` reruns a saved run."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from .. import defaults
from ..defaults import GUIDE_FOOT_MODES, SWINGS
from ..outputs import check_folder, staged
from ..running.options import TOUCHDOWN_POLICIES, RunOptions
from .common import (
    add_gait_args,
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
    option,
    print_json,
)


def add_parser(sub) -> None:
    o = RunOptions()
    p = sub.add_parser("run", help="run the robot on the SLIP for many steps (flight control, leg swap)")
    add_model_args(p)
    add_gait_args(p)
    option(p, "--steps", source=defaults, field="STEPS", type=int, help="steps to run (default %(default)s)")
    option(
        p,
        "--perturb-apex",
        source=defaults,
        field="PERTURB_APEX",
        type=float,
        metavar="DY",
        help="raise the first apex by DY [m] at the same energy (default %(default)g)",
    )
    option(
        p,
        "--model-error",
        source=defaults,
        field="MODEL_ERROR",
        type=float,
        metavar="E",
        help="the controller's hip mass is off by the fraction E (default %(default)g)",
    )
    option(
        p,
        "--feedback-frequency",
        source=o,
        field="feedback_frequency",
        type=float,
        help="stance synchronization feedback [rad/s] (default %(default)g)",
    )
    p.add_argument("--no-feedback", action="store_true", help="the paper's law alone in stance")
    add_law_arg(p)
    add_stance_args(p, feedback=False)
    add_torso_args(p)
    add_limit_args(p)
    add_series_stiffness_arg(p)
    option(
        p,
        "--swing-fold",
        source=o,
        field="swing_fold",
        type=float,
        help="extra landing-knee flexion at mid-flight [rad] (default %(default)g)",
    )
    option(
        p,
        "--guide-foot",
        source=o,
        field="guide_foot",
        choices=GUIDE_FOOT_MODES,
        help="when the landing foot follows its predicted world path late in the flight (default %(default)s: "
        "when it is above that path, as a wrong model makes it; on an exact model it never is)",
    )
    option(
        p,
        "--guide-foot-from",
        source=o,
        field="guide_foot_from",
        type=float,
        metavar="FRACTION",
        help="the fraction of each flight where the foot is checked and guidance may start (default %(default)g)",
    )
    add_plant_args(p)
    add_world_args(p, o)
    p.add_argument(
        "--replay",
        default=None,
        metavar="DIR",
        help="rerun the run saved in DIR (its run.json or run.npz) with every option it recorded; "
        "the robot, gait and run options above are then ignored",
    )
    p.add_argument("--out", default="results/run", help="folder for run.npz, run.json, figures (default %(default)s)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar (none is drawn where stderr is not a terminal)"
    )
    p.set_defaults(func=run)


def add_world_args(p, o: RunOptions) -> None:
    """The world's options: the ground (a profile, random, a file; known or blind), the pushes, the
    touchdown policy, and how the robot meets a ground it does not see (the swing, the energy
    regulation's bound, a long landing leg's rest length)."""
    option(
        p,
        "--swing",
        source=o,
        field="swing",
        choices=SWINGS,
        help="the landing leg's swing: fold (the plan's knee fold), clearance (shaped for blind steps up: "
        "the foot high until over its landing point, slow where a higher ground meets it) or auto (default: "
        "clearance on a rough world of the project's engine where the gait's stored shape is a default one, else fold)",
    )
    option(
        p,
        "--max-hysteresis",
        source=o,
        field="max_hysteresis",
        type=float,
        help="the largest SLIP hysteresis the energy regulation may use, in [0, 1) (default: 0.3 with the fold "
        "swing, 0.5 with the clearance swing)",
    )
    option(
        p,
        "--rest-decay-margin",
        source=o,
        field="rest_decay_margin",
        type=float,
        help="a leg that lands long keeps its SLIP loaded: its rest length shrinks at most at its speed / this "
        "(0: at the policy's fixed decay time; default: 0 with the fold swing, 1.5 with the clearance swing)",
    )
    terrain = p.add_mutually_exclusive_group()
    terrain.add_argument(
        "--ground",
        default=None,
        metavar="X1:H1,...",
        help="the ground's height becomes Hi [m] from x = Xi [m] on (piecewise flat; default: flat at 0 m)",
    )
    terrain.add_argument(
        "--ground-random",
        type=float,
        default=None,
        metavar="H",
        help="a new ground height, uniform in [-H, H] [m], every stride length (with --seed)",
    )
    terrain.add_argument(
        "--ground-file",
        default=None,
        metavar="PATH",
        help='a ground file: JSON {"edges": [x, ...], "heights": [h, ...]}',
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help=f"the random ground's seed, an integer >= 0 (with --ground-random; default {defaults.GROUND_SEED})",
    )
    p.add_argument(
        "--ground-known",
        action="store_true",
        help="the planner reads the ground and plans each landing on it (default: blind, as a robot without vision)",
    )
    p.add_argument(
        "--push",
        action="append",
        default=None,
        metavar="T:IMPULSE",
        help="a horizontal impulse [N s] (positive forward) on the hip at time T [s]; repeat for several",
    )
    option(
        p,
        "--touchdown-policy",
        source=o,
        field="touchdown_policy",
        choices=TOUCHDOWN_POLICIES,
        help="each flight's touchdown angle: fixed (the gait's), deadbeat (next apex the gait's, the SLIP's energy "
        "and H_G regulated in stance) or auto (deadbeat on rough ground or with pushes; default %(default)s)",
    )


def run(args) -> int:
    """Run the robot for many steps; write run.npz, run.json and the figures; exit 1 if it fell."""
    from ..errors import ParameterError
    from ..plant.replay import replay
    from ..running.inputs import build_robot as rebuild
    from ..running.result import load_inputs

    check_folder(args.out)  # before any work: a run that cannot be written is not run
    if args.replay is not None:
        inputs = load_inputs(args.replay)
        if inputs.get("kind") != "run":
            raise ParameterError(f"--replay {args.replay}: a {inputs.get('kind')}'s result, not a run's")
        result = replay(inputs, progress=not args.quiet)
        biped = rebuild(inputs["robot"])
    else:
        result, biped = new_run(args)
    out = Path(args.out)
    with staged(out, RUN_FILES) as tmp:  # the run's files replace the last run's, or none do
        figures = [] if args.no_figures else [out / f.name for f in write_figures(result, biped, tmp)]
        result.save(tmp / "run.npz", extra={"figures": [str(f) for f in figures]}, recorded_as=out / "run.npz")
    path = out / "run.npz"
    summary = {**result.summary(), "trajectory": str(path), "figures": [str(f) for f in figures]}
    late = unfelt_pushes(result)
    if late:
        summary["pushes_not_felt"] = late
        for push in late:
            sys.stderr.write(
                f"biped-slip: warning: the push at {push['time']:g} s ({push['impulse']:g} N s) came after the run "
                f"ended at {result.arrays['t'][-1]:.3f} s: it was not felt\n"
            )
    if args.json:
        print_json(summary)
    else:
        print(
            f"{biped.variant}: {result.steps_completed} of {result.steps_requested} steps ({result.end}); "
            f"H_G {summary['angular_momentum_about_com']:.3f} kg m^2/s, periodic residual "
            f"{summary['periodic_residual']:.1e}"
        )
        for st in result.completed_steps:
            clearance = "-" if st.min_swing_clearance is None else f"{100 * st.min_swing_clearance:.1f} cm"
            impulse = "-" if st.impulse is None else f"{st.impulse:.2g} N s"
            print(
                f"  step {st.index:2d}: sync {st.largest_sync_error:.1e}, landing foot {st.landing_foot_speed:.1e} m/s, "
                f"impulse {impulse}, clearance {clearance}, "
                f"apex {st.apex_height:.4f} m, speed {st.apex_speed:.3f} m/s, ground {st.ground_height:+.3f} m, "
                f"peak torque {max(st.peak_torque):.1f} N m"
                + (f", at a bound {1e3 * max(st.saturated_time):.1f} ms" if any(st.saturated_time) else "")
                + (
                    ", torso {:+.1f} to {:+.1f} deg".format(*(math.degrees(x) for x in st.torso_pitch_range))
                    if st.torso_pitch_range is not None
                    else ""
                )
            )
        print(f"  wrote {path} and {len(figures)} figures")
    return 0 if result.end == "completed" else 1


def new_run(args):
    """(the run the arguments ask for, its robot), every input checked before it runs."""
    from ..errors import ParameterError
    from ..running import run as run_steps

    if args.steps < 1:
        raise ParameterError(f"--steps {args.steps}: it must be >= 1")
    biped = build_robot(args)
    options = RunOptions(
        touchdown_policy=args.touchdown_policy,
        feedback_frequency=0.0 if args.no_feedback else args.feedback_frequency,
        swing_fold=args.swing_fold,
        swing=args.swing,
        max_hysteresis=args.max_hysteresis,
        rest_decay_margin=args.rest_decay_margin,
        guide_foot=args.guide_foot,
        guide_foot_from=args.guide_foot_from,
        allocation=args.allocation,
        friction=args.friction,
    )
    rate = control_rate(args)
    gait = find_gait(args)
    ground, pushes = world_args(args, gait)
    world = {"law": args.law, "ground": ground, "pushes": pushes, "progress": not args.quiet}
    if rate is None:
        result = run_steps(
            biped,
            gait,
            steps=args.steps,
            options=options,
            perturb_apex=args.perturb_apex,
            model_error=args.model_error,
            ground_known=args.ground_known,
            **world,
        )
        return result, biped
    from ..plant import run_sampled

    if args.perturb_apex or args.model_error:
        raise ParameterError("--perturb-apex and --model-error: not with a sampled controller (--control-rate)")
    if args.ground_known:
        raise ParameterError("--ground-known: not with a sampled controller (it is blind, as a robot is)")
    if (not ground.flat or pushes) and args.plant != "mujoco":
        raise ParameterError(
            "--ground, --ground-random, --ground-file and --push with a sampled controller need "
            "--plant mujoco (the project's engine runs them continuous, without --control-rate)"
        )
    result = run_sampled(biped, gait, steps=args.steps, options=options, control_rate=rate, plant=args.plant, **world)
    return result, biped


def world_args(args, gait):
    """(ground, pushes) from the command line: ``--ground``, ``--ground-random`` (a new height every
    stride length of ``gait`` from 1.5 strides on, so the edges fall under the flights, far enough
    for the run), ``--ground-file``; ``--push``."""
    from ..errors import ParameterError
    from ..terrain import FLAT, load_ground, parse_ground, parse_pushes, random_ground

    if args.seed is not None and args.ground_random is None:
        raise ParameterError(f"--seed {args.seed}: the seed of a random ground; give --ground-random H with it")
    if args.ground is not None:
        ground = parse_ground(args.ground)
    elif args.ground_random is not None:
        stride = gait.stride_length
        seed = defaults.GROUND_SEED if args.seed is None else args.seed
        # the heights change under the flights (from 1.5 strides on), not where the feet land
        ground = random_ground(args.ground_random, seed, stride, stride * (args.steps + 2), start=1.5 * stride)
    elif args.ground_file is not None:
        ground = load_ground(args.ground_file)
    else:
        ground = FLAT
    return ground, parse_pushes(args.push)


#: The files a run writes into its --out folder (a new run replaces them all).
RUN_FILES = ("run.npz", "run.json", "run_*.png")


def unfelt_pushes(result) -> list:
    """The pushes a run was given (run.json's ``pushes``) that came after it ended."""
    end = float(result.arrays["t"][-1]) if len(result.arrays.get("t", ())) else 0.0
    return [p for p in result.extra.get("pushes", []) if p["time"] > end]


def write_figures(result, biped, out: Path) -> list:
    """The run's four figures into ``out`` (none when no step completed)."""
    from .. import plots
    from ..errors import OutputError

    if not result.steps_completed:
        return []
    try:
        return [
            plots.save(plots.run_com(result), out / "run_com.png"),
            plots.save(plots.run_torques(result), out / "run_torques.png"),
            plots.save(
                plots.run_stride(result, biped, step=min(1, result.steps_completed - 1)), out / "run_stride.png"
            ),
            plots.save(plots.run_steps(result), out / "run_steps.png"),
        ]
    except OSError as exc:
        raise OutputError(f"cannot write figures into {out}: {exc.strerror or exc}") from None
