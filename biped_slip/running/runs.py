"""Running: the multibody robot on the SLIP for many steps, and a saved run rerun from its file.

Each step (:func:`~biped_slip.running.step.run_step`) is a stance synchronized with a SLIP started from
the robot's own CoM state (the paper's law with a PD toward that SLIP), a planned flight whose
landing foot arrives where and when the SLIP's does, at rest, and the leg swap. The planner
retargets every step, whatever the SLIP does.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .. import defaults
from ..defaults import STEPS
from ..errors import ParameterError
from ..progress import progress_bar
from ..robot.initial_state import touchdown_velocity
from ..robot.model import Biped
from ..robot.variations import with_hip_mass_error
from ..template.coordinates import polar_to_cartesian
from ..template.gait import PeriodicGait, find_periodic_gait
from ..terrain.ground import FLAT, Ground
from ..terrain.pushes import check_pushes
from .controller import Controller
from .gait import RobotGait, find_robot_gait
from .inputs import gait_inputs, robot_inputs
from .options import RunOptions
from .plan import RunPlan, resolve_plan, terrain_policy
from .planning import controller_touchdown_posture, perturbed_touchdown
from .result import SLIP_TRACK, TRAJECTORY, Result
from .series.parts import SeriesParts, check_series_running
from .state import StepState
from .step import run_step


def run(
    biped: Biped,
    gait: PeriodicGait | None = None,
    steps: int = STEPS,
    options: RunOptions = RunOptions(),
    perturb_apex: float = defaults.PERTURB_APEX,
    model_error: float = defaults.MODEL_ERROR,
    robot_gait: RobotGait | None = None,
    law: str = defaults.LAW,
    ground: Ground = FLAT,
    pushes=(),
    ground_known: bool = False,
    progress: bool = False,
) -> Result:
    """Run ``biped`` for ``steps`` steps on the SLIP gait ``gait`` (default 10 m/s, 0.33 rad).

    Parameters
    ----------
    perturb_apex : [m] the first apex this much higher at the same energy (the SLIP's fixed-energy
        apex map brings it back; the planner retargets each touchdown).
    model_error : the controller's model has a hip mass off by this fraction from the simulated robot.
    robot_gait : the periodic robot gait to start from (default: :func:`find_robot_gait`).
    law : the stance law, "paper" (its torques clipped to the motors' bounds) or "qp" (within the
        bounds and ``options.friction``'s cone). The motors' limits are ``biped``'s
        (``build_biped(limits=...)``); a planned flight keeps within them where its plan can.
    ground : the world's ground (:class:`~biped_slip.terrain.ground.Ground`, default flat). The
        controller is blind to it: it plans each landing on the ground it stands on, and a contact
        that comes early or late is an impact (:func:`~biped_slip.sim.touchdown.touch_down`).
    pushes : :class:`~biped_slip.terrain.pushes.Push` impulses on the hip.
    ground_known : the planner reads ``ground`` (sighted): it plans each landing on the ground
        under the predicted landing point, so a change of height is no impact.
    progress : show a progress bar on stderr (:func:`~biped_slip.progress.progress_bar`).

    Notes
    -----
    ``options`` are resolved once into the run's plan (:func:`~biped_slip.running.plan.resolve_plan`:
    on a ground that is not flat, or with pushes, "auto" is the deadbeat policy and the reaching
    leg); the result's inputs keep both (``options``, ``plan``).
    The run stops at the first step that does not end in a touchdown; ``end`` names the event
    ("completed" when all steps were run).
    """
    _check_run(biped, steps, perturb_apex, options, law, ground, model_error)
    gait = gait or (robot_gait.gait if robot_gait is not None else find_periodic_gait())
    robot_gait = robot_gait or find_robot_gait(biped, gait, options)
    pushes = check_pushes(pushes, biped.total_mass)
    rough = not ground.flat or bool(pushes)
    controller, plan = _controller(biped, gait, robot_gait, options, model_error, law, rough, ground_known, ground)
    q = robot_gait.posture
    if perturb_apex:
        v = polar_to_cartesian(*perturbed_touchdown(gait, perturb_apex))[2:]
        qd = touchdown_velocity(biped, q, v, angular_momentum=robot_gait.angular_momentum)
    else:
        qd = robot_gait.rates
    summaries, arrays, end = run_steps(biped, controller, StepState(q, qd), steps, ground, pushes, progress)
    world = {"ground": ground.to_dict(), "pushes": [p.to_dict() for p in pushes], "ground_known": bool(ground_known)}
    inputs = {
        "kind": "run",
        "robot": robot_inputs(biped),
        "gait": gait_inputs(gait),
        "steps": int(steps),
        "perturb_apex": float(perturb_apex),
        "model_error": float(model_error),
        "law": law,
        "options": options.to_dict(),
        "plan": plan.to_dict(),
        **world,
    }
    extra = _run_extra(world, perturb_apex, model_error, plan, controller)
    return Result(
        "run", biped.summary(), inputs, gait.to_dict(), summaries, int(steps), end, arrays, robot_gait.to_dict(), extra
    )


def _controller(biped, gait, robot_gait, options, model_error, law, rough, ground_known, ground):
    """(the run's controller, its plan): on the robot itself, or on one whose hip mass is off by
    ``model_error``, with the options resolved for the world once."""
    exact = model_error == 0
    series = SeriesParts.of(biped) if biped.is_series else None
    model = biped if exact else with_hip_mass_error(biped, model_error)
    if series is not None:  # the flights are planned on the link side
        model, law = series.links, "dynamic-extension"
    plan, shape = resolve_plan(options, model, gait, engine="continuous", rough=rough, series=series is not None)
    target = robot_gait.posture if exact else controller_touchdown_posture(model, gait, plan.posture)
    if series is not None:
        target = series.link_state(robot_gait.posture, robot_gait.rates)[0]
    slip = gait.params
    if series is not None:
        slip = replace(slip, hysteresis_speed=options.series_hysteresis_speed)
    controller = Controller(
        model,
        slip,
        gait.touchdown_angle,
        plan,
        model_error=float(model_error),
        law=law,
        target_posture=target,
        policy=terrain_policy(plan, gait, robot_gait.angular_momentum),
        known_ground=ground if ground_known else None,
        series=series,
    )
    controller.memory.swing = shape
    return controller, plan


def run_steps(
    biped: Biped, controller: Controller, state: StepState, steps: int, ground=FLAT, pushes=(), progress=False
):
    """(the steps' summaries, the trajectory's arrays, how the run ended) of up to ``steps`` steps of
    ``biped`` under ``controller`` from ``state``, over ``ground`` with the ``pushes`` (run times)."""
    summaries, samples, tracks, end = [], [], [], "completed"
    remaining = tuple(pushes)
    with progress_bar(steps, "run", progress) as bar:
        for _ in range(steps):
            s = run_step(biped, controller, state, ground=ground, pushes=remaining)
            summaries.append(s.summary)
            samples.append(s.samples)
            tracks.append(s.slip_track)
            bar.update()
            if s.next_state is None:
                end = s.summary.end
                break
            state = s.next_state
            # the pushes still to come: those after the next step's start, and the one that ended a
            # stance's record there (felt by the next step, which starts from the pushed state)
            remaining = tuple(
                p for p in remaining if p.time > state.time or (p.time == state.time and s.summary.end != "push")
            )
    arrays = {k: np.concatenate([p[k] for p in samples]) for k in TRAJECTORY}
    arrays.update({k: np.concatenate([p[k] for p in tracks if p]) for k in SLIP_TRACK})
    return summaries, arrays, end


def _run_extra(world: dict, perturb_apex, model_error, plan: RunPlan, controller: Controller) -> dict:
    """The run-level fields of a run's JSON beyond the inputs: the world, the perturbations, the
    allocation and friction, and the clearance swing its flights took (``swing``)."""
    extra = {
        **world,
        "perturb_apex": float(perturb_apex),
        "model_error": float(model_error),
        "allocation": plan.allocation,
        "friction": plan.friction if math.isfinite(plan.friction) else None,
    }
    if controller.memory.swing is not None:
        extra["swing"] = controller.memory.swing.to_dict()
    return extra


def _check_run(biped: Biped, steps, perturb_apex, options: RunOptions, law, ground, model_error=0.0) -> None:
    """A clear error for a run that cannot be: its steps, perturbation, robot, law or ground."""
    if law not in ("paper", "qp"):
        raise ParameterError(f"law = {law!r}: a run's stance law is paper or qp")
    if not isinstance(ground, Ground):
        raise ParameterError(f"ground = {ground!r}: a biped_slip.terrain.Ground")
    ground.check_start()
    if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool) and steps >= 1):
        raise ParameterError(f"steps = {steps!r}: it must be an integer >= 1")
    if not math.isfinite(perturb_apex):
        raise ParameterError(f"perturb_apex = {perturb_apex!r} m: it must be finite")
    if biped.is_series:
        check_series_running(biped)
        if model_error:
            raise ParameterError(f"model_error = {model_error!r}: a series robot runs with the exact model (0)")
        if law != "paper":
            raise ParameterError(
                f"law = {law!r}: a series robot's stances are the dynamic extension of the paper's law (law paper)"
            )
        if options.guide_foot not in ("auto", "never"):
            raise ParameterError(
                f"guide_foot = {options.guide_foot!r}: a series robot's landing foot is not guided (auto or never)"
            )
        if options.late_landing not in ("auto", "hold"):
            raise ParameterError(
                f"late_landing = {options.late_landing!r}: a series robot's late landing holds its motors (auto or "
                "hold); the reaching or lowered leg realized through the springs took 1e4 to 1e17 N m"
            )
        SeriesParts.of(biped).links.motor_index(options.orientation_motor)
        return
    if options.late_landing == "hold":
        raise ParameterError(
            "late_landing = 'hold' is a series robot's (its motors hold, the links hang on the springs)"
        )
    biped.motor_index(options.orientation_motor)  # an unknown motor is a clear error here
