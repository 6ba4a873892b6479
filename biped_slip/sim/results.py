"""Results of one running step: :class:`StepResult`, its summary, ``.npz``/CSV files and reloading."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..json_tools import finite_or_none
from ..model import MOTOR_NAMES
from .events import Event

_ARRAYS = (
    "t",
    "q",
    "qd",
    "u",
    "joint_torque",
    "motor_power",
    "grf",
    "com",
    "com_velocity",
    "rho",
    "gamma",
    "slip_state",
    "t_flight",
    "q_flight",
    "qd_flight",
    "foot_flight",
    "com_flight",
    "slip_t",
    "slip",
    "q0",
    "qd0",
)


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
        return finite_or_none(self._summary())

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
        meta = {
            "variant": self.variant,
            "rotor_inertia": self.rotor_inertia,
            "gear_ratio": self.gear_ratio,
            "gait": self.gait,
            "options": self.options,
            "stance_end": self.stance_end,
            "flight_end": self.flight_end,
            "nfev": self.nfev,
            "events": [asdict(e) for e in self.events],
        }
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
        stance_header = (
            ["t_s"]
            + qn
            + qdn
            + [f"u{i + 1}_Nm" for i in range(3)]
            + [f"power{i + 1}_W" for i in range(3)]
            + [
                "grf_x_N",
                "grf_y_N",
                "com_x_m",
                "com_y_m",
                "rho_m",
                "gamma_rad",
                "slip_l_m",
                "slip_alpha_rad",
                "slip_l_dot_m_s",
                "slip_alpha_dot_rad_s",
            ]
        )
        stance = np.column_stack(
            [
                self.t,
                self.q,
                self.qd,
                self.u,
                self.motor_power,
                self.grf,
                self.com,
                self.rho,
                self.gamma,
                self.slip_state,
            ]
        )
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
