"""Every default of biped_slip in one place, and the one class of integration options.

The command line, :class:`~biped_slip.study.StudyConfig` and the functions all read these
constants; none retypes a number. Units are SI, angles in [rad].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .errors import ParameterError

#: Forward running speed of the default gait [m/s] (CONVENTIONS.md).
SPEED = 10.0
#: Touchdown angle of the default gait [rad] (CONVENTIONS.md; the paper gives no fixed point).
TOUCHDOWN_ANGLE = 0.33
#: Rotor inertia Ir [kg m^2] of every motor (ATRIAS); the shipped SRDFs carry the same value.
ROTOR_INERTIA = 1.5e-3
#: Gear ratio Kg (ATRIAS harmonic drive); the shipped URDF transmissions carry the same value.
GEAR_RATIO = 50.0
#: Gravity [m/s^2], along -y.
GRAVITY = 9.81
#: SLIP template (section IV): mass [kg], free leg length [m], leg stiffness [N/m].
SLIP_MASS = 80.0
SLIP_LEG_LENGTH = 0.69
SLIP_STIFFNESS = 100e3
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
#: Eigenvalue band around |lambda| = 1 inside which a gait is called "neutral".
NEUTRAL_TOLERANCE = 1e-3

# running: the landing foot's guidance (biped_slip.sim.running.RunOptions)
#: When the landing foot is guided along the world path the plan predicts for it, judged at
#: :data:`GUIDE_FOOT_FROM` of the flight from the measured foot: "late" (the default: when it is
#: more than :data:`~biped_slip.sim.running.GUIDE_FOOT_TOLERANCE` above that path, so it would
#: land late), "off_path" (more than that off it in any direction), "always" or "never".
GUIDE_FOOT = "late"
GUIDE_FOOT_MODES = ("late", "off_path", "always", "never")
#: The fraction of the flight where the landing foot is checked against its predicted path, and
#: from which it may be guided. With a 2 to 5 % lighter hip in the controller's model, 0.8 lands
#: the foot with 0.3 to 4.7 N s (median per step) against 1.2 to 5.4 N s at 0.6.
GUIDE_FOOT_FROM = 0.8


@dataclass(frozen=True)
class IntegrationOptions:
    """Options forwarded to ``solve_ivp(method="RK45")``, for the SLIP and the robot alike.

    rtol, atol : relative and absolute tolerances.  max_step : largest step [s] (``inf``: none).
    """

    rtol: float = RTOL
    atol: float = ATOL
    max_step: float = MAX_STEP

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not (
                isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 and not math.isnan(value)
            ):
                raise ParameterError(f"option {name} = {value!r}: it must be a number > 0")
            if name != "max_step" and not math.isfinite(value):
                raise ParameterError(f"option {name} = {value!r}: it must be finite")

    def ivp(self) -> dict:
        """The keyword arguments of ``solve_ivp``."""
        return {"method": "RK45", "rtol": self.rtol, "atol": self.atol, "max_step": self.max_step}


#: Integration options of SLIP fixed points.
GAIT_OPTIONS = IntegrationOptions(rtol=GAIT_RTOL, atol=GAIT_ATOL, max_step=math.inf)
