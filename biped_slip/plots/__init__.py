"""Figures: the paper's (Fig. 3-5), a run's, the studies'.

Every function takes results (a :class:`~biped_slip.running.result.Result`, or a study's dict) and
returns a matplotlib Figure that belongs to no pyplot window; :func:`save` writes it. The same
colour is used for the same motor in every figure (:data:`MOTOR_COLORS`), and no function changes
matplotlib's global state (:data:`STYLE` applies only while a figure is drawn).

* :mod:`~biped_slip.plots.step` - one step: CoM, stick diagram, motor series, synchronization error
* :mod:`~biped_slip.plots.running` - a run: CoM, torques, one stride, step by step
* :mod:`~biped_slip.plots.studies` - the SLIP's stability map, the series robot, the design studies
"""

from .running import run_com, run_steps, run_stride, run_torques
from .step import com_trajectories, motor_series, stick_diagram, sync_error
from .studies import (
    gear_ratio_study,
    paper_posture_study,
    random_ground_study,
    robustness_study,
    series_stiffness,
    series_torques,
    speed_study,
    springs_study,
    stability_map,
)
from .style import MOTOR_COLORS, NOT_CONVERGED_COLOR, ROBOT_COLOR, SLIP_COLOR, STYLE, save

__all__ = [
    "MOTOR_COLORS",
    "NOT_CONVERGED_COLOR",
    "ROBOT_COLOR",
    "SLIP_COLOR",
    "STYLE",
    "com_trajectories",
    "gear_ratio_study",
    "motor_series",
    "paper_posture_study",
    "random_ground_study",
    "robustness_study",
    "run_com",
    "run_steps",
    "run_stride",
    "run_torques",
    "save",
    "series_stiffness",
    "series_torques",
    "speed_study",
    "springs_study",
    "stability_map",
    "stick_diagram",
    "sync_error",
]
