"""What a run does: its options resolved once, at the entry point, into a plan.

A user's :class:`~biped_slip.running.options.RunOptions` may say "auto" (the swing, the touchdown
policy, the late landing, the foot guidance, the orientation motor) or leave a value to the swing
it flies (None: the hysteresis bound, the rest-decay margin, the clearance); it has twins for a
rough world (``rough_swing_fold``, ``rough_fold_limit``). :func:`resolve_plan` turns them into a
:class:`RunPlan` for one robot, gait, world and engine: every field concrete, no "auto", no None,
no twin. Everything below the entry point (the controller, the flight planner, the landing, the
terrain policy) reads the plan; a saved run keeps both (``run.json``'s ``inputs.options``: what
was asked; ``inputs.plan``: what ran).

How "auto" resolves (``rough``: a ground that is not flat, or pushes):

* ``swing``: "clearance" where the engine is the continuous one, the world is rough and the
  controller's robot has a stored shape flown by default for the gait
  (:func:`~biped_slip.running.swing.gait_swing`), else "fold" (the sampled runs always fly the fold);
* ``max_hysteresis``, ``rest_decay_margin`` (None): what the swing takes
  (:data:`~biped_slip.defaults.CLEARANCE_MAX_HYSTERESIS` and
  :data:`~biped_slip.defaults.CLEARANCE_REST_DECAY_MARGIN` with the clearance swing,
  :data:`~biped_slip.defaults.MAX_HYSTERESIS` and 0 with the fold);
* ``touchdown_policy``: "deadbeat" on a rough world, and on MuJoCo (a world the controller does not
  model), else "fixed"; the plan's ``terrain_policy`` is "off" (no policy: the gait's angle and
  SLIP always) for "fixed" on a world that is not rough, "fixed" (the gait's angle, each stance's
  SLIP starting at the leg's length) for "fixed" on a rough one, "deadbeat" for "deadbeat";
* ``late_landing``: "hold" for a series robot, else "reach" on a rough world, else "lower";
* ``guide_foot``: "never" for a series robot (its flights are motor plans), "late" on the
  continuous engine, "always" on a sampled one (sampling leaves the
  foot a fraction of a mm off its plan, which a tangential landing turns into ms of timing);
* ``swing_fold``: ``series_swing_fold`` for a series robot in every world (its flights are planned
  on its link side, whose links carry no rotor inertia; under a motor the rough fold's plans fit
  its motors worse), else ``rough_swing_fold`` on a rough world of the continuous engine with the fold
  swing (the sampled runs keep the flat fold: the rough world's lost the no-spring robot to a 5 cm
  step down in MuJoCo), else ``swing_fold``; ``fold_limit``: ``rough_fold_limit`` on a rough world,
  else ``fold_limit``, and where that is None the plan's ``fold_limit`` is its ``swing_fold`` (no
  deeper fold tried);
* ``swing_clearance`` (None): the stored shape's clearance, else
  :data:`~biped_slip.running.swing.DEFAULT_CLEARANCE`;
* ``orientation_motor`` "auto": the robot's (:attr:`~biped_slip.robot.model.Biped.orientation_motor`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from .. import defaults
from ..errors import ParameterError
from ..json_tools import dataclass_to_dict
from ..robot.model import Biped
from ..sim.options import SimulationOptions
from ..template.gait import PeriodicGait
from ..template.policy import TerrainPolicy
from .options import RunOptions
from .swing import DEFAULT_CLEARANCE, SwingShape, gait_swing

#: The engines a plan is resolved for: the continuous controller on the project's engine
#: (:func:`~biped_slip.running.runs.run`), the sampled controller on the project's engine or on
#: MuJoCo (:func:`~biped_slip.plant.runs.run_sampled`).
ENGINES = ("continuous", "pinocchio", "mujoco")
#: The plan's terrain policies (:attr:`RunPlan.terrain_policy`).
TERRAIN_POLICIES = ("off", "fixed", "deadbeat")


@dataclass(frozen=True)
class RunPlan:
    """Every choice of a run, concrete (SI units, angles in rad); see :class:`RunOptions` for what
    each field does and the module's docstring for how its "auto" and None resolve.

    Attributes
    ----------
    engine : str
        What the plan was resolved for (:data:`ENGINES`).
    rough : bool
        Whether the world is rough (a ground that is not flat, or pushes).
    terrain_policy : str
        "off", "fixed" or "deadbeat" (:data:`TERRAIN_POLICIES`).
    swing : str
        "fold" or "clearance".
    swing_source : str
        Where the clearance swing's shape comes from: "stored" (``swing_shapes.json``), "search"
        (found on the run's first flight), "none" (the fold swing).
    fold_limit : float
        [rad] the deepest fold a flight plan tries (its ``swing_fold``: none deeper).
    lower_guided_foot : bool
        Whether a guided landing foot still above the ground at the planned touchdown is lowered
        where it is (the sampled engines), or keeps its guided law, whose path ends on the
        touchdown point, from which it goes on down (the continuous engine).
    friction : float
        The friction coefficient (inf: no limit; ``"inf"`` in JSON).
    """

    engine: str
    rough: bool
    posture: str
    feedback_frequency: float
    feedback_damping: float
    shape_frequency: float
    shape_damping: float
    impact_speed_tolerance: float
    contact_tolerance: float
    orientation_motor: str
    swing: str
    swing_source: str
    swing_fold: float
    fold_limit: float
    swing_torque_factor: float
    swing_clearance: float
    guide_foot: str
    guide_foot_from: float
    guide_foot_tolerance: float
    late_landing: str
    lower_guided_foot: bool
    reach_transition: float
    allocation: str
    null_space_knots: int
    null_space_iterations: int
    friction: float
    qp_regularization: float
    limit_margin: float
    plan_fit_iterations: int
    terrain_policy: str
    energy_gain: float
    max_hysteresis: float
    max_hip_torque: float
    rest_decay_margin: float
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    jerk_window_fraction: float = defaults.JERK_WINDOW_FRACTION
    motor_frequency: float = defaults.MOTOR_FREQUENCY
    motor_damping: float = defaults.MOTOR_DAMPING
    motor_torque_continuous: bool = True
    motor_blend: float = defaults.MOTOR_BLEND

    def __post_init__(self):
        if self.engine not in ENGINES:
            raise ParameterError(f"plan engine = {self.engine!r}: one of {', '.join(ENGINES)}")
        choices = {
            "swing": ("fold", "clearance"),
            "swing_source": ("stored", "search", "none"),
            "late_landing": ("lower", "reach", "hold"),
            "terrain_policy": TERRAIN_POLICIES,
            "guide_foot": tuple(m for m in defaults.GUIDE_FOOT_MODES if m != "auto"),
        }
        for name, valid in choices.items():
            if getattr(self, name) not in valid:
                raise ParameterError(f"plan {name} = {getattr(self, name)!r}: one of {', '.join(valid)}")
        for f in fields(self):
            if getattr(self, f.name) is None:
                raise ParameterError(f"plan {f.name} is None: a plan's every field is concrete")

    @property
    def deadbeat(self) -> bool:
        """Whether the touchdown angle is chosen at each take-off (the deadbeat policy)."""
        return self.terrain_policy == "deadbeat"

    def to_dict(self) -> dict:
        """Every field as JSON (an infinite friction as the string "inf": no null stands for a choice)."""
        d = dataclass_to_dict(self)
        if not math.isfinite(self.friction):
            d["friction"] = "inf"
        return d


def resolve_plan(
    options: RunOptions,
    biped: Biped,
    gait: PeriodicGait,
    *,
    engine: str = "continuous",
    rough: bool = False,
    series: bool = False,
) -> tuple[RunPlan, SwingShape | None]:
    """(the plan of ``options`` for the controller's robot ``biped`` on ``gait``, on ``engine``
    (:data:`ENGINES`) in a world that is ``rough`` or not; the stored swing shape the plan flies, or
    None); ``series``: ``biped`` is a series robot's link side, on which its flights are planned.
    The one place "auto" and None are resolved (see the module's docstring)."""
    if engine not in ENGINES:
        raise ParameterError(f"engine = {engine!r}: one of {', '.join(ENGINES)}")
    o = options
    continuous = engine == "continuous"
    shape = _stored_shape(o, biped, gait, continuous, rough)
    swing = o.swing if o.swing != "auto" else ("clearance" if shape is not None else "fold")
    clearance = swing == "clearance"
    if not clearance:
        shape = None
    hysteresis = o.max_hysteresis
    if hysteresis is None:
        hysteresis = defaults.CLEARANCE_MAX_HYSTERESIS if clearance else defaults.MAX_HYSTERESIS
    margin = o.rest_decay_margin
    if margin is None:
        margin = defaults.CLEARANCE_REST_DECAY_MARGIN if clearance else 0.0
    touchdown = o.touchdown_policy
    if touchdown == "auto":
        touchdown = "deadbeat" if rough or engine == "mujoco" else "fixed"
    policy = "deadbeat" if touchdown == "deadbeat" else ("fixed" if rough else "off")
    flat_fold = o.series_swing_fold if series else o.swing_fold
    fold = o.rough_swing_fold if rough and continuous and swing == "fold" and not series else flat_fold
    limit = o.rough_fold_limit if rough else o.fold_limit
    if o.swing_clearance is not None:
        swing_clearance = float(o.swing_clearance)
    elif shape is not None and shape.clearance is not None:
        swing_clearance = float(shape.clearance)
    else:
        swing_clearance = DEFAULT_CLEARANCE
    plan = RunPlan(
        engine=engine,
        rough=bool(rough),
        posture=o.posture,
        feedback_frequency=o.feedback_frequency,
        feedback_damping=o.feedback_damping,
        shape_frequency=o.shape_frequency,
        shape_damping=o.shape_damping,
        impact_speed_tolerance=o.impact_speed_tolerance,
        contact_tolerance=o.contact_tolerance,
        orientation_motor=biped.motor_names[biped.motor_index(o.orientation_motor)],
        swing=swing,
        swing_source="none" if not clearance else ("stored" if shape is not None else "search"),
        swing_fold=float(fold),
        fold_limit=float(fold if limit is None else limit),
        swing_torque_factor=o.swing_torque_factor,
        swing_clearance=swing_clearance,
        guide_foot=o.guide_foot
        if o.guide_foot != "auto"
        else ("never" if series else ("late" if continuous else "always")),
        guide_foot_from=o.guide_foot_from,
        guide_foot_tolerance=o.guide_foot_tolerance,
        late_landing=o.late_landing
        if o.late_landing != "auto"
        else ("hold" if series else ("reach" if rough else "lower")),
        lower_guided_foot=not continuous,
        reach_transition=o.reach_transition,
        allocation=o.allocation,
        null_space_knots=o.null_space_knots,
        null_space_iterations=o.null_space_iterations,
        friction=o.friction,
        qp_regularization=o.qp_regularization,
        limit_margin=o.limit_margin,
        plan_fit_iterations=o.plan_fit_iterations,
        terrain_policy=policy,
        energy_gain=o.energy_gain,
        max_hysteresis=float(hysteresis),
        max_hip_torque=o.max_hip_torque,
        rest_decay_margin=float(margin),
        simulation=o.simulation,
        jerk_window_fraction=o.jerk_window_fraction,
        motor_frequency=o.motor_frequency,
        motor_damping=o.motor_damping,
        motor_torque_continuous=o.motor_torque_continuous,
        motor_blend=o.motor_blend,
    )
    return plan, shape


def _stored_shape(o: RunOptions, biped: Biped, gait: PeriodicGait, continuous: bool, rough: bool):
    """The stored clearance-swing shape ``o`` asks for: with "clearance" any stored for the robot's
    gait, with "auto" on a rough world of the continuous engine one flown by default, else None."""
    if o.swing == "fold" or (o.swing == "auto" and not (rough and continuous)):
        return None
    return gait_swing(biped, gait.vx, gait.touchdown_angle, o.swing_torque_factor, o.swing_clearance, o.swing == "auto")


def plan_from_dict(data: dict) -> RunPlan:
    """The plan :meth:`RunPlan.to_dict` wrote."""
    d = dict(data)
    d["simulation"] = SimulationOptions(**d["simulation"])
    if d.get("friction") == "inf":
        d["friction"] = math.inf
    try:
        return RunPlan(**d)
    except TypeError as exc:
        raise ParameterError(f"a saved plan cannot be read: {exc}") from None


def terrain_policy(plan: RunPlan, gait: PeriodicGait, angular_momentum: float | None = None) -> TerrainPolicy | None:
    """The controller's terrain policy of ``plan`` on ``gait``: None where it is "off" (the gait's
    angle and SLIP always); else the deadbeat policy (H_G back to ``angular_momentum`` [kg m^2/s],
    the robot gait's), or the fixed angle with the rest-length rule alone ("fixed")."""
    if plan.terrain_policy == "off":
        return None
    deadbeat = plan.deadbeat
    return TerrainPolicy.for_gait(
        gait,
        energy_gain=plan.energy_gain if deadbeat else 0.0,
        max_hysteresis=plan.max_hysteresis,
        deadbeat=deadbeat,
        angular_momentum=angular_momentum if deadbeat else None,
        max_hip_torque=plan.max_hip_torque,
        rest_decay_margin=plan.rest_decay_margin,
    )
