"""Steps and runs of the robot beside the SLIP, split by concern.

* :mod:`~biped_slip.running.options` - :class:`RunOptions`, every option of a run (saved whole)
* :mod:`~biped_slip.running.state` - :class:`StepState`, the touchdown a step starts from
* :mod:`~biped_slip.running.controller` - :class:`Controller`: the controller's model, laws and flight
* :mod:`~biped_slip.running.stance`, :mod:`~biped_slip.running.planning`, :mod:`~biped_slip.running.flight` -
  a step's phases; :mod:`~biped_slip.running.step` - :func:`run_step`, the one step engine
* :mod:`~biped_slip.running.summary` - :class:`StepSummary`, the typed summary of a step
* :mod:`~biped_slip.running.result` - :class:`Result`, one result type for a step and a run, and
  :func:`load_result`
* :mod:`~biped_slip.running.single` - :func:`simulate_step`, one step from a gait (the paper's study)
* :mod:`~biped_slip.running.gait` - :func:`find_robot_gait`, the robot's periodic running gait
* :mod:`~biped_slip.running.runs` - :func:`run` many steps (a saved run is rerun by :func:`biped_slip.plant.replay.replay`)

The names below are imported when first used (``import biped_slip.running`` is light).
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Controller": ".controller",
    "RobotGait": ".gait",
    "find_robot_gait": ".gait",
    "step_map": ".gait",
    "step_map_eigenvalues": ".gait",
    "RunOptions": ".options",
    "SLIP_TRACK": ".result",
    "TRAJECTORY": ".result",
    "Result": ".result",
    "load_result": ".result",
    "run": ".runs",
    "simulate_step": ".single",
    "StepState": ".state",
    "StepOutcome": ".step",
    "run_step": ".step",
    "StepSummary": ".summary",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
