"""Options of a run: one frozen dataclass, every field with its unit, saved whole in ``run.json``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import defaults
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
LATE_LANDINGS = ("auto", "lower", "reach")


@dataclass(frozen=True)
class RunOptions:
    """Options of a run (SI units). Every default is :mod:`biped_slip.defaults`'.

    Attributes
    ----------
    posture : str
        SRDF posture the touchdown posture is searched near ("running": q = 0.3, -0.9, -0.6,
        -2.2 rad, the swing leg folded).
    feedback_frequency : float
        [rad/s] natural frequency of the stance's PD on the synchronization error (0: off, the
        paper's law alone).
    feedback_damping : float
        its damping ratio.
    shape_frequency : float
        [rad/s] natural frequency of the flight's PD on the shape error.
    shape_damping : float
        its damping ratio.
    impact_speed_tolerance : float
        [m/s] a landing foot slower than this lands without an impulse.
    contact_tolerance : float
        [m] at the planned touchdown time a landing foot this close to the ground has landed;
        higher, the flight goes on, the foot lowered at
        :data:`~biped_slip.defaults.LATE_DESCENT_SPEED` until it touches (reported
        "landing_foot_late").
    orientation_motor : str
        the motor whose shape coordinate's bump closes the orientation ("auto": "hip", or with a
        torso "swing_hip").
    swing_fold : float
        [rad] extra flexion of the landing leg's knee at mid-flight (a bump in its plan; negative
        flexes): lifts its foot where the flight is low (the parallel robot at 7 m/s, 0.28 rad
        scuffs mid-flight without it; at 10 m/s it changes the peak torque by 1 %).
    guide_foot : str
        when, from ``guide_foot_from`` of the planned flight on, the landing foot follows the world
        path the plan predicts for it (the CoM ballistic, H_G constant, the plan's shape, all on the
        controller's model), with the trailing knee on its plan, instead of the shape plan. The
        path starts from the foot's measured state and ends at the predicted touchdown point, at
        rest. The decision compares the measured foot (joint angles and base: no masses needed)
        with the model's prediction at ``guide_foot_from``, which only a wrong model makes
        disagree, so on an exact model every mode but "always" is the shape plan, at its cost.

        - "late" (default): guide when the foot is more than ``guide_foot_tolerance`` *above* its
          path. A controller that believes its hip lighter than it is would land late: the stance
          would start low and the next flight fail (no_flight at step 1 for -2 and -5 %); guided,
          it lands at up to 0.41 m/s (up to 9 N s). A foot below its path (a heavier believed
          hip) lands early with an impulse of 20 to 40 N s, and those impulses keep H_G bounded.
        - "off_path": guide when more than the tolerance off the path in any direction. Nothing
          then bounds H_G's drift (the neutral direction of the step map): the no-spring robot at
          +5 % with feedback scuffs at step 11.
        - "always", "never".
    guide_foot_from : float
        the fraction of the flight, in (0, 1), where the foot is checked and guidance may begin.
    guide_foot_tolerance : float
        [m] how far off its predicted path the foot may be before it is guided.
    allocation : str
        what the stance law does with the null space of B': "min-norm" (the paper's) or
        "minimax" (the smallest largest motor torque, each weighted by its motor's bound).
    null_space_knots, null_space_iterations : int
        "minimax-planned": the spline knots of the null-space shift over the stance (>= 2) and
        the Nelder-Mead iterations that plan it (each a closed-loop stance; see
        :mod:`biped_slip.running.null_space`).
    friction : float
        the ground's friction coefficient mu: the "qp" law keeps the ground force within
        abs(F_t) <= mu F_n (inf: no limit; the other laws only report the ratio they use).
    qp_regularization : float
        the "qp" law's torque regularization (relative to B''s size; > 0).
    limit_margin : float
        under motor limits, a flight plan whose predicted torques take more than this share of a
        bound is reshaped (in (0, 1]; the margin leaves room for the tracking's feedback).
    plan_fit_iterations : int
        the reshaping's Nelder-Mead iterations at most (a plan that cannot fit, because an end
        state's torque is beyond a bound, costs about 1.5 evaluations per iteration, 25 ms each).
    touchdown_policy : str
        the touchdown angle of each flight: "fixed" (the gait's), "deadbeat" (chosen at each
        take-off so the next apex is the gait's, with the SLIP's energy regulated in each stance:
        :class:`~biped_slip.terrain.policy.TerrainPolicy`), or "auto" (default): "deadbeat" where
        the run has a ground that is not flat or pushes, "fixed" otherwise (the flat run's numbers
        stay what they were).
    energy_gain : float
        the deadbeat policy's share of the energy gap corrected per stance, in [0, 1].
    max_hysteresis : float or None
        the largest SLIP hysteresis the energy regulation uses, in [0, 1) (None, the default: 0.3
        with the fold swing, 0.5 with the clearance swing, :meth:`with_swing`).
    max_hip_torque : float
        [N m] the largest SLIP hip torque amplitude the deadbeat policy uses to bring H_G back to
        the gait's after an impact changed it (0: no H_G regulation).
    rough_swing_fold : float
        [rad] the swing fold on a rough world (a ground that is not flat, or pushes): the landing
        leg swings forward from a stance the policy may have put at a steep angle (a known 5 cm
        step up lands at 0.5 rad; with -0.3 rad its foot then scuffs the ground early in the next
        flight).
    fold_limit, rough_fold_limit : float or None
        [rad] the deepest swing fold a flight plan may use where the orientation bump alone does not
        close the orientation (:func:`~biped_slip.running.planning.plan_flight`: the fold deepens in
        0.2 rad steps, the first that closes it kept, the fold as given where none does); None: the
        fold as given. ``fold_limit`` is flat ground's (default None: the flat runs as they were), ``rough_fold_limit`` a rough
        world's (default -2.0: after a blind 21 cm step down, the impact stance leaves the swing leg
        1.4 rad behind, and the flight closes its orientation at -1.4 rad where -0.8 misses by
        0.12 rad and lands early).
    swing : str
        the landing leg's swing: "fold" (the plan's knee fold, ``swing_fold`` or
        ``rough_swing_fold``), "clearance" (:mod:`biped_slip.running.swing`: a shape on the flat
        fold, stored for the default gaits or found on the run's first flight, that keeps the foot
        high until it is over its landing point and slow where a higher ground would meet it, for
        blind steps up) or "auto" (default): "clearance" on a rough world (a ground that is not
        flat, or pushes) of the project's engine where the robot's gait has a stored shape flown by
        default (where the robustness study found it surviving more than the fold: parallel 10 m/s,
        no springs 5, 10 and 12 m/s), else "fold" (flat ground, so its runs are what they were;
        MuJoCo and the sampled runs, where the clearance swing does not carry a step up yet; a
        robot under motor limits or with a model error, which has no stored shape).
    swing_torque_factor : float
        the clearance swing's predicted flight torques at most this times the plain plan's (>= 1).
    swing_clearance : float or None
        [m] the clearance swing's landing foot stays this high until its last descent (None, the
        default: the robot's stored shape, 0.10 m parallel and 0.12 m without springs; a robot or gait
        with none stored: 0.10 m).
    rest_decay_margin : float or None
        >= 0: a leg that arrives longer than l0 and shortening at l_dot has its SLIP rest length
        decay no faster than abs(l_dot) / this (its time constant at least margin * excess /
        abs(l_dot)), so it stays loaded instead of unloading at once (0: the decay time
        :data:`~biped_slip.defaults` gives; None, the default: 0 with the fold swing, 1.5 with the
        clearance swing, whose foot meets a blind 7 cm step up with the leg about 10 cm long).
    late_landing : str
        what a landing foot still above the ground at the planned touchdown does: "lower" (holds
        its place and is lowered at :data:`~biped_slip.defaults.LATE_DESCENT_SPEED`: a model error's
        millimetres), "reach" (the leg held in its touchdown posture while the body falls: a ground
        lower than the plan's), or "auto" (default): "reach" on a ground that is not flat, else
        "lower".
    reach_transition : float
        [s] "reach": how long the shape takes from its planned-touchdown state to the touchdown
        posture at rest.
    simulation : SimulationOptions
        integration and event options: rtol = atol = 1e-8 (:data:`~biped_slip.defaults.RUN_TOLERANCE`;
        the sync error stays near 1e-10 and the landing foot below 1e-6 m/s, well inside what a run
        must show, at two thirds of the cost of 1e-9). A take-off is accepted within 1 cm of l0:
        with a model error the controller synchronizes its own estimate of the CoM, which is a few
        mm off the true one, so the true normal force vanishes where the true rho is a few mm from l0.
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
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"run option {name} = {value!r}: it must be finite and >= 0")
        for name in ("swing_fold", "rough_swing_fold"):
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
        from ..control.allocation import check_allocation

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
        from .swing import check_swing

        check_swing(self.swing, self.swing_torque_factor, self.swing_clearance)
        margin = self.rest_decay_margin
        if margin is not None and not (isinstance(margin, (int, float)) and 0 <= margin < math.inf):
            raise ParameterError(f"rest_decay_margin = {margin!r}: None or a finite margin >= 0")
        if not isinstance(self.simulation, SimulationOptions):
            raise ParameterError(f"simulation = {self.simulation!r}: a SimulationOptions")

    def for_world(self, rough: bool, clearance_stored: bool = False) -> "RunOptions":
        """The options with "auto" resolved for a world that is ``rough`` (a ground that is not
        flat, or pushes) or not: the swing (:meth:`with_swing`; "auto" is the clearance swing on a
        rough world where ``clearance_stored``, the robot's gait has a stored shape, else the fold),
        the touchdown policy and the late landing, and, on a rough one, ``swing_fold`` =
        ``rough_swing_fold`` (not with the clearance swing, which is shaped on the flat fold) and
        ``fold_limit`` = ``rough_fold_limit``."""
        from dataclasses import replace

        swing = self.swing if self.swing != "auto" else ("clearance" if rough and clearance_stored else "fold")
        o = self.with_swing(swing)
        policy = o.touchdown_policy if o.touchdown_policy != "auto" else ("deadbeat" if rough else "fixed")
        late = o.late_landing if o.late_landing != "auto" else ("reach" if rough else "lower")
        fold = o.rough_swing_fold if rough and swing == "fold" else o.swing_fold
        limit = o.rough_fold_limit if rough else o.fold_limit
        return replace(o, touchdown_policy=policy, late_landing=late, swing_fold=fold, fold_limit=limit)

    def with_swing(self, swing: str) -> "RunOptions":
        """The options flying ``swing`` ("fold" or "clearance"), with the hysteresis bound and the
        rest-decay margin that swing takes where they are None (:data:`~biped_slip.defaults.MAX_HYSTERESIS`
        and 0 with the fold, :data:`~biped_slip.defaults.CLEARANCE_MAX_HYSTERESIS` and
        :data:`~biped_slip.defaults.CLEARANCE_REST_DECAY_MARGIN` with the clearance swing)."""
        from dataclasses import replace

        if swing not in ("fold", "clearance"):
            raise ParameterError(f"swing = {swing!r}: a run flies fold or clearance")
        clearance = swing == "clearance"
        hysteresis = self.max_hysteresis
        if hysteresis is None:
            hysteresis = defaults.CLEARANCE_MAX_HYSTERESIS if clearance else defaults.MAX_HYSTERESIS
        margin = self.rest_decay_margin
        if margin is None:
            margin = defaults.CLEARANCE_REST_DECAY_MARGIN if clearance else 0.0
        return replace(self, swing=swing, max_hysteresis=hysteresis, rest_decay_margin=margin)

    def to_dict(self) -> dict:
        """Every option, nested ones included, as JSON (what :meth:`from_dict` reads back)."""
        return dataclass_to_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "RunOptions":
        """The options saved by :meth:`to_dict` (missing fields take their defaults)."""
        return dataclass_from_dict(cls, data)
