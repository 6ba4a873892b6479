"""Options of a run: one frozen dataclass, every field with its unit, saved whole in ``run.json``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import defaults
from ..control.allocation import check_allocation
from ..errors import ParameterError
from ..json_tools import dataclass_from_dict, dataclass_to_dict
from ..sim.options import SimulationOptions


def run_simulation_options() -> SimulationOptions:
    """A run's integration: rtol = atol = :data:`~biped_slip.defaults.RUN_TOLERANCE`, take-off
    accepted within :data:`~biped_slip.defaults.RUN_TAKEOFF_TOLERANCE` of l0."""
    return SimulationOptions(
        rtol=defaults.RUN_TOLERANCE, atol=defaults.RUN_TOLERANCE, takeoff_tolerance=defaults.RUN_TAKEOFF_TOLERANCE
    )


#: The touchdown policies of a run (:attr:`RunOptions.touchdown_policy`).
TOUCHDOWN_POLICIES = ("auto", "fixed", "deadbeat")
#: What a late landing foot does (:attr:`RunOptions.late_landing`).
LATE_LANDINGS = ("auto", "lower", "reach", "hold")


@dataclass(frozen=True)
class RunOptions:
    """Options of a run, as a user asks for them (SI units, angles in rad). Every default is
    :mod:`biped_slip.defaults`'. "auto" and None are resolved once, at the run's entry point, into
    its plan (:func:`~biped_slip.running.plan.resolve_plan`, which says how each resolves).

    Attributes
    ----------
    posture : str
        SRDF posture the touchdown posture is searched near.
    feedback_frequency, feedback_damping : float
        [rad/s] natural frequency and damping ratio of the stance's PD toward the SLIP beside the
        robot (0: off, the paper's law alone).
    shape_frequency, shape_damping : float
        [rad/s] natural frequency and damping ratio of the flight's PD on the shape error.
    impact_speed_tolerance : float
        [m/s] a landing foot slower than this lands without an impulse.
    contact_tolerance : float
        [m] at the planned touchdown time a landing foot this close to the ground has landed;
        higher, the flight goes on under the late law (reported "landing_foot_late").
    orientation_motor : str
        the motor whose shape coordinate's bump closes the orientation ("auto": the robot's).
    swing_fold, rough_swing_fold : float
        [rad] extra flexion of the landing leg's knee at mid-flight (a bump in its plan; negative
        flexes), on flat ground and on a rough world (a ground that is not flat, or pushes).
    fold_limit, rough_fold_limit : float or None
        [rad] the deepest fold a flight plan tries where the orientation bump alone does not close
        the orientation (the fold deepens in 0.2 rad steps, the first that closes it kept), on flat
        ground and on a rough world; None: the fold as given.
    guide_foot : str
        when, from ``guide_foot_from`` of the planned flight on, the landing foot follows the world
        path the controller's model predicts for it (from its measured state to the predicted
        touchdown point, at rest) instead of the shape plan: "late" (the foot more than
        ``guide_foot_tolerance`` above that path), "off_path" (more than that off it), "always",
        "never", or "auto".
    guide_foot_from : float
        the fraction of the flight, in (0, 1), where the foot is checked and guidance may begin.
    guide_foot_tolerance : float
        [m] how far off its predicted path the foot may be before it is guided.
    allocation : str
        what the stance law does with the null space of B': "min-norm" (the paper's), "minimax"
        (the smallest largest motor torque, each weighted by its motor's bound) or
        "minimax-planned".
    null_space_knots, null_space_iterations : int
        "minimax-planned": the spline knots of the null-space shift over the stance (>= 2) and
        the Nelder-Mead iterations that plan it (:mod:`biped_slip.running.null_space`).
    friction : float
        the ground's friction coefficient mu: the "qp" law keeps the ground force within
        abs(F_t) <= mu F_n (inf: no limit; the other laws only report the ratio they use).
    qp_regularization : float
        the "qp" law's torque regularization (relative to B''s size; > 0).
    limit_margin : float
        under motor limits, a flight plan whose predicted torques take more than this share of a
        bound is reshaped (in (0, 1]).
    plan_fit_iterations : int
        the reshaping's Nelder-Mead iterations at most.
    touchdown_policy : str
        each flight's touchdown angle: "fixed" (the gait's), "deadbeat" (chosen at each take-off so
        the next apex is the gait's, with the SLIP's energy and H_G regulated in each stance:
        :class:`~biped_slip.template.policy.TerrainPolicy`), or "auto".
    energy_gain : float
        the deadbeat policy's share of the energy gap corrected per stance, in [0, 1].
    max_hysteresis : float or None
        the largest SLIP hysteresis the energy regulation uses, in [0, 1) (None: the swing's).
    max_hip_torque : float
        [N m] the largest SLIP hip torque amplitude the deadbeat policy uses to bring H_G back to
        the gait's (0: no H_G regulation).
    swing : str
        the landing leg's swing: "fold" (the plan's knee fold), "clearance"
        (:mod:`biped_slip.running.swing`: a shape that keeps the foot high until it is over its
        landing point and slow where a higher ground would meet it, for blind steps up) or "auto".
    swing_torque_factor : float
        the clearance swing's predicted flight torques at most this times the plain plan's (>= 1).
    swing_clearance : float or None
        [m] the clearance swing's landing foot stays this high until its last descent (None: the
        stored shape's, else :data:`~biped_slip.running.swing.DEFAULT_CLEARANCE`).
    rest_decay_margin : float or None
        >= 0: a leg that arrives longer than l0 and shortening at l_dot [m/s] has its SLIP rest
        length decay no faster than abs(l_dot) / this, so it stays loaded (0: the policy's fixed
        decay time; None: the swing's).
    late_landing : str
        what a landing foot still above the ground at the planned touchdown does: "lower" (holds
        its place and is lowered at :data:`~biped_slip.defaults.LATE_DESCENT_SPEED`), "reach" (the
        leg held in its touchdown posture while the body falls: a ground lower than the plan's),
        "hold" (a series robot: its motors come to rest and hold, the links hang on the springs), or
        "auto" ("hold" for a series robot).
    reach_transition : float
        [s] "reach": how long the shape takes from its planned-touchdown state to the touchdown
        posture at rest.
    series_swing_fold : float
        [rad] ``swing_fold`` for a series robot, whose flights are planned on its link side (links
        without rotor inertia: :data:`~biped_slip.defaults.SERIES_SWING_FOLD`).
    motor_frequency, motor_damping : float
        a series robot: the motors' PD on theta - theta* [rad/s] and its damping ratio (>= 0).
    series_hysteresis_speed : float
        [m/s] a series robot's SLIP's ``hysteresis_speed`` (the energy regulation's stiffness change
        spread over the leg speeds the springs' torques can follow; > 0).
    motor_blend : float
        [s] a series robot's stance that starts off its law's spring torques: how long the motors
        take from where they are to the law's targets (> 0).
    motor_torque_continuous : bool
        a series robot's flights: also match the spring torques' second derivative at both ends, so
        the motor torque is continuous across take-off and touchdown (False: only their rate; the
        motor state is continuous either way).
    jerk_window_fraction : float
        a series robot's flights: the share of the flight, after take-off and before touchdown, over
        which the plan's correction toward its end jerks acts, in (0, 0.5].
    simulation : SimulationOptions
        integration and event options (rtol = atol = :data:`~biped_slip.defaults.RUN_TOLERANCE`,
        take-off accepted within :data:`~biped_slip.defaults.RUN_TAKEOFF_TOLERANCE` of l0).
    """

    posture: str = defaults.RUN_POSTURE
    feedback_frequency: float = defaults.FEEDBACK_FREQUENCY
    feedback_damping: float = defaults.FEEDBACK_DAMPING
    shape_frequency: float = defaults.SHAPE_FREQUENCY
    shape_damping: float = defaults.SHAPE_DAMPING
    impact_speed_tolerance: float = defaults.IMPACT_SPEED_TOLERANCE
    contact_tolerance: float = defaults.CONTACT_TOLERANCE
    orientation_motor: str = defaults.ORIENTATION_MOTOR
    swing_fold: float = defaults.SWING_FOLD
    guide_foot: str = defaults.GUIDE_FOOT
    guide_foot_from: float = defaults.GUIDE_FOOT_FROM
    guide_foot_tolerance: float = defaults.GUIDE_FOOT_TOLERANCE
    allocation: str = defaults.ALLOCATION
    null_space_knots: int = defaults.NULL_SPACE_KNOTS
    null_space_iterations: int = defaults.NULL_SPACE_ITERATIONS
    friction: float = defaults.FRICTION
    qp_regularization: float = defaults.QP_REGULARIZATION
    limit_margin: float = defaults.LIMIT_MARGIN
    plan_fit_iterations: int = defaults.PLAN_FIT_ITERATIONS
    touchdown_policy: str = "auto"
    energy_gain: float = defaults.ENERGY_GAIN
    max_hysteresis: float | None = None
    max_hip_torque: float = defaults.MAX_HIP_TORQUE
    rough_swing_fold: float = defaults.ROUGH_SWING_FOLD
    fold_limit: float | None = None
    rough_fold_limit: float | None = defaults.ROUGH_FOLD_LIMIT
    late_landing: str = "auto"
    reach_transition: float = defaults.REACH_TRANSITION
    swing: str = "auto"
    swing_torque_factor: float = 3.0
    swing_clearance: float | None = None
    rest_decay_margin: float | None = None
    series_swing_fold: float = defaults.SERIES_SWING_FOLD
    motor_frequency: float = defaults.MOTOR_FREQUENCY
    motor_damping: float = defaults.MOTOR_DAMPING
    motor_blend: float = defaults.MOTOR_BLEND
    series_hysteresis_speed: float = defaults.SERIES_HYSTERESIS_SPEED
    jerk_window_fraction: float = defaults.JERK_WINDOW_FRACTION
    motor_torque_continuous: bool = True
    simulation: SimulationOptions = field(default_factory=run_simulation_options)

    def __post_init__(self):
        for name in (
            "feedback_frequency",
            "feedback_damping",
            "shape_frequency",
            "shape_damping",
            "impact_speed_tolerance",
            "contact_tolerance",
            "guide_foot_tolerance",
            "motor_frequency",
            "motor_damping",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"run option {name} = {value!r}: it must be finite and >= 0")
        for name in ("swing_fold", "rough_swing_fold", "series_swing_fold"):
            if not (isinstance(getattr(self, name), (int, float)) and math.isfinite(getattr(self, name))):
                raise ParameterError(f"{name} = {getattr(self, name)!r} rad: it must be finite")
        for name in ("fold_limit", "rough_fold_limit"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and -math.pi < value <= 0):
                raise ParameterError(f"{name} = {value!r} rad: None or a fold in (-pi, 0]")
        if self.guide_foot not in defaults.GUIDE_FOOT_MODES:
            raise ParameterError(f"guide_foot = {self.guide_foot!r}: one of {', '.join(defaults.GUIDE_FOOT_MODES)}")
        if not 0 < self.guide_foot_from < 1:
            raise ParameterError(f"guide_foot_from = {self.guide_foot_from!r}: a fraction of the flight in (0, 1)")
        if not (isinstance(self.orientation_motor, str) and self.orientation_motor):
            raise ParameterError(f"orientation_motor = {self.orientation_motor!r}: a motor's name (e.g. hip) or auto")
        check_allocation(self.allocation)
        if not (isinstance(self.friction, (int, float)) and self.friction > 0):
            raise ParameterError(f"friction = {self.friction!r}: a friction coefficient > 0 (inf: no limit)")
        if not (isinstance(self.qp_regularization, (int, float)) and 0 < self.qp_regularization < math.inf):
            raise ParameterError(f"qp_regularization = {self.qp_regularization!r}: it must be finite and > 0")
        if not (isinstance(self.null_space_knots, int) and self.null_space_knots >= 2):
            raise ParameterError(f"null_space_knots = {self.null_space_knots!r}: an integer >= 2")
        if not (isinstance(self.null_space_iterations, int) and self.null_space_iterations >= 0):
            raise ParameterError(f"null_space_iterations = {self.null_space_iterations!r}: an integer >= 0")
        if not (isinstance(self.limit_margin, (int, float)) and 0 < self.limit_margin <= 1):
            raise ParameterError(f"limit_margin = {self.limit_margin!r}: a share of the bound in (0, 1]")
        if not (isinstance(self.plan_fit_iterations, int) and self.plan_fit_iterations >= 0):
            raise ParameterError(f"plan_fit_iterations = {self.plan_fit_iterations!r}: an integer >= 0")
        if self.touchdown_policy not in TOUCHDOWN_POLICIES:
            raise ParameterError(
                f"touchdown_policy = {self.touchdown_policy!r}: one of {', '.join(TOUCHDOWN_POLICIES)}"
            )
        if self.late_landing not in LATE_LANDINGS:
            raise ParameterError(f"late_landing = {self.late_landing!r}: one of {', '.join(LATE_LANDINGS)}")
        if not (isinstance(self.energy_gain, (int, float)) and 0 <= self.energy_gain <= 1):
            raise ParameterError(f"energy_gain = {self.energy_gain!r}: a share of the energy gap in [0, 1]")
        if self.max_hysteresis is not None and not (
            isinstance(self.max_hysteresis, (int, float)) and 0 <= self.max_hysteresis < 1
        ):
            raise ParameterError(f"max_hysteresis = {self.max_hysteresis!r}: None or a bound in [0, 1)")
        if not (isinstance(self.max_hip_torque, (int, float)) and 0 <= self.max_hip_torque < math.inf):
            raise ParameterError(f"max_hip_torque = {self.max_hip_torque!r} N m: it must be finite and >= 0")
        if not (isinstance(self.reach_transition, (int, float)) and 0 < self.reach_transition < math.inf):
            raise ParameterError(f"reach_transition = {self.reach_transition!r} s: it must be finite and > 0")
        check_swing(self.swing, self.swing_torque_factor, self.swing_clearance)
        margin = self.rest_decay_margin
        if margin is not None and not (isinstance(margin, (int, float)) and 0 <= margin < math.inf):
            raise ParameterError(f"rest_decay_margin = {margin!r}: None or a finite margin >= 0")
        if not (isinstance(self.series_hysteresis_speed, (int, float)) and 0 < self.series_hysteresis_speed < math.inf):
            raise ParameterError(
                f"series_hysteresis_speed = {self.series_hysteresis_speed!r} m/s: it must be finite and > 0"
            )
        if not (isinstance(self.motor_blend, (int, float)) and 0 < self.motor_blend < math.inf):
            raise ParameterError(f"motor_blend = {self.motor_blend!r} s: it must be finite and > 0")
        if not isinstance(self.motor_torque_continuous, bool):
            raise ParameterError(f"motor_torque_continuous = {self.motor_torque_continuous!r}: True or False")
        w = self.jerk_window_fraction
        if not (isinstance(w, (int, float)) and 0 < w <= 0.5):
            raise ParameterError(f"jerk_window_fraction = {w!r}: a share of the flight in (0, 0.5]")
        if not isinstance(self.simulation, SimulationOptions):
            raise ParameterError(f"simulation = {self.simulation!r}: a SimulationOptions")

    def to_dict(self) -> dict:
        """Every option, nested ones included, as JSON (what :meth:`from_dict` reads back)."""
        return dataclass_to_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "RunOptions":
        """The options saved by :meth:`to_dict` (missing fields take their defaults)."""
        return dataclass_from_dict(cls, data)


def check_swing(swing: str, torque_factor: float, clearance: float | None) -> None:
    """A clear error for swing options out of range."""
    if swing not in defaults.SWINGS:
        raise ParameterError(f"swing = {swing!r}: one of {', '.join(defaults.SWINGS)}")
    if not (isinstance(torque_factor, (int, float)) and 1 <= torque_factor < math.inf):
        raise ParameterError(
            f"swing_torque_factor = {torque_factor!r}: a finite factor >= 1 of the plain swing's torque"
        )
    if clearance is not None and not (isinstance(clearance, (int, float)) and 0 < clearance < 0.5):
        raise ParameterError(f"swing_clearance = {clearance!r} m: None or a height in (0, 0.5)")
