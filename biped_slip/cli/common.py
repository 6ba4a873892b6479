"""What the commands share: argument groups, argument types, JSON output, defaults from the library.

Every default an option shows comes from the library (:func:`option` reads it from a dataclass
instance or :mod:`biped_slip.defaults` and records where it came from), so the command line
retypes no number; ``tests/test_cli.py`` checks that every ``--help`` default is the library's.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from .. import defaults

EXIT_ERROR = 2
#: Exit code of ``simulate`` when the variant cannot be synchronized (series springs).
EXIT_NOT_SYNCHRONIZABLE = 3


#: A value that starts like a negative number ("-1", "-0.5", "-1.0:0.1", "-5,10"), which argparse
#: would otherwise take for an option.
_NEGATIVE = re.compile(r"^-(\d|\.\d)")


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit code 2, and whose options take values
    that start with a minus sign as they are (``--ground -1.0:0.1``, ``--speeds -5,10``: argparse
    alone needs ``--ground=-1.0:0.1``)."""

    def error(self, message):  # one line, not argparse's usage block
        sys.stderr.write(f"biped-slip: error: {message}\n")
        raise SystemExit(EXIT_ERROR)

    def parse_known_args(self, args=None, namespace=None):
        args = list(sys.argv[1:] if args is None else args)
        joined, i = [], 0
        while i < len(args):
            token = args[i]
            action = self._option_string_actions.get(token)
            takes_value = action is not None and action.nargs is None and not isinstance(action, _FLAG_ACTIONS)
            if takes_value and i + 1 < len(args) and _NEGATIVE.match(args[i + 1]):
                joined.append(f"{token}={args[i + 1]}")
                i += 2
                continue
            joined.append(token)
            i += 1
        return super().parse_known_args(joined, namespace)


#: Actions that take no value.
_FLAG_ACTIONS = (
    argparse._StoreTrueAction,
    argparse._StoreFalseAction,
    argparse._StoreConstAction,
    argparse._CountAction,
    argparse._HelpAction,
    argparse._VersionAction,
)


def option(p, *flags, source, field: str, **kwargs):
    """``p.add_argument(*flags, default=<the library's>)``: the default is ``getattr(source,
    field)`` (a dataclass instance, or the :mod:`~biped_slip.defaults` module), recorded on the
    action as ``library_source`` so a test can check it. ``help`` may use ``%(default)s``."""
    value = getattr(source, field)
    action = p.add_argument(*flags, default=value, **kwargs)
    owner = source.__name__ if hasattr(source, "__name__") else type(source).__name__
    action.library_source = (owner, field, value)
    return action


def float_list(text: str, n: int, what: str):
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{what} must be {n} finite comma-separated numbers, got {text!r}")
    return values


def value_range(text: str):
    return float_list(text, 2, "a range")


def numbers(text: str):
    """One number or several, comma-separated (finite)."""
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def print_json(obj) -> None:
    from ..json_tools import json_default

    print(json.dumps(obj, indent=2, default=json_default))


def writable(out) -> Path:
    """``out`` as a folder that exists (an OutputError naming it otherwise)."""
    from ..errors import OutputError

    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    return out


# ---------------------------------------------------------------------------- argument groups
def add_model_args(p, own_robot: bool = True) -> None:
    """--variant, --urdf/--srdf (a user's description), --rotor-inertia, --gear-ratio."""
    from ..robot.assets import VARIANTS

    p.add_argument(
        "--variant",
        default=None,
        help=f"one of {', '.join(VARIANTS)} (default {defaults.VARIANT}; not with --urdf, which names your own)",
    )
    if own_robot:
        p.add_argument(
            "--urdf", default=None, metavar="FILE", help="your own biped's URDF instead of a shipped variant"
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
        help=f"rotor inertia Ir [kg m^2] (default: the SRDF's, {defaults.ROTOR_INERTIA:g} in the shipped ones; 0 = no rotors)",
    )
    p.add_argument(
        "--gear-ratio",
        type=float,
        default=None,
        help=f"gear ratio Kg (default: the description's, {defaults.GEAR_RATIO:g} in the shipped ones)",
    )


def add_plant_args(p) -> None:
    """--control-rate, --plant: the controller sampled at a rate, on the project's engine or MuJoCo."""
    p.add_argument(
        "--control-rate",
        type=float,
        default=None,
        metavar="HZ",
        help="sample the controller at HZ from the measured state, its torques held between ticks "
        f"(default: continuous on the project's engine, {defaults.CONTROL_RATE:g} Hz on MuJoCo)",
    )
    option(
        p,
        "--plant",
        source=defaults,
        field="PLANT",
        choices=("pinocchio", "mujoco"),
        help="the physics the controller drives (default %(default)s; mujoco: MuJoCo's soft, frictional contact)",
    )


def control_rate(args):
    """[Hz] the control rate the plant arguments ask for (None: continuous), checked against
    (0, :data:`~biped_slip.defaults.MAX_CONTROL_RATE`]."""
    from ..errors import ParameterError

    rate = args.control_rate
    if rate is None:
        return defaults.CONTROL_RATE if args.plant == "mujoco" else None
    if not (math.isfinite(rate) and 0 < rate <= defaults.MAX_CONTROL_RATE):
        raise ParameterError(
            f"--control-rate {rate:g} Hz: a rate in (0, {defaults.MAX_CONTROL_RATE:g}] Hz "
            f"(ticks of at least {1e6 / defaults.MAX_CONTROL_RATE:g} us)"
        )
    return rate


def add_torso_args(p) -> None:
    """--torso-pitch, --torso-frequency, --torso-damping: the torso task of a robot with a torso."""
    from ..robot.records import TorsoTask

    d = TorsoTask()
    p.add_argument(
        "--torso-pitch",
        type=float,
        default=None,
        metavar="RAD",
        help=f"a robot with a torso: the torso pitch it holds [rad] from the vertical, > 0 back (default {d.pitch:g})",
    )
    p.add_argument(
        "--torso-frequency",
        type=float,
        default=None,
        metavar="RAD_S",
        help=f"the torso PD's natural frequency [rad/s] (default {d.frequency:g})",
    )
    p.add_argument(
        "--torso-damping",
        type=float,
        default=None,
        help=f"the torso PD's damping ratio (default {d.damping:g}: critical)",
    )


def torso_task(args):
    """The TorsoTask the torso arguments ask for (None where none is given)."""
    from ..robot.records import TorsoTask

    given = {k: getattr(args, f"torso_{k}", None) for k in ("pitch", "frequency", "damping")}
    given = {k: v for k, v in given.items() if v is not None}
    return TorsoTask(**given) if given else None


def add_series_stiffness_arg(p) -> None:
    """``--series-stiffness``: the series springs' stiffness (:func:`build_robot` applies it)."""
    p.add_argument(
        "--series-stiffness",
        type=numbers,
        default=None,
        metavar="K|K1,K2,K3",
        help="series spring stiffness [N m/rad]: one value for all, or one per spring",
    )


def build_robot(args, stiffness=None):
    """The robot the model arguments name (with the limit arguments' motor limits, and the series
    springs' ``--series-stiffness``, where the command has them)."""
    from ..errors import ParameterError
    from ..robot.model import build_biped
    from ..robot.variations import stiffness_overrides

    urdf = getattr(args, "urdf", None)
    if urdf is not None and args.variant is not None:
        raise ParameterError(
            f"--variant {args.variant} and --urdf {urdf} name two robots: give the one to build "
            "(--urdf: your own description, --variant: a shipped one)"
        )
    variant = args.variant or defaults.VARIANT

    def build(limits=None):
        return build_biped(
            variant,
            rotor_inertia=args.rotor_inertia,
            gear_ratio=args.gear_ratio,
            stiffness=stiffness,
            urdf_path=getattr(args, "urdf", None),
            srdf_path=getattr(args, "srdf", None),
            limits=limits,
            torso=torso_task(args),
        )

    biped = build()
    series_k = getattr(args, "series_stiffness", None)
    if series_k is not None:
        if not biped.is_series:
            raise ParameterError(f"--series-stiffness applies to springs in series; the {biped.variant} robot has none")
        stiffness = stiffness_overrides(biped, series_k)
        biped = build()
    limits = motor_limits(args, biped)
    return build(limits) if limits else biped


def add_law_arg(p, series: bool = False) -> None:
    """--law: paper (the default; its torques clipped to the motor limits) or qp (within the limits and
    the friction cone); ``series``: also the dynamic extension (one step of the series robot)."""
    choices = ("paper", "qp", "dynamic-extension") if series else ("paper", "qp")
    option(
        p,
        "--law",
        source=defaults,
        field="LAW",
        choices=choices,
        help="the stance law: paper (default; its torques clipped to the motor limits), qp (the law as a QP "
        "within the motor limits and the friction cone)"
        + (", or the dynamic extension for series springs" if series else ""),
    )


def add_stance_args(p, feedback: bool = True) -> None:
    """--allocation, --friction (and --feedback-frequency for simulate: None, the law's default)."""
    from ..control.allocation import ALLOCATIONS

    option(
        p,
        "--allocation",
        source=defaults,
        field="ALLOCATION",
        choices=ALLOCATIONS,
        help="what the law does with the null space of B': min-norm (the paper's, default) or minimax "
        "(the smallest largest motor torque, weighted by the motor limits)",
    )
    option(
        p,
        "--friction",
        source=defaults,
        field="FRICTION",
        type=_positive_float("--friction"),
        metavar="MU",
        help="the ground's friction coefficient: the qp law keeps abs(F_t) <= MU F_n (default %(default)g: no limit)",
    )
    if feedback:
        p.add_argument(
            "--feedback-frequency",
            type=float,
            default=None,
            metavar="W",
            help=f"stance PD toward the SLIP beside the robot [rad/s] (default: 0, the paper's law alone; "
            f"{defaults.FEEDBACK_FREQUENCY:g} for qp where a limit or --friction can bind)",
        )


def _positive_float(flag: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{flag} {text}: it must be > 0")
        return value

    return parse


#: The limit arguments: flag, ActuatorLimits field, unit.
LIMIT_FLAGS = (
    ("--torque-limit", "peak_torque", "N m"),
    ("--speed-limit", "max_speed", "rad/s"),
    ("--power-limit", "peak_power", "W"),
    ("--stall-torque", "stall_torque", "N m"),
    ("--no-load-speed", "no_load_speed", "rad/s"),
)


def add_limit_args(
    p, title: str = "motor limits (rotor side; one value for every motor, or one per motor)", default_text: str = "none"
) -> None:
    """The motors' limits, rotor side, over the description's (one value for every motor, or one
    per motor in the motors' order)."""
    g = p.add_argument_group(title)
    helps = {
        "peak_torque": "torque bound: abs(u) <= X [N m]",
        "max_speed": "rotor speed bound [rad/s] (reported as over_speed_time; no torque enforces it)",
        "peak_power": "power bound: abs(u omega) <= X [W]",
        "stall_torque": "the torque-speed line's stall torque [N m] (with --no-load-speed)",
        "no_load_speed": "the torque-speed line's no-load speed [rad/s]",
    }
    for flag, field, _ in LIMIT_FLAGS:
        g.add_argument(
            flag,
            type=numbers,
            default=None,
            metavar="X|X1,X2,X3",
            dest=field,
            help=helps[field] + f" (default: {default_text})",
        )


def motor_limits(args, biped) -> dict:
    """{motor name: ActuatorLimits}: the description's limits with the limit arguments given
    replacing their fields ({} when none is given)."""
    from dataclasses import replace

    from ..errors import ParameterError

    given = {field: getattr(args, field, None) for _, field, _ in LIMIT_FLAGS}
    given = {k: v for k, v in given.items() if v is not None}
    if not given:
        return {}
    names = biped.motor_names
    per_motor: dict[str, list] = {}
    for flag, field, unit in LIMIT_FLAGS:
        if field not in given:
            continue
        values = given[field]
        if len(values) == 1:
            values = values * len(names)
        if len(values) != len(names):
            raise ParameterError(
                f"{flag}: {len(values)} values for {len(names)} motors ({', '.join(names)}): give one for all, or one each"
            )
        for v in values:
            if not v > 0:
                raise ParameterError(f"{flag} {v:g} {unit}: a limit must be > 0")
        per_motor[field] = values
    return {
        m.name: replace(m.limits, **{field: vals[i] for field, vals in per_motor.items()})
        for i, m in enumerate(biped.motors)
    }


def add_gait_args(p) -> None:
    """--speed, --touchdown-angle, --stiffness (the SLIP's leg)."""
    option(p, "--speed", source=defaults, field="SPEED", type=float, help="forward speed [m/s] (default %(default)g)")
    option(
        p,
        "--touchdown-angle",
        source=defaults,
        field="TOUCHDOWN_ANGLE",
        type=float,
        help="touchdown angle [rad] (default %(default)g)",
    )
    option(
        p,
        "--stiffness",
        source=defaults,
        field="SLIP_STIFFNESS",
        type=float,
        help="SLIP leg stiffness [N/m] (default %(default)g)",
    )


def find_gait(args):
    """The SLIP gait the gait arguments name."""
    from ..template.gait import find_periodic_gait
    from ..template.slip import SlipParams

    return find_periodic_gait(
        args.speed, touchdown_angle=args.touchdown_angle, params=SlipParams(stiffness=args.stiffness)
    )


def add_integration_args(p, source) -> None:
    """--rtol, --atol, --max-step, with the defaults of ``source`` (a SimulationOptions)."""
    option(p, "--rtol", source=source, field="rtol", type=float, help="relative tolerance (default %(default)g)")
    option(p, "--atol", source=source, field="atol", type=float, help="absolute tolerance (default %(default)g)")
    option(p, "--max-step", source=source, field="max_step", type=float, help="[s] largest step (default %(default)g)")
