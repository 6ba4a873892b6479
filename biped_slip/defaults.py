"""Every default of biped_slip in one place, and the one class of integration options.

A default here is the value of a parameter a user can set: a dataclass field, a keyword argument,
a command-line option. The dataclasses (:class:`IntegrationOptions`,
:class:`~biped_slip.sim.options.SimulationOptions`, :class:`~biped_slip.running.options.RunOptions`,
...) and the command line read these constants, and a test checks that every ``--help`` default
equals its dataclass's; none retypes a number. Units are SI, angles in [rad].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .errors import ParameterError

# ---------------------------------------------------------------------------- the gait and the template
#: Forward running speed of the default gait [m/s] (CONVENTIONS.md).
SPEED = 10.0
#: Touchdown angle of the default gait [rad] (CONVENTIONS.md; the paper gives no fixed point).
TOUCHDOWN_ANGLE = 0.33
#: Gravity [m/s^2], along -y.
GRAVITY = 9.81
#: SLIP template (section IV): mass [kg], free leg length [m], leg stiffness [N/m].
SLIP_MASS = 80.0
SLIP_LEG_LENGTH = 0.69
SLIP_STIFFNESS = 100e3
#: [m/s] the leg speed over which a hysteretic SLIP's stiffness changes (SlipParams.hysteresis)
HYSTERESIS_SPEED = 0.05
#: The SLIP's touchdown-angle policies: "fixed" (the same angle every step) or "mirror" (minus the
#: last take-off angle, ref. [17]).
SLIP_POLICIES = ("fixed", "mirror")
SLIP_POLICY = "fixed"
#: Eigenvalue band around |lambda| = 1 inside which a gait is called "neutral".
NEUTRAL_TOLERANCE = 1e-3

# ---------------------------------------------------------------------------- the robot
#: The shipped variant built when none is named.
VARIANT = "parallel"
#: Rotor inertia Ir [kg m^2] of every motor (ATRIAS); the shipped SRDFs carry the same value.
ROTOR_INERTIA = 1.5e-3
#: Gear ratio Kg (ATRIAS harmonic drive); the shipped URDF transmissions carry the same value.
GEAR_RATIO = 50.0
#: SRDF posture the touchdown IK of one step stays near (q = 0.85, -1.05, -0.2, -1.3 rad).
TOUCHDOWN_POSTURE = "touchdown"
#: [m] The least height of the swing foot in the touchdown posture.
SWING_FOOT_CLEARANCE = 0.02

# ---------------------------------------------------------------------------- integration
#: The integrator: scipy's "RK45" (Dormand-Prince 5(4), the paper's ode45) or "DOP853" (order 8).
METHOD = "RK45"
METHODS = ("RK45", "DOP853")
#: The robot's integration (the paper's ode45 settings): rtol, atol, max step [s].
RTOL = 1e-9
ATOL = 1e-9
MAX_STEP = 0.002
#: The SLIP's own integration when none is given (tight, no step limit).
SLIP_RTOL = 1e-10
SLIP_ATOL = 1e-10
#: Tighter tolerances for SLIP fixed points (so their residual is <= 1e-9).
GAIT_RTOL = 1e-12
GAIT_ATOL = 1e-12
#: Phase limits of the robot's simulation [s].
STANCE_TIME_LIMIT = 1.0
FLIGHT_TIME_LIMIT = 2.0
#: Condition number of diag(1/rho, 1) B' above which a stance ends (b_prime_ill_conditioned).
MAX_CONDITION = 1e6
#: [m] |rho - l0| within which a vanishing normal force is a take-off (the paper's one step).
TAKEOFF_TOLERANCE = 1e-5

# ---------------------------------------------------------------------------- the synchronization law
#: B' is taken as zero (no rank) when ||B'|| <= RANK_TOLERANCE * ||J|| ||M^-1 B||.
RANK_TOLERANCE = 1e-10
#: The closed-form pseudo-inverse is used while det(B' B'^T) >= GRAM_TOLERANCE trace(B' B'^T)^2.
GRAM_TOLERANCE = 1e-12
#: The stance law of one step: "paper" (the pseudo-inverse law), "qp" (the law as a QP within the
#: motors' bounds and the friction cone) or "dynamic-extension" (series springs).
LAW = "paper"
#: What the law does with the null space of B': "min-norm" (the paper's) or "minimax" (the
#: smallest largest motor torque, weighted by the motors' bounds).
ALLOCATION = "min-norm"
#: "minimax-planned": spline knots of the null-space shift over the stance, and the Nelder-Mead
#: iterations that plan it (each a closed-loop stance; measured on the paper's step, parallel
#: robot: 4 knots 67.48 N m in 12 s, 5 knots 67.40 in 20 s, 7 knots 66.83 in 50 s, against 67.52
#: instant by instant).
NULL_SPACE_KNOTS = 6
NULL_SPACE_ITERATIONS = 250
#: The ground's friction coefficient (the QP law keeps the ground force within its cone; inf: none).
FRICTION = float("inf")
#: The QP law's torque regularization, relative to B''s size (it only picks one u among equally
#: good ones where bounds bind).
QP_REGULARIZATION = 1e-6
#: [rad] The dynamic extension's motors start this far off their target theta*(0).
MOTOR_OFFSET = 0.0
#: Motor-side feedback of the series law (dynamic extension): natural frequency [rad/s], damping.
MOTOR_FREQUENCY = 500.0
MOTOR_DAMPING = 1.0

# ---------------------------------------------------------------------------- running
#: Steps of a run.
STEPS = 20
#: [m] A run's first apex this much higher at the same energy (0: none), and the fraction by which
#: the controller's hip mass is off from the robot's (0: an exact model).
PERTURB_APEX = 0.0
MODEL_ERROR = 0.0
#: Integration tolerance of a run (rtol = atol); the paper's one-step study keeps 1e-9.
RUN_TOLERANCE = 1e-8
#: [m] A run's take-off is accepted within this of l0 (a wrong model's CoM estimate is mm off).
RUN_TAKEOFF_TOLERANCE = 1e-2
#: Stance synchronization feedback of a run [rad/s] and its damping ratio (the paper's study runs
#: without: 0). An initial error falls to 40 % over one 45 ms stance; stiffer gains cost RK45 steps
#: (the stance's right-hand side evaluations grow about linearly: 188 at 0, 302 at 50, 578 at 150).
FEEDBACK_FREQUENCY = 60.0
FEEDBACK_DAMPING = 1.0
#: Flight shape feedback: natural frequency [rad/s] and damping ratio of the tracking error.
SHAPE_FREQUENCY = 60.0
SHAPE_DAMPING = 1.0
#: SRDF posture the running gait's touchdown posture is searched near (q = 0.3, -0.9, -0.6, -2.2).
RUN_POSTURE = "running"
#: [m/s] A landing foot slower than this lands without an impulse.
IMPACT_SPEED_TOLERANCE = 1e-6
#: [m] At the planned touchdown a landing foot this close to the ground has landed.
CONTACT_TOLERANCE = 1e-6
#: The motor whose shape coordinate's bump closes the flight's orientation ("auto": the robot's own,
#: :attr:`biped_slip.robot.model.Biped.orientation_motor`: "hip", or "swing_hip" with a torso).
ORIENTATION_MOTOR = "auto"
#: The landing leg's knee motor, whose bump folds the knee at mid-flight, and its fold [rad]
#: (negative flexes; the parallel robot at 7 m/s, 0.28 rad scuffs without it).
FOLD_MOTOR = "swing_knee"
SWING_FOLD = -0.3
#: [rad] the swing fold on a rough world (RunOptions.rough_swing_fold)
ROUGH_SWING_FOLD = -0.8
#: [rad] the swing fold of a series robot's link side: its links carry no rotor inertia, and at
#: the default gait the plain fold lets the landing foot scuff the ground mid-flight.
SERIES_SWING_FOLD = -0.5
#: A series robot's flight plan: the share of the flight after take-off (and before touchdown) over
#: which the correction that gives the link side its end jerks (the spring torques' rates) acts,
#: in (0, 0.5] (0.5: each end's correction over half the flight).
JERK_WINDOW_FRACTION = 0.5
#: [m/s] a series robot's SLIP: the leg speed over which a hysteresis changes the stiffness (the
#: default's 0.05 m/s makes the leg force turn within a fraction of a ms at the bottom of the
#: stance, which the springs' torques, a state, cannot follow).
SERIES_HYSTERESIS_SPEED = 0.5
#: [N m/rad] the series robot's spring stiffness in the terrain studies (every spring: ATRIAS-class;
#: the paper's knee springs differ and cannot swap legs at touchdown).
SERIES_STUDY_STIFFNESS = 3000.0
#: [s] a series robot's stance that starts off its law's spring torques (an impact, a push): how
#: long its motors take from where they are to the law's targets.
MOTOR_BLEND = 0.015
#: [rad] the deepest swing fold a rough world's flight plan deepens to, to close its orientation
ROUGH_FOLD_LIMIT = -2.0
#: Under motor limits, a flight plan whose predicted torques take more than this share of a bound
#: is reshaped, with at most this many Nelder-Mead iterations.
LIMIT_MARGIN = 0.98
#: [rad] the largest bump that closes a flight's orientation (a periodic flight's is 0.3; after a
#: blind 5 cm step down at 10 m/s the next flight needs 1.65)
MAX_ORIENTATION_BUMP = 3.0
PLAN_FIT_ITERATIONS = 150
#: [m/s] How fast a landing foot still above the ground after the planned touchdown is lowered.
LATE_DESCENT_SPEED = 0.1
#: [m/s] the largest change of the robot's speed a push may make (impulse / mass)
MAX_PUSH_SPEED = 20.0
#: the seed of a random ground (``run --ground-random``)
GROUND_SEED = 0
#: the terrain policy's share of the energy gap corrected per stance (1: all of it, within the bound)
ENERGY_GAIN = 1.0
#: the largest SLIP hysteresis the energy regulation uses (stiffness k (1 +- 0.3) in decompression)
MAX_HYSTERESIS = 0.3
#: [N m] the largest SLIP hip torque amplitude the terrain policy uses to bring H_G back
MAX_HIP_TORQUE = 5000.0
#: [s] a reaching leg's shape goes from its planned-touchdown state to the touchdown posture in this time
REACH_TRANSITION = 0.03
#: Gauss-Legendre nodes of the flight planner's orientation quadrature.
ORIENTATION_NODES = 48
#: When the landing foot is guided along the world path the plan predicts for it, judged at
#: :data:`GUIDE_FOOT_FROM` of the flight from the measured foot: "late" (when it is more than
#: :data:`GUIDE_FOOT_TOLERANCE` above that path, so it would land late), "off_path" (more than that
#: off it in any direction), "always", "never", or "auto" ("late" on the continuous engine,
#: "always" on a sampled one: :mod:`biped_slip.running.plan`).
GUIDE_FOOT = "auto"
GUIDE_FOOT_MODES = ("auto", "late", "off_path", "always", "never")
#: The landing leg's swings (:attr:`~biped_slip.running.options.RunOptions.swing`): "auto" is the
#: clearance swing on a rough world where the robot's gait has a stored shape flown by default,
#: else the fold.
SWINGS = ("auto", "fold", "clearance")
#: The energy regulation's hysteresis bound and the long leg's rest-decay margin that the clearance
#: swing takes where they are not given (its foot meets a blind 7 cm step up with the leg about 10 cm
#: long, and the impact costs 160 to 430 J: at 0.3 the parallel robot falls at step 3, and with the
#: fixed 10 ms decay the long leg unloads at once); the fold swing takes MAX_HYSTERESIS and 0 (the
#: fixed decay).
CLEARANCE_MAX_HYSTERESIS = 0.5
CLEARANCE_REST_DECAY_MARGIN = 1.5
#: The fraction of the flight where the landing foot is checked against its predicted path, and
#: from which it may be guided. With a 2 to 5 % lighter hip in the controller's model, 0.8 lands
#: the foot with 0.3 to 4.7 N s (median per step) against 1.2 to 5.4 N s at 0.6.
GUIDE_FOOT_FROM = 0.8
#: [m] How far off its predicted path the landing foot may be before it is guided. On an exact
#: model it is 1.2e-9 m off (the prediction's own error at rtol 1e-8); with a 2 % hip-mass error
#: about 0.8 mm, with 5 % 1.3 to 3.3 mm: the threshold sits between, orders from each.
GUIDE_FOOT_TOLERANCE = 1e-5
#: Integration tolerance of the robot's periodic-gait search (its residual is then <= 1e-8).
ROBOT_GAIT_TOLERANCE = 1e-11

# ---------------------------------------------------------------------------- the SLIP's stability map
#: Cells per axis, touchdown angles [rad], speeds [m/s] and leg stiffnesses [N/m] of ``gait-map``.
MAP_RESOLUTION = 30
#: The most cells per axis a map takes (its cells are held in memory and each is a fixed-point search).
MAP_MAX_RESOLUTION = 400
MAP_ANGLE_RANGE = (0.15, 0.45)
MAP_SPEED_RANGE = (3.0, 12.0)
MAP_STIFFNESS_RANGE = (20e3, 150e3)

# ---------------------------------------------------------------------------- playback
#: Playback speed (1 = real time) of the meshcat animation and of a GIF, and their frame rates [1/s].
MESHCAT_SPEED_FACTOR = 0.1
GIF_SPEED_FACTOR = 0.5
MESHCAT_FPS = 30.0
GIF_FPS = 25.0
#: The highest frame rate [1/s] playback takes (a browser draws at most about this many).
MAX_FPS = 120.0

# ---------------------------------------------------------------------------- studies and checks
#: The paper's motor: 50 kW and 36.3 kg are all the paper gives. The studies' motor is a DC motor
#: whose torque-speed line peaks at those 50 kW (stall torque x no-load speed / 4): the stall
#: torque [N m] is a stated assumption (the paper gives none; ATRIAS's datasheet was not at hand),
#: the no-load speed [rad/s] follows from it.
MOTOR_PEAK_POWER = 50e3
MOTOR_MASS = 36.3
MOTOR_STALL_TORQUE = 100.0
MOTOR_NO_LOAD_SPEED = 4 * MOTOR_PEAK_POWER / MOTOR_STALL_TORQUE
#: The speeds [m/s] of the paper's claim ("almost impossible ... to run with this speed using
#: available electric motors"): ``reproduce`` runs both variants there with the studies' motor.
CLAIM_SPEEDS = (4.0, 6.0, 8.0, 10.0)
#: Local worker processes of a design study.
STUDY_WORKERS = 2
#: Largest relative error Pinocchio may have against sympy and MuJoCo (``biped-slip check``), the
#: number of random states compared and their seed.
CHECK_TOLERANCE = 1e-9
CHECK_STATES = 50
CHECK_SEED = 0
#: [s] How long a sweep waits for another sweep that holds its file (0: it refuses at once), and how
#: long it tries to reach a Dask scheduler.
SWEEP_LOCK_TIMEOUT = 0.0
SCHEDULER_TIMEOUT = 20.0
#: What each case of a sweep simulates: "paper" (one step), "dynamic-extension" or "run".
SWEEP_CONTROLLER = "paper"


@dataclass(frozen=True)
class IntegrationOptions:
    """Options forwarded to ``solve_ivp``, for the SLIP and the robot alike.

    rtol, atol : relative and absolute tolerances.  max_step : largest step [s] (``inf``: none).
    method : "RK45" (the default, the paper's ode45) or "DOP853" (8th order: fewer, longer steps
    at a given tolerance, so fewer samples too).
    """

    rtol: float = RTOL
    atol: float = ATOL
    max_step: float = MAX_STEP
    method: str = METHOD

    def __post_init__(self):
        if self.method not in METHODS:
            raise ParameterError(f"option method = {self.method!r}: one of {', '.join(METHODS)}")
        for name, value in asdict(self).items():
            if name == "method":
                continue
            if not (
                isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 and not math.isnan(value)
            ):
                raise ParameterError(f"option {name} = {value!r}: it must be a number > 0")
            if name != "max_step" and not math.isfinite(value):
                raise ParameterError(f"option {name} = {value!r}: it must be finite")

    def ivp(self) -> dict:
        """The keyword arguments of ``solve_ivp``."""
        return {"method": self.method, "rtol": self.rtol, "atol": self.atol, "max_step": self.max_step}


#: Integration options of SLIP fixed points.
GAIT_OPTIONS = IntegrationOptions(rtol=GAIT_RTOL, atol=GAIT_ATOL, max_step=math.inf)

#: [Hz] the control rate of ``run --plant mujoco`` when none is given (ATRIAS and Cassie run their
#: controllers at 1 to 2 kHz).
CONTROL_RATE = 1000.0
#: [Hz] the highest control rate a sampled run takes (ticks of 50 us; MuJoCo's default step is 100 us).
MAX_CONTROL_RATE = 20e3
#: The plant a run drives: "pinocchio" (the project's engine) or "mujoco".
PLANT = "pinocchio"
