"""The typed summary of one step, and the quantities it is computed from.

One :class:`StepSummary` serves every step: the paper's single step (synchronized stance, motors
off in flight), the series robot's dynamic extension and a running step (planned flight,
touchdown, leg swap). A quantity that does not exist for a step (the planned flight time of an
unplanned flight, the friction needed when the stance ended at touchdown) is None, and null in
JSON, never NaN. Per-motor quantities are in the motors' order (``Result.robot["motors"]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..control.qp import at_bounds
from ..json_tools import plain
from ..robot.actuators import bounds_at
from ..sim.events import Event

#: Per-motor quantities: tuples, one value per motor.
_PER_MOTOR = (
    "peak_torque",
    "peak_joint_torque",
    "peak_power",
    "positive_work",
    "negative_work",
    "peak_torque_stance",
    "peak_power_stance",
    "peak_torque_flight",
    "peak_power_flight",
    "saturated_time",
    "saturated_time_stance",
    "saturated_time_flight",
    "over_speed_time",
)


@dataclass(frozen=True)
class StepSummary:
    """What one step did (SI units: s, m, rad, N m, W, J, N s; paper coordinates).

    Attributes
    ----------
    index : int
        The step's number in its run.
    law : str
        The stance law ("paper", "dynamic-extension", or a ControlLaw's class name).
    completed : bool
        The stance took off and the flight ended in a touchdown (or was not simulated).
    end : str
        "touchdown", "takeoff" (flight not simulated) or the event that ended the step.
    stance_end, flight_end : str
        The events that ended each phase (flight_end None: not simulated).
    stance_time, flight_time, planned_flight_time : float
        [s] the phases' durations and the plan's.
    slip_stance_time, slip_flight_time : float
        [s] the SLIP beside the robot's own phases.
    takeoff_time_difference : float
        [s] the absolute difference of the robot's and the SLIP's take-off times.
    sync_error_rho, sync_error_gamma : float
        [m], [rad] the largest abs(rho - l) and abs(gamma - alpha) in stance.
    q0, qd0 : tuple
        The touchdown posture [rad] and rates [rad/s] the step started from (link coordinates).
    peak_torque, peak_joint_torque, peak_power : tuple
        Per motor over the step: the largest abs(u) [N m], abs(Kg u) [N m] and abs(u omega) [W];
        ``peak_torque_stance``, ``peak_power_stance``, ``peak_torque_flight`` and
        ``peak_power_flight`` per phase.
    positive_work, negative_work : tuple
        [J] per motor over the step.
    min_normal_force_interior, peak_normal_force : float
        [N] in stance (the first and last samples left out of the minimum).
    friction_coefficient_needed : float
        max abs(F_x) / F_y where F_y exceeds 1 % of its peak: the friction the ground must offer
        away from touchdown and take-off.
    friction_ratio_peak : float
        max abs(F_x) / F_y over the whole stance (where F_y exceeds 1e-6 of its peak): the largest
        ratio the law used (the "qp" law keeps it within the friction coefficient).
    saturated_time, saturated_time_stance, saturated_time_flight : tuple
        [s] per motor, how long its torque was at a bound of its limits (within 1e-9 of it), over
        the step and per phase; from the samples (the integrator's steps, trapezoids of the
        indicator). Zeros for motors without limits.
    over_speed_time : tuple
        [s] per motor, how long its rotor turned faster than its ``max_speed``.
    null_space_shift : tuple
        [N m] "minimax-planned": the planned shift's knot values over the stance (None otherwise).
    foot_slip, penetration_peak, contact_force_peak : float
        A sampled run's (:mod:`biped_slip.plant`): how far the measured stance foot travelled [m],
        the deepest foot below the ground [m] and the largest normal contact force [N] (None
        elsewhere).
    stance_force_peak, landing_impact_peak : float
        A sampled run's [N]: the stance foot's largest normal force apart from its landing, and its
        landing's impact peak (the largest normal force in the impact window after the contact that
        began the stance: :data:`~biped_slip.plant.mujoco_world.IMPACT_WINDOW` on MuJoCo; None on
        the rigid contact of the project's engine, whose impact is an impulse, ``impulse`` [N s]).
    spring_deflection_peak : tuple
        [rad] per spring, in stance.
    spring_deflection_peak_flight : tuple
        [rad] per spring, in the flight that ends the step (empty without springs or flight).
    spring_energy_peak : float
        [J] in stance.
    spring_preload : tuple
        [N m] each spring's torque on its link at the step's touchdown.
    min_swing_clearance : float
        [m] the lowest swing foot in stance.
    angular_momentum_about_com, angular_momentum_change_in_stance : float
        [kg m^2/s] H_G at touchdown, and how far it moved in stance.
    torso_pitch_range : tuple
        [rad] (lowest, highest) torso pitch theta_T over the step, stance and flight (a robot
        with a torso; None for the others).
    torso_pitch_peak_error : float
        [rad] the largest abs(theta_T - its reference) in stance (a robot with a torso).
    apex_height : float
        [m] of the CoM in flight, above the ground under it at the apex.
    apex_speed : float
        [m/s] the CoM's horizontal speed in flight (at the apex).
    ground_height : float
        [m] the ground under the step's stance foot.
    touchdown_angle : float
        [rad] the angle the flight planned its landing at (a terrain policy's choice, or the gait's).
    slip_rest_length, slip_hysteresis, slip_hip_torque : float
        The stance's SLIP: its rest length [m] (l0, or the leg's length at a contact that came with
        the leg longer), its hysteresis (the energy regulation; 0: conservative) and its hip
        torque amplitude [N m] (the H_G regulation; 0: none).
    pushes_felt : tuple
        [N s] the pushes on the hip during the step (a push in stance ends the step's record).
    orientation_miss, plan_bump, swing_fold : float
        [rad] the flight plan's orientation miss, its largest bump and the swing fold it used.
    swing_shaped : bool
        the flight plan took the run's clearance swing (``RunOptions.swing``; None: no plan).
    min_trailing_foot_height : float
        [m] in flight.
    foot_path_offset, foot_path_deviation, foot_guided
        The landing foot's guidance: its offset (x, y) [m] from the predicted path, that offset's
        norm (None: not checked), whether it was guided.
    landing_foot_speed : float
        [m/s] before the touchdown.
    impulse, impulse_vector
        [N s] the touchdown impulse's norm and (x, y).
    kinetic_energy_lost, spring_energy_change : float
        [J] at touchdown.
    step_length, landing_foot_height : float
        [m] stance foot to landing foot, and the landing foot's height.
    events : tuple
        Every event of the step, times from its touchdown.
    rhs_evaluations : int
        Right-hand side evaluations of the integration.
    """

    index: int = 0
    law: str = "paper"
    completed: bool = False
    end: str = ""
    stance_end: str = ""
    stance_time: float = math.nan
    slip_stance_time: float | None = None
    takeoff_time_difference: float | None = None
    sync_error_rho: float = math.nan
    sync_error_gamma: float = math.nan
    q0: tuple = ()
    qd0: tuple = ()
    peak_torque: tuple = ()
    peak_joint_torque: tuple = ()
    peak_power: tuple = ()
    positive_work: tuple = ()
    negative_work: tuple = ()
    peak_torque_stance: tuple = ()
    peak_power_stance: tuple = ()
    peak_torque_flight: tuple | None = None
    peak_power_flight: tuple | None = None
    min_normal_force_interior: float | None = None
    peak_normal_force: float | None = None
    friction_coefficient_needed: float | None = None
    friction_ratio_peak: float | None = None
    saturated_time: tuple = ()
    saturated_time_stance: tuple = ()
    saturated_time_flight: tuple | None = None
    over_speed_time: tuple = ()
    null_space_shift: tuple | None = None
    foot_slip: float | None = None
    penetration_peak: float | None = None
    contact_force_peak: float | None = None
    stance_force_peak: float | None = None
    landing_impact_peak: float | None = None
    spring_deflection_peak: tuple = ()
    spring_deflection_peak_flight: tuple = ()
    spring_energy_peak: float | None = None
    spring_preload: tuple = ()
    min_swing_clearance: float | None = None
    angular_momentum_about_com: float | None = None
    angular_momentum_change_in_stance: float | None = None
    torso_pitch_range: tuple | None = None
    torso_pitch_peak_error: float | None = None
    flight_end: str | None = None
    flight_time: float | None = None
    slip_flight_time: float | None = None
    planned_flight_time: float | None = None
    apex_height: float | None = None
    apex_speed: float | None = None
    ground_height: float | None = None
    touchdown_angle: float | None = None
    slip_rest_length: float | None = None
    slip_hysteresis: float | None = None
    slip_hip_torque: float | None = None
    pushes_felt: tuple = ()
    orientation_miss: float | None = None
    plan_bump: float | None = None
    swing_fold: float | None = None
    swing_shaped: bool | None = None
    min_trailing_foot_height: float | None = None
    foot_path_offset: tuple | None = None
    foot_path_deviation: float | None = None
    foot_guided: bool = False
    landing_foot_speed: float | None = None
    impulse: float | None = None
    impulse_vector: tuple | None = None
    kinetic_energy_lost: float | None = None
    spring_energy_change: float | None = None
    step_length: float | None = None
    landing_foot_height: float | None = None
    events: tuple = ()
    rhs_evaluations: int = 0

    @property
    def sync_error(self) -> dict:
        """{"rho": [m], "gamma": [rad]}: the largest synchronization errors in stance."""
        return {"rho": self.sync_error_rho, "gamma": self.sync_error_gamma}

    @property
    def largest_sync_error(self) -> float:
        """max(sync error rho [m], gamma [rad]): one number for tables and sweeps."""
        return max(self.sync_error_rho, self.sync_error_gamma)

    def event_time(self, name: str) -> float | None:
        """[s] of the first event ``name``, or None."""
        return next((e.time for e in self.events if e.name == name), None)

    def to_dict(self) -> dict:
        """JSON: every field (``sync_error`` as {rho, gamma}, events as objects), NaN as null."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "events":
                value = [{"name": e.name, "time": e.time, "phase": e.phase} for e in value]
            out[f.name] = value
        del out["sync_error_rho"], out["sync_error_gamma"]
        out["sync_error"] = self.sync_error
        return plain(out)

    @classmethod
    def from_dict(cls, d: dict) -> "StepSummary":
        """The summary :meth:`to_dict` wrote (a saved result read back)."""
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names}
        kw["sync_error_rho"] = (d.get("sync_error") or {}).get("rho", math.nan)
        kw["sync_error_gamma"] = (d.get("sync_error") or {}).get("gamma", math.nan)
        kw["events"] = tuple(Event(**e) for e in d.get("events", ()))
        for k, v in list(kw.items()):
            if isinstance(v, list):
                kw[k] = tuple(v)
            elif v is None and k in ("sync_error_rho", "sync_error_gamma", "stance_time"):
                kw[k] = math.nan
        return cls(**kw)


def per_motor(values) -> tuple:
    """A per-motor array as a tuple of floats."""
    return tuple(float(x) for x in np.asarray(values, float))


def peaks(u: np.ndarray, power: np.ndarray):
    """(peak abs(u), peak abs(power)) per motor over samples (N, nu); None for no samples."""
    if not len(u):
        return None, None
    return per_motor(np.max(np.abs(u), axis=0)), per_motor(np.max(np.abs(power), axis=0))


def work(t: np.ndarray, power: np.ndarray):
    """(positive, negative) motor work [J] per motor: trapezoids of the clipped power over ``t``."""
    if t.size < 2:
        zero = np.zeros(power.shape[1] if power.ndim == 2 else 0)
        return zero, zero
    return (
        np.trapezoid(np.clip(power, 0, None), t, axis=0),
        np.trapezoid(np.clip(power, None, 0), t, axis=0),
    )


def _ratio_peak(grf: np.ndarray, fraction: float) -> float | None:
    fy = grf[:, 1]
    loaded = fy > fraction * np.max(fy)
    return float(np.max(np.abs(grf[loaded, 0]) / fy[loaded])) if np.any(loaded) else None


def normal_force_quantities(grf: np.ndarray) -> dict:
    """The stance's normal-force and friction quantities from its ground forces (N, 2) [N]."""
    fy = grf[:, 1]
    return {
        "min_normal_force_interior": float(np.min(fy[1:-1])) if fy.size > 2 else None,
        "peak_normal_force": float(np.max(fy)),
        "friction_coefficient_needed": _ratio_peak(grf, 0.01),
        "friction_ratio_peak": _ratio_peak(grf, 1e-6),
    }


def limit_quantities(limits, t: np.ndarray, u: np.ndarray, omega: np.ndarray, phase: str) -> dict:
    """Per motor, the time [s] at a torque bound (``saturated_time_<phase>``) and, over the
    samples ``t`` (N,) with torques ``u`` and rotor speeds ``omega`` (N, nu), the time above the
    speed bound (``over_speed_time_<phase>``): trapezoids of the indicators."""
    nu = u.shape[1] if u.ndim == 2 else 0
    if not limits or t.size < 2 or not any(lim.limited for lim in limits):
        zero = (0.0,) * nu
        return {f"saturated_time_{phase}": zero, f"over_speed_time_{phase}": zero}
    at = np.array([at_bounds(ui, *bounds_at(limits, wi)) for ui, wi in zip(u.tolist(), omega.tolist())], float)
    fast = (np.abs(omega) > np.array([lim.max_speed for lim in limits])).astype(float)
    return {
        f"saturated_time_{phase}": per_motor(np.trapezoid(at, t, axis=0)),
        f"over_speed_time_{phase}": per_motor(np.trapezoid(fast, t, axis=0)),
    }
