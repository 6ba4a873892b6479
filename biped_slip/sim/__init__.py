"""The robot's simulation engine, split by concern.

* :mod:`~biped_slip.sim.options` - :class:`SimulationOptions` (integration + phase limits)
* :mod:`~biped_slip.sim.events` - named event records and the event catalogue :data:`EVENTS`
* :mod:`~biped_slip.sim.stance` - the synchronized stance, robot and SLIP in one state
* :mod:`~biped_slip.sim.flight` - the flight, floating robot and ballistic SLIP
* :mod:`~biped_slip.sim.step` - one step: touchdown state, stance, flight
* :mod:`~biped_slip.sim.results` - :class:`StepResult`, its files and reloading

Every ODE state is in Pinocchio's coordinates (q, v) of the model of its phase; paper
coordinates appear at the boundary only (inputs, results).
"""

from .events import EVENTS, Event, EventSpec
from .flight import simulate_robot_flight
from .options import SimulationOptions
from .results import StepResult, load_result
from .stance import simulate_robot_stance
from .step import simulate_robot_step

__all__ = [
    "EVENTS",
    "Event",
    "EventSpec",
    "SimulationOptions",
    "StepResult",
    "load_result",
    "simulate_robot_flight",
    "simulate_robot_stance",
    "simulate_robot_step",
]
