"""A run of the sampled controller on a plant (:func:`run_sampled`), into a
:class:`~biped_slip.running.result.Result` of the usual format."""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from .. import defaults
from ..errors import ParameterError
from ..progress import progress_bar
from ..robot.model import Biped
from ..running.controller import Controller
from ..running.gait import find_robot_gait
from ..running.inputs import gait_inputs, robot_inputs
from ..running.options import RunOptions
from ..running.plan import RunPlan, resolve_plan, terrain_policy
from ..running.result import Result
from ..template.gait import find_periodic_gait
from ..terrain.ground import FLAT
from ..terrain.pushes import check_pushes
from .mujoco_world import MujocoOptions, MujocoPlant
from .own import OwnPlant
from .records import run_arrays, step_summary
from .sampled import LANDING_SPEED, PLANTS, SampledRun


def sampled_controller(biped: Biped, gait, robot_gait, plan: RunPlan, shape, law: str) -> Controller:
    """The running controller of a sampled run under ``plan`` (resolved for the sampled engine,
    :func:`~biped_slip.running.plan.resolve_plan`), flying the stored swing ``shape`` where the plan
    has one."""
    controller = Controller(
        biped,
        gait.params,
        gait.touchdown_angle,
        plan,
        law=law,
        target_posture=robot_gait.posture,
        policy=terrain_policy(plan, gait, robot_gait.angular_momentum),
    )
    controller.memory.swing = shape
    return controller


def run_sampled(
    biped: Biped,
    gait=None,
    steps: int = 20,
    options=None,
    control_rate: float = 1000.0,
    plant: str = "pinocchio",
    mujoco=None,
    robot_gait=None,
    law: str = "paper",
    hold: str = "midpoint",
    landing_speed: float = LANDING_SPEED,
    ground=None,
    pushes=(),
    progress: bool = False,
):
    """Run ``biped`` for ``steps`` steps with the running controller sampled at ``control_rate``
    [Hz], on ``plant`` ("pinocchio": the project's engine with the torques held between ticks;
    "mujoco": MuJoCo with :class:`~biped_slip.plant.mujoco_world.MujocoOptions` ``mujoco``), from
    the robot's periodic gait (default: :func:`~biped_slip.running.find_robot_gait`). Returns a
    :class:`~biped_slip.running.result.Result` of kind "run".

    ``ground`` (a :class:`~biped_slip.terrain.ground.Ground`, boxes in MuJoCo) and ``pushes``
    (:class:`~biped_slip.terrain.pushes.Push`, a force on the hip over one MuJoCo step) need the
    MuJoCo plant; the controller is blind to the ground (it plans each landing on the ground it
    stands on) and measures the pushes' effect (a pushed stance starts anew, a pushed flight is
    planned anew)."""
    if plant not in PLANTS:
        raise ParameterError(f"plant {plant!r}: one of {', '.join(PLANTS)}")
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise ParameterError(f"steps = {steps!r}: an integer >= 1")
    if biped.is_series:
        raise ParameterError("a sampled run needs a robot whose motors act on the links (parallel or nospring)")
    ground = FLAT if ground is None else ground
    ground.check_start()
    pushes = check_pushes(pushes, biped.total_mass)
    if not (math.isfinite(control_rate) and 0 < control_rate <= defaults.MAX_CONTROL_RATE):
        raise ParameterError(f"control rate {control_rate!r} Hz: a rate in (0, {defaults.MAX_CONTROL_RATE:g}] Hz")
    if plant != "mujoco" and (not ground.flat or pushes):
        raise ParameterError("a ground or pushes in a sampled run need the MuJoCo plant (--plant mujoco)")
    options = options or RunOptions()
    mujoco = mujoco or MujocoOptions()
    if plant == "mujoco" and 1.0 / control_rate < mujoco.timestep:
        raise ParameterError(
            f"control rate {control_rate:g} Hz: faster than MuJoCo's step ({mujoco.timestep * 1e3:g} ms); "
            f"at most {1.0 / mujoco.timestep:g} Hz"
        )
    gait = gait or (robot_gait.gait if robot_gait is not None else find_periodic_gait())
    robot_gait = robot_gait or find_robot_gait(biped, gait, options)
    plan, shape = resolve_plan(options, biped, gait, engine=plant, rough=not ground.flat or bool(pushes))
    controller = sampled_controller(biped, gait, robot_gait, plan, shape, law)
    q, qd = robot_gait.posture, robot_gait.rates
    if plant == "pinocchio":
        world = OwnPlant(biped, q, qd, options=plan.simulation, impact_speed_tolerance=plan.impact_speed_tolerance)
    else:
        world = MujocoPlant(biped, q, qd, options=mujoco, ground=ground, pushes=pushes)
    sampled = SampledRun(biped, controller, world, control_rate, hold, landing_speed, ground)
    with progress_bar(int(steps), "run", progress) as bar:
        end = sampled.run(int(steps), on_step=bar.update)
    summaries = [step_summary(sampled, st, st.end == "touchdown") for st in sampled.steps]
    inputs = {
        "kind": "run",
        "robot": robot_inputs(biped),
        "gait": gait_inputs(gait),
        "steps": int(steps),
        "perturb_apex": 0.0,
        "model_error": 0.0,
        "law": law,
        "options": options.to_dict(),
        "plan": plan.to_dict(),
        "control_rate": float(control_rate),
        "plant": plant,
        "hold": hold,
        "landing_speed": float(landing_speed),
        "mujoco": asdict(mujoco) if plant == "mujoco" else None,
        "ground": ground.to_dict(),
        "pushes": [p.to_dict() for p in pushes],
    }
    extra = {k: inputs[k] for k in ("perturb_apex", "model_error", "control_rate", "plant", "ground", "pushes")}
    arrays = run_arrays(sampled)
    return Result(
        "run", biped.summary(), inputs, gait.to_dict(), summaries, int(steps), end, arrays, robot_gait.to_dict(), extra
    )
