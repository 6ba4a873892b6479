"""One running step of the synchronized robot beside the SLIP (section IV, Fig. 3a).

* **Stance**: robot (Pinocchio stance model, u from the synchronization law) and SLIP in one
  state vector, integrated by ``solve_ivp(method="RK45")`` from the same CoM state, until the
  robot's normal ground force m (a_c + g) . y reaches zero (take-off). Other terminal events,
  reported by name: the swing foot touches the ground, a knee hyperextends, B' becomes
  ill-conditioned, the normal force vanishes before the SLIP leg unloads.
* **Flight**: robot (floating-base model, zero motor torque, springs acting) and the ballistic
  SLIP side by side, until the robot's swing foot reaches the ground; the SLIP touches down
  at its touchdown angle (continued alone if the robot lands first).

Stance and flight are separate functions (:func:`simulate_stance`, :func:`simulate_flight`);
:func:`simulate_step` chains them. Results come as :class:`StepResult`, saved to ``.npz`` and
CSV and reloaded with :func:`load_result`.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .errors import OutputError, ParameterError
from .gait import PeriodicGait, find_periodic_gait
from .initial_state import InitialStateOptions, initial_state
from .model import MOTOR_NAMES, Biped, ground_force
from .slip import SlipParams, polar_to_cartesian, stance_accelerations
from .slip import simulate_flight as slip_flight
from .synchronization import SyncTerms, biped_law

#: Names of the events a step can report.
EVENTS = {
    "takeoff": "the robot's normal ground force reached zero as the SLIP leg unloaded",
    "slip_takeoff": "the SLIP leg reached its free length (l = l0, l_dot > 0)",
    "normal_force_negative": "the robot's normal ground force reached zero before the SLIP leg unloaded",
    "swing_foot_scuff": "the swing foot touched the ground during stance",
    "stance_knee_hyperextension": "the stance knee extended past straight (q2 > 0)",
    "swing_knee_hyperextension": "the swing knee extended past straight (q4 > 0)",
    "b_prime_ill_conditioned": "B' became ill-conditioned (condition number above the limit)",
    "non_finite_state": "the state or its derivative became non-finite",
    "stance_time_limit": "stance did not end within the time limit",
    "robot_touchdown": "the robot's swing foot reached the ground (end of flight)",
    "slip_touchdown": "the SLIP leg, at its touchdown angle, reached the ground",
    "stance_foot_below_ground": "the robot's trailing foot dipped 1 mm below the ground in flight",
    "flight_time_limit": "the robot did not touch down within the time limit",
}
STANCE_END_OK = ("takeoff",)


@dataclass(frozen=True)
class SimulationOptions:
    """Integration and event options (SI units). Defaults: the paper's ode45 settings.

    rtol, atol, max_step [s] : forwarded to ``solve_ivp(method="RK45")``.
    stance_time_limit, flight_time_limit [s] : phase time limits.
    max_condition : B' condition number (rows scaled to rad/s^2) above which stance stops.
    takeoff_tolerance [m] : |rho - l0| within which a vanishing normal force is a take-off.
    """

    rtol: float = 1e-9
    atol: float = 1e-9
    max_step: float = 0.002
    stance_time_limit: float = 1.0
    flight_time_limit: float = 2.0
    max_condition: float = 1e6
    takeoff_tolerance: float = 1e-5

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"simulation option {name} = {value}: it must be finite and > 0")

    def ivp(self) -> dict:
        return {"method": "RK45", "rtol": self.rtol, "atol": self.atol, "max_step": self.max_step}


@dataclass(frozen=True)
class Event:
    name: str
    time: float  # [s] from touchdown
    phase: str  # "stance" or "flight"

    @property
    def description(self) -> str:
        return EVENTS[self.name]


def _event(fun, terminal, direction):
    fun.terminal, fun.direction = terminal, direction
    return fun


# ---------------------------------------------------------------------------- stance
class StanceSystem:
    """Robot + SLIP stance right-hand side; the law's results are cached per state.

    ``control(biped, q, v, slip) -> SyncTerms`` replaces the paper's law (default: a
    :class:`~biped_slip.synchronization.SynchronizationLaw` evaluated in place).
    """

    def __init__(self, biped: Biped, slip: SlipParams, options: SimulationOptions,
                 control: Callable | None = None):
        self.biped, self.slip, self.options = biped, slip, options
        self.n = biped.n
        self.control = control
        self.law = biped_law(biped, slip) if control is None else None
        self._key = None
        self._cache = None
        self._foot = biped.frame_id("swing_foot")
        self._knee = biped.model.joints[biped.model.getJointId("stance_knee")].idx_q
        self._swing_knee = biped.model.joints[biped.model.getJointId("swing_knee")].idx_q
        self._foot_height = None
        self.nfev = 0

    def evaluate(self, y):
        """(qdd, source of com_acceleration and condition) at state ``y`` (cached per state)."""
        key = y.tobytes()
        if key != self._key:
            n = self.n
            q, v = y[:n], y[n:2 * n]
            if self.law is not None:
                self._cache = (self.law(q, v), self.law)  # acceleration and condition: on demand
            else:
                t = self.control(self.biped, q, v, self.slip)
                self._cache = (t.qdd, t)
            self._key, self._foot_height = key, None
        return self._cache

    def normal_force(self, y) -> float:
        """Normal ground force [N] on the robot, m (a_c + g) . y (for the event; not in the hot loop)."""
        return float(ground_force(self.biped.total_mass, self.evaluate(y)[1].com_acceleration)[1])

    def swing_foot_height(self, y) -> float:
        """Height [m] of the swing foot D; the law's last kinematics are at this state."""
        self.evaluate(y)
        if self._foot_height is None:
            pin.updateFramePlacement(self.biped.model, self.biped.data, self._foot)
            self._foot_height = float(self.biped.data.oMf[self._foot].translation[1])
        return self._foot_height

    def terms(self, y) -> SyncTerms:
        """Every intermediate term of the law at ``y`` (for outputs, not the hot path)."""
        n = self.n
        if self.law is not None:
            self._key = None
            self.law(y[:n], y[n:2 * n])
            return self.law.terms()
        return self.control(self.biped, y[:n], y[n:2 * n], self.slip)

    def rhs(self, t, y):
        self.nfev += 1
        n = self.n
        if not math.isfinite(y.sum()):  # NaN and inf propagate through the sum
            return np.full_like(y, np.nan)
        qdd = self.evaluate(y)[0]
        l, a, ld, ad = y[2 * n:].tolist()
        out = np.empty_like(y)
        out[:n] = y[n:2 * n]
        out[n:2 * n] = qdd
        out[2 * n], out[2 * n + 1] = ld, ad
        out[2 * n + 2], out[2 * n + 3] = stance_accelerations(self.slip, l, a, ld, ad)
        return out

    def events(self):
        n, l0, cmax = self.n, self.slip.leg_length, self.options.max_condition
        return [
            _event(lambda t, y: self.normal_force(y), True, -1.0),
            _event(lambda t, y: y[2 * n] - l0, False, 1.0),  # slip take-off
            _event(lambda t, y: self.swing_foot_height(y), True, -1.0),
            _event(lambda t, y: y[self._knee], True, -1.0),  # stance knee: pin angle = -q2
            _event(lambda t, y: -y[self._swing_knee], True, -1.0),  # swing knee: -q4
            _event(lambda t, y: math.log(cmax) - math.log(max(self.evaluate(y)[1].condition, 1e-300)), True, -1.0),
        ]


_STANCE_EVENT_NAMES = ("takeoff", "slip_takeoff", "swing_foot_scuff", "stance_knee_hyperextension",
                       "swing_knee_hyperextension", "b_prime_ill_conditioned")


@dataclass
class StanceSolution:
    t: np.ndarray
    y: np.ndarray  # (2n + 4, N)
    events: list
    end: str
    ode: object
    slip_takeoff_state: np.ndarray | None
    slip_takeoff_time: float | None
    nfev: int


def simulate_stance(biped: Biped, q0, qd0, slip_state0, slip: SlipParams,
                    options: SimulationOptions = SimulationOptions(), control: Callable | None = None) -> StanceSolution:
    """Integrate the synchronized stance from the robot state (q0, qd0) (paper coordinates)
    and the SLIP state [l, alpha, l_dot, alpha_dot].

    Raises
    ------
    SynchronizationImpossible : from the law at the initial state (series variant).
    """
    system = StanceSystem(biped, slip, options, control)
    q, v = biped.to_pinocchio(q0, qd0)
    y0 = np.concatenate([q, v, np.asarray(slip_state0, float)])
    system.evaluate(y0)  # raises SynchronizationImpossible before integrating
    # a terminal condition already violated at touchdown is an event at t = 0
    events_fns = system.events()
    for i, (name, ev) in enumerate(zip(_STANCE_EVENT_NAMES, events_fns)):
        if ev.terminal and i != 0 and ev(0.0, y0) < 0:
            ode = type("Ode", (), {"t": np.array([0.0]), "y": y0[:, None], "status": 1, "message": name})()
            return StanceSolution(np.array([0.0]), y0[:, None], [Event(name, 0.0, "stance")], name, ode,
                                  None, None, system.nfev)
    sol = solve_ivp(system.rhs, (0.0, options.stance_time_limit), y0, events=events_fns, **options.ivp())
    events = []
    for name, times in zip(_STANCE_EVENT_NAMES, sol.t_events):
        for t in times:
            events.append(Event(name, float(t), "stance"))
    slip_state = sol.y_events[1][0][2 * biped.n:] if len(sol.t_events[1]) else None
    slip_time = float(sol.t_events[1][0]) if len(sol.t_events[1]) else None
    end = None
    if sol.status == 1:
        terminal = [e for e in events if e.name != "slip_takeoff"]
        last = max(terminal, key=lambda e: e.time)
        end = last.name
        if end == "takeoff":
            rho = system.terms(sol.y[:, -1]).polar.rho
            if abs(rho - slip.leg_length) > options.takeoff_tolerance:
                end = "normal_force_negative"
                events = [Event(end, e.time, e.phase) if e is last else e for e in events]
    elif sol.status == 0:
        end = "stance_time_limit"
        events.append(Event(end, float(sol.t[-1]), "stance"))
    else:
        end = "non_finite_state"
        events.append(Event(end, float(sol.t[-1]), "stance"))
    if slip_state is None and end == "takeoff":
        # the robot took off a hair before the SLIP: finish the SLIP's stance alone
        from .slip import IntegrationOptions, simulate_stance as slip_stance

        rest = slip_stance(slip, sol.y[2 * biped.n:, -1], IntegrationOptions(options.rtol, options.atol, options.max_step))
        slip_state, slip_time = rest.takeoff, float(sol.t[-1] + rest.duration)
        events.append(Event("slip_takeoff", slip_time, "stance"))
    events.sort(key=lambda e: e.time)
    return StanceSolution(sol.t, sol.y, events, end, sol, slip_state, slip_time, system.nfev)


# ---------------------------------------------------------------------------- flight
class FlightSystem:
    """Robot (floating base, u = 0) + ballistic SLIP flight right-hand side.

    State: [x_A, y_A, q (n), xd_A, yd_A, qd (n), x_slip, y_slip, vx_slip, vy_slip], paper coordinates.
    """

    def __init__(self, biped: Biped, slip: SlipParams):
        self.biped, self.slip = biped, slip
        self.n = biped.n
        self.m = biped.n + 2
        self._foot = biped.frame_id("swing_foot", flight=True)
        self.nfev = 0

    def pin_state(self, y):
        m = self.m
        return self.biped.flight_to_pinocchio(y[0:2], y[m:m + 2], y[2:m], y[m + 2:2 * m])

    def rhs(self, t, y):
        self.nfev += 1
        b, n, m = self.biped, self.n, self.m
        q, v = self.pin_state(y)
        a = pin.aba(b.flight_model, b.flight_data, q, v, b.flight_springs.torque(q))
        c, s = q[2], q[3]
        al = a[:2] + v[2] * np.array([-v[1], v[0]])
        acc_stance = np.empty(n)
        acc_stance[b._root_index] = a[2]
        acc_stance[b._stance_joint_of_flight] = a[b._flight_joint_v]
        out = np.empty_like(y)
        out[:m] = y[m:2 * m]
        out[m:m + 2] = (c * al[0] - s * al[1], s * al[0] + c * al[1])
        out[m + 2:2 * m] = b.T_inv @ acc_stance
        out[2 * m:] = (y[2 * m + 2], y[2 * m + 3], 0.0, -self.slip.gravity)
        return out

    def swing_foot(self, y):
        q, _ = self.pin_state(y)
        pin.framesForwardKinematics(self.biped.flight_model, self.biped.flight_data, q)
        return self.biped.flight_data.oMf[self._foot].translation[:2].copy()

    def events(self, touchdown_angle):
        h = self.slip.leg_length * math.cos(touchdown_angle)
        return [
            _event(lambda t, y: self.swing_foot(y)[1], True, -1.0),
            _event(lambda t, y: y[2 * self.m + 1] - h, False, -1.0),
            _event(lambda t, y: y[1] + 1e-3, False, -1.0),
        ]


_FLIGHT_EVENT_NAMES = ("robot_touchdown", "slip_touchdown", "stance_foot_below_ground")


@dataclass
class FlightSolution:
    t: np.ndarray
    y: np.ndarray
    events: list
    end: str
    ode: object
    slip_t: np.ndarray  # SLIP flight trajectory on its own time base, until its touchdown
    slip_y: np.ndarray  # (4, K): x, y, vx, vy
    nfev: int


def simulate_flight(biped: Biped, q, qd, foot_xy, foot_xy_dot, slip_com_state, slip: SlipParams,
                    touchdown_angle: float, options: SimulationOptions = SimulationOptions(),
                    t0: float = 0.0) -> FlightSolution:
    """Integrate the flight: robot from (q, qd) paper coordinates with foot A at ``foot_xy``
    [m] moving at ``foot_xy_dot`` [m/s]; SLIP CoM from [x, y, vx, vy]; times from ``t0`` [s]."""
    system = FlightSystem(biped, slip)
    y0 = np.concatenate([foot_xy, q, foot_xy_dot, qd, slip_com_state])
    sol = solve_ivp(system.rhs, (t0, t0 + options.flight_time_limit), y0,
                    events=system.events(touchdown_angle), **options.ivp())
    events = [Event(name, float(t), "flight") for name, times in zip(_FLIGHT_EVENT_NAMES, sol.t_events)
              for t in times]
    end = "robot_touchdown" if sol.status == 1 else ("flight_time_limit" if sol.status == 0 else "non_finite_state")
    if end != "robot_touchdown":
        events.append(Event(end, float(sol.t[-1]), "flight"))
    m = biped.n + 2
    slip_rows = sol.y[2 * m:]
    if len(sol.t_events[1]):
        t_td = sol.t_events[1][0]
        keep = sol.t < t_td
        slip_t = np.append(sol.t[keep], t_td)
        slip_y = np.column_stack([slip_rows[:, keep], sol.y_events[1][0][2 * m:]])
    else:
        from .slip import IntegrationOptions

        t_rest, y_rest, _ = slip_flight(slip, slip_rows[:, -1], touchdown_angle,
                                        IntegrationOptions(options.rtol, options.atol, options.max_step))
        slip_t = np.concatenate([sol.t, sol.t[-1] + t_rest[1:]])
        slip_y = np.column_stack([slip_rows, y_rest[:, 1:]])
        events.append(Event("slip_touchdown", float(slip_t[-1]), "flight"))
    events.sort(key=lambda e: e.time)
    return FlightSolution(sol.t, sol.y, events, end, sol, slip_t, slip_y, system.nfev)


# ---------------------------------------------------------------------------- results
_ARRAYS = ("t", "q", "qd", "u", "joint_torque", "motor_power", "grf", "com", "com_velocity", "rho", "gamma",
           "slip_state", "t_flight", "q_flight", "qd_flight", "foot_flight", "com_flight",
           "slip_t", "slip", "q0", "qd0")


@dataclass
class StepResult:
    """One running step (touchdown -> stance -> take-off -> flight -> touchdown).

    Stance time series (N samples at the solver's steps), paper coordinates, SI units:
    ``t`` [s], ``q`` (N, n) [rad], ``qd`` (N, n) [rad/s], ``u`` (N, 3) motor torques [N m],
    ``joint_torque`` = Kg u [N m], ``motor_power`` (N, 3) [W], ``grf`` (N, 2) ground force on
    the robot [N], ``com`` / ``com_velocity`` (N, 2) relative to the stance foot, ``rho`` [m],
    ``gamma`` [rad], ``slip_state`` (N, 4) SLIP [l, alpha, l_dot, alpha_dot] at the same times.
    Flight: ``t_flight`` (K,), ``q_flight``, ``qd_flight``, ``foot_flight`` (K, 2) foot A,
    ``com_flight`` (K, 2). SLIP CoM over the whole step on its own time base: ``slip_t`` (M,),
    ``slip`` (M, 4) = x, y, vx, vy.
    """

    variant: str
    rotor_inertia: float
    gear_ratio: float
    gait: dict
    options: dict
    events: list
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    joint_torque: np.ndarray
    motor_power: np.ndarray
    grf: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    rho: np.ndarray
    gamma: np.ndarray
    slip_state: np.ndarray
    t_flight: np.ndarray
    q_flight: np.ndarray
    qd_flight: np.ndarray
    foot_flight: np.ndarray
    com_flight: np.ndarray
    slip_t: np.ndarray
    slip: np.ndarray
    q0: np.ndarray
    qd0: np.ndarray
    stance_end: str = "takeoff"
    flight_end: str = "robot_touchdown"
    nfev: int = 0
    stance_ode: object = field(default=None, repr=False)
    flight_ode: object = field(default=None, repr=False)

    def event_time(self, name: str) -> float | None:
        for e in self.events:
            if e.name == name:
                return e.time
        return None

    @property
    def stance_time(self) -> float:
        return float(self.t[-1])

    def summary(self) -> dict:
        """Stance time, synchronization error, peak torque/power and work per motor, events.

        JSON-ready: a quantity that does not exist for this step (for example the friction
        needed when the stance ended at touchdown) is None, never NaN.
        """
        return _finite_or_none(self._summary())

    def _summary(self) -> dict:
        sync_rho = float(np.max(np.abs(self.rho - self.slip_state[:, 0])))
        sync_gamma = float(np.max(np.abs(self.gamma - self.slip_state[:, 1])))
        p = self.motor_power
        pos = np.trapezoid(np.clip(p, 0, None), self.t, axis=0)
        neg = np.trapezoid(np.clip(p, None, 0), self.t, axis=0)
        fy = self.grf[:, 1]
        loaded = fy > 0.01 * np.max(fy)
        mu = float(np.max(np.abs(self.grf[loaded, 0]) / fy[loaded])) if np.any(loaded) else float("nan")
        slip_to = self.event_time("slip_takeoff")
        robot_td = self.event_time("robot_touchdown")
        slip_td = self.event_time("slip_touchdown")
        return {
            "variant": self.variant,
            "synchronizable": True,
            "rotor_inertia": self.rotor_inertia,
            "gear_ratio": self.gear_ratio,
            "speed": self.gait.get("speed"),
            "touchdown_angle": self.gait.get("touchdown_angle"),
            "stance_end": self.stance_end,
            "stance_time": self.stance_time,
            "slip_stance_time": slip_to,
            "takeoff_time_difference": abs(self.stance_time - slip_to) if slip_to is not None else None,
            "sync_error": {"rho": sync_rho, "gamma": sync_gamma},
            "peak_torque": [float(x) for x in np.max(np.abs(self.u), axis=0)],
            "peak_joint_torque": [float(x) for x in np.max(np.abs(self.joint_torque), axis=0)],
            "peak_power": [float(x) for x in np.max(np.abs(p), axis=0)],
            "positive_work": [float(x) for x in pos],
            "negative_work": [float(x) for x in neg],
            "motors": list(MOTOR_NAMES),
            "min_normal_force_interior": float(np.min(fy[1:-1])) if fy.size > 2 else float("nan"),
            "peak_normal_force": float(np.max(fy)),
            "friction_coefficient_needed": mu,
            "flight_end": self.flight_end,
            "flight_time": (robot_td - self.stance_time) if robot_td is not None else None,
            "slip_flight_time": (slip_td - slip_to) if (slip_td is not None and slip_to is not None) else None,
            "q0": [float(x) for x in self.q0[:4]],
            "qd0": [float(x) for x in self.qd0[:4]],
            "events": [{"name": e.name, "time": e.time, "phase": e.phase} for e in self.events],
            "rhs_evaluations": self.nfev,
        }

    # -- saving and loading
    def arrays(self) -> dict:
        return {k: np.asarray(getattr(self, k)) for k in _ARRAYS}

    def save_npz(self, path) -> Path:
        """Save every array plus the metadata (JSON) to ``path`` (.npz); reload with :func:`load_result`."""
        path = Path(path)
        meta = {"variant": self.variant, "rotor_inertia": self.rotor_inertia, "gear_ratio": self.gear_ratio,
                "gait": self.gait, "options": self.options, "stance_end": self.stance_end,
                "flight_end": self.flight_end, "nfev": self.nfev,
                "events": [asdict(e) for e in self.events]}
        phase = np.concatenate([np.zeros(self.t.size), np.ones(self.t_flight.size)])
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(path, meta=json.dumps(meta), phase=phase, **self.arrays())
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
        return path

    def save_csv(self, folder, stem: str = "step") -> tuple[Path, Path]:
        """Write ``<stem>_stance.csv`` and ``<stem>_flight.csv`` (one row per sample, SI units)."""
        folder = Path(folder)
        n = self.q.shape[1]
        qn = [f"q{i + 1}_rad" for i in range(n)]
        qdn = [f"qd{i + 1}_rad_s" for i in range(n)]
        stance_header = (["t_s"] + qn + qdn + [f"u{i + 1}_Nm" for i in range(3)]
                         + [f"power{i + 1}_W" for i in range(3)] + ["grf_x_N", "grf_y_N", "com_x_m", "com_y_m",
                                                                   "rho_m", "gamma_rad", "slip_l_m", "slip_alpha_rad",
                                                                   "slip_l_dot_m_s", "slip_alpha_dot_rad_s"])
        stance = np.column_stack([self.t, self.q, self.qd, self.u, self.motor_power, self.grf, self.com,
                                  self.rho, self.gamma, self.slip_state])
        flight_header = ["t_s", "foot_x_m", "foot_y_m"] + qn + qdn + ["com_x_m", "com_y_m"]
        flight = np.column_stack([self.t_flight, self.foot_flight, self.q_flight, self.qd_flight, self.com_flight])
        paths = (folder / f"{stem}_stance.csv", folder / f"{stem}_flight.csv")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for p, header, data in zip(paths, (stance_header, flight_header), (stance, flight)):
                with open(p, "w", newline="") as fh:
                    w = csv.writer(fh)
                    w.writerow(header)
                    w.writerows(data.tolist())
        except OSError as exc:
            raise OutputError(f"cannot write CSV into {folder}: {exc.strerror or exc}") from None
        return paths


def _finite_or_none(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite_or_none(v) for v in obj]
    return obj


def load_result(path) -> StepResult:
    """Reload a :class:`StepResult` saved by :meth:`StepResult.save_npz`."""
    path = Path(path)
    if not path.is_file():
        raise OutputError(f"no result file {path}")
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arrays = {k: z[k] for k in _ARRAYS}
    events = [Event(**e) for e in meta.pop("events")]
    return StepResult(events=events, **meta, **arrays)


# ---------------------------------------------------------------------------- the step
def _stance_outputs(biped: Biped, slip: SlipParams, stance: StanceSolution, options, control):
    system = StanceSystem(biped, slip, options, control)
    n = biped.n
    N = stance.t.size
    u = np.empty((N, 3))
    grf = np.empty((N, 2))
    com = np.empty((N, 2))
    comv = np.empty((N, 2))
    rho = np.empty(N)
    gamma = np.empty(N)
    power = np.empty((N, 3))
    q_pap = np.empty((N, n))
    qd_pap = np.empty((N, n))
    for i in range(N):
        y = stance.y[:, i]
        terms = system.terms(y)
        u[i], grf[i] = terms.u, ground_force(biped.total_mass, terms.com_acceleration)
        com[i], comv[i] = terms.polar.com, terms.polar.com_velocity
        rho[i], gamma[i] = terms.polar.rho, terms.polar.gamma
        v = y[n:2 * n]
        power[i] = terms.u * (biped.B.T @ v)  # u_i times its rotor speed Kg * (relative rate)
        q_pap[i], qd_pap[i] = biped.to_paper(y[:n], v)
    return dict(t=stance.t, q=q_pap, qd=qd_pap, u=u, joint_torque=u * biped.gear_ratio, motor_power=power,
                grf=grf, com=com, com_velocity=comv, rho=rho, gamma=gamma, slip_state=stance.y[2 * n:].T.copy())


def simulate_step(biped: Biped, gait: PeriodicGait | None = None, q0=None,
                  options: SimulationOptions = SimulationOptions(),
                  initial: InitialStateOptions = InitialStateOptions(),
                  control: Callable | None = None, with_flight: bool = True) -> StepResult:
    """Simulate one running step of ``biped`` synchronized with the SLIP gait ``gait``.

    Parameters
    ----------
    gait : the periodic SLIP gait (default: :func:`find_periodic_gait` at 10 m/s, 0.33 rad).
    q0 : explicit touchdown posture (paper coordinates) instead of the IK; the SLIP then starts
        from the robot's own CoM position, with the gait's CoM velocity.
    control : ``control(biped, q, v, slip) -> SyncTerms``; default the paper's law.
    with_flight : also simulate the flight phase.

    Raises
    ------
    SynchronizationImpossible : series variant (B' = 0).
    UnreachableError : no posture reaches the SLIP's CoM at touchdown.
    """
    gait = gait or find_periodic_gait()
    slip = gait.params
    slip_td = np.array([slip.leg_length, *gait.section_state])
    explicit_q0 = q0 is not None
    q0, qd0 = initial_state(biped, slip_td, slip, q0, initial)
    if explicit_q0:
        # the SLIP starts from the robot's own CoM state, so both start together
        from .com_polar import com_polar

        qp, vp = biped.to_pinocchio(q0, qd0)
        p = com_polar(biped.model, biped.data, qp, vp)
        slip_td = np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])
    stance = simulate_stance(biped, q0, qd0, slip_td, slip, options, control)
    out = _stance_outputs(biped, slip, stance, options, control)
    n = biped.n
    events = list(stance.events)
    slip_stance_t = stance.t[stance.t <= (stance.slip_takeoff_time or stance.t[-1])]
    slip_stance_xy = np.array([polar_to_cartesian(*x) for x in stance.y[2 * n:, :slip_stance_t.size].T])
    empty2 = np.zeros((0, 2))
    flight = dict(t_flight=np.zeros(0), q_flight=np.zeros((0, n)), qd_flight=np.zeros((0, n)),
                  foot_flight=empty2, com_flight=empty2)
    slip_t, slip_xy = slip_stance_t, slip_stance_xy
    flight_end, nfev, flight_ode = "not_simulated", stance.nfev, None
    if with_flight and stance.end == "takeoff":
        qf, qdf = out["q"][-1], out["qd"][-1]
        slip_to = polar_to_cartesian(*stance.slip_takeoff_state)
        # the SLIP's flight starts at its own take-off; bring it to the robot's take-off time
        dt = stance.t[-1] - stance.slip_takeoff_time
        slip_c = np.array([slip_to[0] + slip_to[2] * dt, slip_to[1] + slip_to[3] * dt - 0.5 * slip.gravity * dt * dt,
                           slip_to[2], slip_to[3] - slip.gravity * dt])
        fl = simulate_flight(biped, qf, qdf, np.zeros(2), np.zeros(2), slip_c, slip, gait.touchdown_angle,
                             options, t0=float(stance.t[-1]))
        m = n + 2
        system = FlightSystem(biped, slip)
        com_f = np.empty((fl.t.size, 2))
        for i in range(fl.t.size):
            qp, _ = system.pin_state(fl.y[:, i])
            com_f[i] = pin.centerOfMass(biped.flight_model, biped.flight_data, qp)[:2]
        flight = dict(t_flight=fl.t, q_flight=fl.y[2:m].T.copy(), qd_flight=fl.y[m + 2:2 * m].T.copy(),
                      foot_flight=fl.y[0:2].T.copy(), com_flight=com_f)
        slip_t = np.concatenate([slip_stance_t, fl.slip_t[1:]])
        slip_xy = np.vstack([slip_stance_xy, fl.slip_y[:, 1:].T])
        events += fl.events
        flight_end, nfev, flight_ode = fl.end, nfev + fl.nfev, fl.ode
    events.sort(key=lambda e: e.time)
    return StepResult(
        variant=biped.variant, rotor_inertia=biped.rotor_inertia, gear_ratio=biped.gear_ratio,
        gait=gait.to_dict(), options=asdict(options), events=events, slip_t=slip_t, slip=slip_xy,
        q0=q0, qd0=qd0, stance_end=stance.end, flight_end=flight_end, nfev=nfev,
        stance_ode=stance.ode, flight_ode=flight_ode, **out, **flight,
    )
