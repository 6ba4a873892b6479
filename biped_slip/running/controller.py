"""What a step's controller is: its model of the robot, the template it synchronizes with, its laws.

The simulated robot (the "world") and the controller's model are two :class:`~biped_slip.robot.model.Biped`
objects; whether they are the same robot is a field (``model_error``), never decided by object
identity. The controller chooses the stance law ("paper": the paper's pseudo-inverse law, with a
PD toward the SLIP beside the robot when ``plan.feedback_frequency`` > 0, its torques clipped to
the motors' bounds; "qp": that law as a QP within the bounds and the friction cone
(:mod:`biped_slip.control.qp`); "dynamic-extension": the series robot's motor tracking) and the flight ("planned": the running flight planner;
"passive": motors off, the paper's single step; "none": stance only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.laws import biped_law
from ..control.plant import OnPlant
from ..control.series import SeriesTracking
from ..errors import ParameterError
from ..robot.initial_state import InitialStateOptions, solve_touchdown_posture
from ..robot.model import Biped
from ..template.policy import TerrainPolicy
from ..template.slip import SlipParams
from ..terrain.ground import Ground
from .plan import RunPlan
from .series.parts import SeriesParts
from .swing import SwingShape

LAWS = ("paper", "qp", "dynamic-extension")
FLIGHTS = ("planned", "passive", "none")


class SlipBeside:
    """The SLIP state the stance integrates beside the robot, as a feedback reference(t)."""

    def __init__(self):
        self.state = None

    def update(self, state) -> None:
        self.state = state

    def __call__(self, t: float):
        return self.state.tolist()


@dataclass(eq=False)
class FlightMemory:
    """What the controller carries from one flight to the next: the clearance swing's shape (the
    stored one, or the one found on the first flight), the last plan's reshaping under motor
    limits (so a periodic run reshapes once) and the touchdown postures of the last few angles."""

    swing: SwingShape | None = None
    fit: np.ndarray | None = None
    postures: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Controller:
    """The controller of a step (SI units, paper coordinates).

    Attributes
    ----------
    model : Biped
        The robot the controller believes in (the simulated robot itself, or one with a model error).
    slip : SlipParams
        The template.
    touchdown_angle : float
        [rad] the SLIP's touchdown angle.
    plan : RunPlan
        Every choice of the run, resolved (:func:`~biped_slip.running.plan.resolve_plan`).
    model_error : float
        The fraction by which ``model``'s hip mass is off from the simulated robot's (0: exact).
    law : str or ControlLaw
        The stance law: a name (:data:`LAWS`), or any :class:`~biped_slip.control.ControlLaw` on
        the simulated robot's stance model, run as it is.
    flight : str
        The flight (:data:`FLIGHTS`).
    target_posture : array or None
        The touchdown posture planned flights land in (paper coordinates).
    motor_plan : the dynamic extension's theta*(t) (:class:`~biped_slip.control.series.MotorPlan`).
    memory : FlightMemory
        What the controller carries from one flight to the next.
    policy : TerrainPolicy or None
        The terrain policy (:class:`~biped_slip.template.policy.TerrainPolicy`): each flight's
        touchdown angle and each stance's SLIP (rest length, energy regulation); None: the gait's
        angle and SLIP always.
    known_ground : Ground or None
        The ground the planner may read (sighted: it plans each landing on the ground under the
        predicted landing point); None (default): blind, it plans on the ground it stands on.
    series : SeriesParts or None
        A series robot's parts (:class:`~biped_slip.running.series.parts.SeriesParts`): the controller
        then plans on its link side (``model`` is ``series.links``), each stance's motor plan from
        its touchdown state and each flight's from its take-off.
    """

    model: Biped
    slip: SlipParams
    touchdown_angle: float
    plan: RunPlan
    model_error: float = 0.0
    law: object = "paper"
    flight: str = "planned"
    target_posture: np.ndarray | None = None
    motor_plan: object = None
    memory: FlightMemory = field(default_factory=FlightMemory)
    policy: TerrainPolicy | None = None
    known_ground: Ground | None = None
    series: SeriesParts | None = None

    def __post_init__(self):
        if not isinstance(self.plan, RunPlan):
            raise ParameterError(f"plan = {self.plan!r}: a RunPlan (biped_slip.running.plan.resolve_plan)")
        if isinstance(self.law, str) and self.law not in LAWS:
            raise ParameterError(f"law = {self.law!r}: one of {', '.join(LAWS)}, or a ControlLaw")
        if not isinstance(self.law, str) and not callable(self.law):
            raise ParameterError(f"law = {self.law!r}: a law's name ({', '.join(LAWS)}) or a ControlLaw")
        if self.flight not in FLIGHTS:
            raise ParameterError(f"flight = {self.flight!r}: one of {', '.join(FLIGHTS)}")
        if not math.isfinite(self.model_error):
            raise ParameterError(f"model_error = {self.model_error!r}: it must be finite")
        if self.law == "dynamic-extension" and self.motor_plan is None and self.series is None:
            raise ParameterError("the dynamic-extension law needs its motor plan (motor_plan=...) or the series parts")
        if self.series is not None:
            if self.model is not self.series.links:
                raise ParameterError("a series robot's controller plans on its link side: model=series.links")
            if not self.exact:
                raise ParameterError("a series robot runs with the exact model (model_error = 0)")
        if self.flight == "planned":
            if self.target_posture is None:
                raise ParameterError("a planned flight needs the touchdown posture it lands in (target_posture=...)")
            self.model.motor_index(self.plan.orientation_motor)  # names the motors if unknown

    def posture_for(self, alpha: float):
        """The touchdown posture (paper coordinates) with the model's CoM at (l0, ``alpha`` [rad])
        from the landing foot, nearest the SRDF posture ``plan.posture`` (the last few kept)."""
        if alpha == self.touchdown_angle and self.target_posture is not None:
            return self.target_posture
        cache = self.memory.postures
        if alpha not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[alpha] = solve_touchdown_posture(
                self.model, self.slip.leg_length, alpha, InitialStateOptions(posture=self.plan.posture)
            )
        return cache[alpha]

    @property
    def law_name(self) -> str:
        """The stance law's name (a ControlLaw object's class name)."""
        return self.law if isinstance(self.law, str) else type(self.law).__name__

    @property
    def exact(self) -> bool:
        """Whether the controller's model is the simulated robot."""
        return self.model_error == 0.0

    def on_robot(self, robot: Biped, law, flight: bool = True):
        """``law`` (on the controller's model) as the torques it applies to the simulated robot, in
        flight or in stance: the law itself when the model is exact."""
        if self.exact:
            return law
        if not flight:
            return OnPlant(law, robot.model, robot.springs.torque, robot.B)
        return OnPlant(law, robot.flight_model, robot.flight_springs.torque, robot.flight_B)

    def stance_law(self, robot: Biped, shift_profile=None, slip: SlipParams | None = None, state=None):
        """(the stance law applied to ``robot``, the callback that gives it the SLIP's state or None);
        ``shift_profile``: the planned null-space shift of "minimax-planned"; ``slip``: the SLIP the
        stance synchronizes with (default: the controller's); ``state``: the
        :class:`~biped_slip.running.state.StepState` the stance starts from (a series robot's motor
        plan is made from it)."""
        o = self.plan
        slip = slip or self.slip
        if not isinstance(self.law, str):
            return self.law, None
        if self.series is not None:
            if state is None:
                raise ParameterError("a series robot's stance law is planned from the stance's start state (state=...)")
            plan = self.series.stance_plan(slip, state.q, state.qd, blend=o.motor_blend)
            law = SeriesTracking(robot, plan, o.motor_frequency, o.motor_damping)
            return law, None
        if self.law == "dynamic-extension":
            return SeriesTracking(self.model, self.motor_plan), None
        kwargs: dict = {"allocation": o.allocation, "shift_profile": shift_profile}
        if self.law == "qp":
            kwargs.update(qp=True, friction=o.friction, regularization=o.qp_regularization)
        if o.feedback_frequency > 0:
            reference = SlipBeside()
            law = biped_law(
                self.model,
                slip,
                reference=reference,
                feedback_frequency=o.feedback_frequency,
                feedback_damping=o.feedback_damping,
                **kwargs,
            )
            return self.on_robot(robot, law, flight=False), reference.update
        return self.on_robot(robot, biped_law(self.model, slip, **kwargs), flight=False), None
