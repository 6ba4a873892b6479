"""``biped-slip show``: a step or a saved run in meshcat (live or a self-contained HTML file), or a GIF."""

from __future__ import annotations

from .. import defaults
from .common import add_gait_args, add_model_args, build_robot, find_gait, option


def add_parser(sub) -> None:
    p = sub.add_parser("show", help="play a step or a run in meshcat (live viewer or offline HTML), or as a GIF")
    add_model_args(p)
    add_gait_args(p)
    p.add_argument(
        "--run",
        default=None,
        metavar="DIR",
        help="play a saved result (a run's 'biped-slip run --out DIR', or a step's folder) instead of a new step",
    )
    p.add_argument("--html", default=None, help="write a self-contained HTML animation here instead of serving")
    p.add_argument(
        "--gif", default=None, help="write an animated GIF here (stick figure beside the SLIP; default half speed)"
    )
    p.add_argument(
        "--speed-factor",
        type=float,
        default=None,
        help=f"playback speed: 1 = real time (default {defaults.MESHCAT_SPEED_FACTOR:g} for meshcat, "
        f"{defaults.GIF_SPEED_FACTOR:g} for a GIF)",
    )
    option(
        p,
        "--fps",
        source=defaults,
        field="MESHCAT_FPS",
        type=float,
        help=f"frames per second of playback (default %(default)g; a GIF at most {defaults.GIF_FPS:g})",
    )
    p.add_argument("--port", type=int, default=None, help="zmq port of the live meshcat server (default: free)")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar (none is drawn where stderr is not a terminal)"
    )
    p.add_argument(
        "--duration", type=float, default=None, help="live viewer: seconds to keep serving (default: until Ctrl-C)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    """Simulate the step (or load a result), then write HTML or a GIF, or serve it live."""
    import time

    from ..errors import ParameterError
    from ..viz.meshcat import export_html, start_viewer, stop_viewer

    if not (0 < args.fps <= defaults.MAX_FPS):
        raise ParameterError(f"--fps {args.fps:g}: frames per second in (0, {defaults.MAX_FPS:g}]")
    if args.speed_factor is not None and not (0 < args.speed_factor <= 100):
        raise ParameterError(f"--speed-factor {args.speed_factor:g}: a playback speed in (0, 100] (1: real time)")
    result, biped = _result(args)
    if args.gif:
        from ..viz.gif import save_gif
        from ..viz.playback import Playback

        speed = defaults.GIF_SPEED_FACTOR if args.speed_factor is None else args.speed_factor
        fps = min(args.fps, defaults.GIF_FPS)
        info = save_gif(Playback(result), biped, args.gif, speed, fps, progress=not args.quiet)
        print(
            f"wrote {args.gif}: {info['frames']} frames at {info['fps']:g} fps ({info['duration']:.1f} s), "
            f"{info['bytes'] / 1e6:.2f} MB"
        )
        if not args.html:
            return 0
    speed = defaults.MESHCAT_SPEED_FACTOR if args.speed_factor is None else args.speed_factor
    if args.html:
        path = export_html(result, biped, args.html, speed, args.fps)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB); open it in any browser, no server needed")
        return 0
    vis, url = start_viewer(result, biped, speed, args.fps, args.port)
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


def _result(args):
    """(the result to play, the robot it ran): a saved one with the robot it recorded, or a new step."""
    from ..running import load_result, simulate_step
    from ..running.inputs import build_robot as rebuild

    if args.run is not None:
        result = load_result(args.run)
        return result, rebuild(result.inputs["robot"])
    biped = build_robot(args)
    return simulate_step(biped, find_gait(args)), biped
