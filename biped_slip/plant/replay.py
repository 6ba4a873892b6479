"""A saved run rerun from its file alone: the continuous run (:func:`~biped_slip.running.runs.run`)
or the sampled one on its plant (:func:`~biped_slip.plant.runs.run_sampled`), with the same robot,
gait, steps, perturbations, world and options."""

from __future__ import annotations

from .. import defaults
from ..errors import ParameterError
from ..running.inputs import build_gait, build_robot
from ..running.options import RunOptions
from ..running.result import Result
from ..running.runs import run
from ..terrain.ground import Ground
from ..terrain.pushes import Push
from .mujoco_world import MujocoOptions
from .runs import run_sampled


def replay(inputs: dict, progress: bool = False) -> Result:
    """Rerun the run whose ``inputs`` a saved result holds (``Result.inputs``, ``run.json``'s
    "inputs"): the same robot, gait, steps, perturbations, world and options (``progress``: a bar
    on stderr)."""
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
                progress=progress,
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
            progress=progress,
            **common,
        )
    except KeyError as exc:
        raise ParameterError(f"the run's inputs miss {exc}; they cannot be rerun") from None
    except TypeError as exc:
        raise ParameterError(f"the run's inputs cannot be rerun: {exc}") from None
