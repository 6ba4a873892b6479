"""Running: the multibody robot on the SLIP for many steps, and a saved run rerun from its file.

Each step (:func:`~biped_slip.running.step.run_step`) is a stance synchronized with a SLIP started from
the robot's own CoM state (the paper's law with a PD toward that SLIP), a planned flight whose
landing foot arrives where and when the SLIP's does, at rest, and the leg swap. The planner
retargets every step, whatever the SLIP does.
"""

from __future__ import annotations

import math

import numpy as np

from .. import defaults
from ..defaults import STEPS
from ..errors import ParameterError
from ..gait import PeriodicGait, find_periodic_gait
from ..initial_state import touchdown_velocity
from ..model import Biped
from ..model_variations import with_hip_mass_error
from ..slip import polar_to_cartesian
from ..terrain.ground import FLAT, Ground
from ..terrain.policy import TerrainPolicy
from ..terrain.pushes import Push
from .controller import Controller
from .gait import RobotGait, find_robot_gait
from .inputs import build_gait, build_robot, gait_inputs, robot_inputs
from .options import RunOptions
from .planning import controller_touchdown_posture, perturbed_touchdown
from .result import SLIP_TRACK, TRAJECTORY, Result
from .state import StepState
from .step import run_step
from .swing import stored_swing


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

    Notes
    -----
    On a ground that is not flat, or with pushes, ``options``' "auto" touchdown policy and late
    landing are the deadbeat policy and the reaching leg (:meth:`RunOptions.for_world`).
    The run stops at the first step that does not end in a touchdown; ``end`` names the event
    ("completed" when all steps were run).
    """
    _check_run(biped, steps, perturb_apex, options, law, ground)
    gait = gait or (robot_gait.gait if robot_gait is not None else find_periodic_gait())
    robot_gait = robot_gait or find_robot_gait(biped, gait, options)
    exact = model_error == 0
    model = biped if exact else with_hip_mass_error(biped, model_error)
    q = robot_gait.posture
    if perturb_apex:
        v = polar_to_cartesian(*perturbed_touchdown(gait, perturb_apex))[2:]
        qd = touchdown_velocity(biped, q, v, angular_momentum=robot_gait.angular_momentum)
    else:
        qd = robot_gait.rates
    target = robot_gait.posture if exact else controller_touchdown_posture(model, gait, options.posture)
    pushes = check_pushes(pushes)
    rough = not ground.flat or bool(pushes)
    shape = stored_swing(model, gait, options, rough)
    options = options.for_world(rough=rough, clearance_stored=shape is not None)
    controller = Controller(
        model,
        gait.params,
        gait.touchdown_angle,
        options,
        model_error=float(model_error),
        law=law,
        target_posture=target,
        policy=terrain_policy(gait, options, rough, robot_gait.angular_momentum),
        late_landing=options.late_landing,
        known_ground=ground if ground_known else None,
    )
    if options.swing == "clearance" and shape is not None:
        controller.memory["swing"] = shape
    state, summaries, samples, tracks, end = StepState(q, qd), [], [], [], "completed"
    for _ in range(steps):
        s = run_step(biped, controller, state, ground=ground, pushes=pushes)
        summaries.append(s.summary)
        samples.append(s.samples)
        tracks.append(s.slip_track)
        if s.next_state is None:
            end = s.summary.end
            break
        state = s.next_state
        # the pushes felt: those before the next step, and the one that ended a stance's record there
        pushes = tuple(p for p in pushes if p.time > state.time or (p.time == state.time and s.summary.end != "push"))
    arrays = {k: np.concatenate([p[k] for p in samples]) for k in TRAJECTORY}
    arrays.update({k: np.concatenate([p[k] for p in tracks if p]) for k in SLIP_TRACK})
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
        **world,
    }
    extra = _run_extra(world, perturb_apex, model_error, options, controller)
    return Result(
        "run", biped.summary(), inputs, gait.to_dict(), summaries, int(steps), end, arrays, robot_gait.to_dict(), extra
    )


def _run_extra(world: dict, perturb_apex, model_error, options: RunOptions, controller: Controller) -> dict:
    """The run-level fields of a run's JSON beyond the inputs: the world, the perturbations, the
    allocation and friction, and the clearance swing its flights took (``swing_shaped``)."""
    extra = {
        **world,
        "perturb_apex": float(perturb_apex),
        "model_error": float(model_error),
        "allocation": options.allocation,
        "friction": options.friction if math.isfinite(options.friction) else None,
    }
    if "swing" in controller.memory:
        extra["swing"] = controller.memory["swing"].to_dict()
    return extra


def _check_run(biped: Biped, steps, perturb_apex, options: RunOptions, law, ground) -> None:
    """A clear error for a run that cannot be: its steps, perturbation, robot, law or ground."""
    if law not in ("paper", "qp"):
        raise ParameterError(f"law = {law!r}: a run's stance law is paper or qp")
    if not isinstance(ground, Ground):
        raise ParameterError(f"ground = {ground!r}: a biped_slip.terrain.Ground")
    if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool) and steps >= 1):
        raise ParameterError(f"steps = {steps!r}: it must be an integer >= 1")
    if not math.isfinite(perturb_apex):
        raise ParameterError(f"perturb_apex = {perturb_apex!r} m: it must be finite")
    if biped.is_series:
        raise ParameterError(
            "running needs a robot whose motors act on the links (parallel or nospring); "
            "the series robot cannot be synchronized by the paper's law"
        )
    biped.motor_index(options.orientation_motor)  # an unknown motor is a clear error here


def terrain_policy(
    gait: PeriodicGait, options: RunOptions, rough: bool, angular_momentum: float | None = None
) -> TerrainPolicy | None:
    """The controller's terrain policy for ``options`` (resolved by :meth:`RunOptions.for_world`):
    None for the fixed angle on a world that is not ``rough`` (today's run, exactly); else the
    deadbeat policy (H_G back to ``angular_momentum`` [kg m^2/s], the robot gait's), or the fixed
    angle with the rest-length rule alone."""
    deadbeat = options.touchdown_policy == "deadbeat"
    if not (deadbeat or rough):
        return None
    return TerrainPolicy.for_gait(
        gait,
        energy_gain=options.energy_gain if deadbeat else 0.0,
        max_hysteresis=options.max_hysteresis,
        deadbeat=deadbeat,
        angular_momentum=angular_momentum if deadbeat else None,
        max_hip_torque=options.max_hip_torque,
        rest_decay_margin=options.rest_decay_margin,
    )


def check_pushes(pushes) -> tuple:
    """``pushes`` as a tuple of :class:`~biped_slip.terrain.pushes.Push`, sorted by time."""
    pushes = tuple(pushes or ())
    if not all(isinstance(p, Push) for p in pushes):
        raise ParameterError(f"pushes = {pushes!r}: biped_slip.terrain.Push records")
    return tuple(sorted(pushes, key=lambda p: p.time))


def replay(inputs: dict) -> Result:
    """Rerun the run whose ``inputs`` a saved result holds (``Result.inputs``, ``run.json``'s
    "inputs"): the same robot, gait, steps, perturbations and options."""
    if not isinstance(inputs, dict) or inputs.get("kind") != "run":
        raise ParameterError('replay needs a run\'s inputs (run.json\'s "inputs", kind "run")')
    try:
        robot, gait = build_robot(inputs["robot"]), build_gait(inputs["gait"])
        common = dict(
            steps=int(inputs["steps"]),
            options=RunOptions.from_dict(inputs["options"]),
            law=inputs.get("law", defaults.LAW),
        )
        if inputs.get("control_rate") is not None:  # a sampled run (biped_slip.plant)
            from ..plant import MujocoOptions, run_sampled

            return run_sampled(
                robot,
                gait,
                control_rate=float(inputs["control_rate"]),
                plant=inputs["plant"],
                mujoco=MujocoOptions(**inputs["mujoco"]) if inputs.get("mujoco") else None,
                hold=inputs.get("hold", "midpoint"),
                landing_speed=float(inputs.get("landing_speed", 0.0)),
                ground=Ground.from_dict(inputs.get("ground")),
                pushes=tuple(Push(**p) for p in inputs.get("pushes", ())),
                **common,
            )
        return run(
            robot,
            gait,
            perturb_apex=float(inputs["perturb_apex"]),
            model_error=float(inputs["model_error"]),
            ground=Ground.from_dict(inputs.get("ground")),
            pushes=tuple(Push(**p) for p in inputs.get("pushes", ())),
            ground_known=bool(inputs.get("ground_known", False)),
            **common,
        )
    except KeyError as exc:
        raise ParameterError(f"the run's inputs miss {exc}; they cannot be rerun") from None
