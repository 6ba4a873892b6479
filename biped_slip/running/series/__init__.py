"""Running the series-elastic robot: its link side planned as a robot of its own, its motors
realizing the spring torques that plan asks for.

With springs in series with the motors, the links are the no-spring robot without rotors, driven by
the spring torques tau_s = K (theta - link angle - free angle); the motor output angles theta, each
behind its rotor's reflected inertia Ir Kg^2, are what the motors move. So each phase is planned on
the link side (:func:`link_biped`) and realized by the motors:

* **stance**: the link side synchronized with the SLIP by the paper's law (the dynamic extension's
  pass one, :func:`~biped_slip.control.series.plan_motor_angles`, from the touchdown state) gives
  tau_s*(t) and theta*(t) = link angle + free angle + K^-1 tau_s*; the motors track theta* by
  computed torque (:class:`~biped_slip.control.series.SeriesTracking`);
* **flight**: the link side's flight plan (:func:`~biped_slip.running.planning.plan_flight` on the
  link robot) and the spring torques tracking it takes, predicted along it
  (:func:`predict_shape_torques`), give theta*(t) the same way;
* **the phase switches**: the spring torque is a state of the springs, continuous with its first
  derivative (the motor's velocity cannot jump). So each flight plan is given the third derivatives
  at both ends (:meth:`~biped_slip.control.plans.QuinticPlan.with_jerks`) that make the link side's
  torque rate at take-off the stance's and at touchdown the next stance's (:func:`end_jerks`):
  theta* is then C1 across both switches, and a motor that tracks it exactly stays on it;
* **touchdown**: the impact acts on the links alone (the motor shafts are massless, joined to the
  links by springs: Pinocchio's impulse dynamics on the full model leaves their velocities as they
  are), and the leg swap exchanges the knee motors and springs and turns the hip motor's sense
  (:attr:`~biped_slip.robot.model.Biped.swap_matrix`).

The sub-package, by concept:

* :mod:`~biped_slip.running.series.parts` - :class:`SeriesParts` (the robot and its link twin, the
  maps between them), :func:`check_series_running`, each stance's motor plan and its blend;
* :mod:`~biped_slip.running.series.jerks` - the link side's flight torques along the flow and
  :class:`EndJerks`, the plan's end jerks and snaps;
* :mod:`~biped_slip.running.series.motor_plans` - theta*(t) of a flight: from a plan
  (:func:`flight_motor_plan`) or held (:func:`hold_motor_plan`), and the motor torques a plan
  takes (:func:`predict_motor_torques`);
* :mod:`~biped_slip.running.series.flight` - :class:`SeriesFlight`, the planned flight.

The names below are imported when first used.
"""

from ..._lazy import lazy_exports

_EXPORTS = {
    "SeriesParts": ".parts",
    "check_series_running": ".parts",
    "link_biped": ".parts",
    "motor_state": ".parts",
    "stance_blend": ".parts",
    "EndJerks": ".jerks",
    "end_jerk_and_snap": ".jerks",
    "flight_shape_torque": ".jerks",
    "shape_effective_inertia": ".jerks",
    "shape_flow_torques": ".jerks",
    "flight_motor_plan": ".motor_plans",
    "hold_motor_plan": ".motor_plans",
    "predict_shape_torques": ".motor_plans",
    "predict_motor_torques": ".motor_plans",
    "SeriesFlight": ".flight",
    "flight_class": ".flight",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
