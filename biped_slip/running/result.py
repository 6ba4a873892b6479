"""One result type for a step and for a run (a run is a sequence of steps), one file format, one loader.

A :class:`Result` holds the robot it ran (its summary), the inputs that rerun it (``inputs``: the
robot, the gait, the controller's options; :func:`~biped_slip.plant.replay.replay`), one
:class:`~biped_slip.running.summary.StepSummary` per simulated step, why it ended, and the trajectory
at the solver's samples (:data:`TRAJECTORY`, world frame) with the SLIP's own track
(:data:`SLIP_TRACK`).

Files: :meth:`Result.save` writes ``<stem>.npz`` (every array, and the JSON summary under
``meta``) and ``<stem>.json`` (the summary); :func:`load_result` reads either back, given the file
or the folder that holds it.

Trajectory (N samples, world frame: x from the first stance foot, y up; SI units):

* ``t`` [s]; ``phase`` (0 stance, 1 flight); ``step`` (index);
* ``q``, ``qd`` (N, n) paper coordinates of the current stance [rad, rad/s];
* ``u`` (N, nu) motor (rotor-side) torques [N m]; ``power`` (N, nu) motor power u * rotor speed [W];
* ``grf`` (N, 2) ground force on the robot [N] (zero in flight);
* ``com``, ``com_velocity`` (N, 2) [m, m/s]; ``stance_foot`` (N, 2) [m] (in flight: the trailing foot);
* ``slip_com`` (N, 2) [m] the SLIP's CoM at the same times;
* ``rotor_speed`` (N, nu) [rad/s] each motor's rotor speed (Kg times its joint's rate).

The SLIP's own track (M samples on its own time base, which for a single step goes on to the
SLIP's touchdown after the robot has landed): ``slip_t`` [s], ``slip`` (M, 4) its CoM [x, y, vx,
vy], ``slip_foot`` (M, 2) its foot (in flight: the end of its leg held at the touchdown angle),
``slip_phase`` (0 stance, 1 flight).
"""

from __future__ import annotations

import csv
import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..json_tools import plain, write_json
from ..robot.actuators import utilization
from ..robot.records import ActuatorLimits
from .step import SAMPLE_KEYS, SLIP_KEYS
from .summary import StepSummary

#: The trajectory's arrays at the robot's samples.
TRAJECTORY = SAMPLE_KEYS
#: The SLIP's own track.
SLIP_TRACK = SLIP_KEYS
#: The file format's version (``meta["format"]``).
FORMAT = 3


@dataclass
class Result:
    """A step or a run of the robot beside the SLIP.

    Attributes
    ----------
    kind : "step" (one step from a gait's touchdown) or "run" (many steps).
    robot : the robot's summary (:meth:`~biped_slip.robot.model.Biped.summary`).
    inputs : everything that reruns it (robot, gait, steps, perturbations, options).
    gait : the SLIP gait (:meth:`~biped_slip.template.gait.PeriodicGait.to_dict`).
    steps : one :class:`StepSummary` per simulated step; the last one may have failed.
    steps_requested : how many steps were asked for.
    end : "completed" when every step completed, else the event that ended the last one.
    arrays : the trajectory (:data:`TRAJECTORY`) and the SLIP's track (:data:`SLIP_TRACK`).
    robot_gait : the robot's periodic gait (runs; :meth:`~biped_slip.running.gait.RobotGait.to_dict`).
    """

    kind: str
    robot: dict
    inputs: dict
    gait: dict
    steps: list
    steps_requested: int
    end: str
    arrays: dict
    robot_gait: dict | None = None
    extra: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ what it holds
    @property
    def variant(self) -> str:
        return self.robot["variant"]

    @property
    def motors(self) -> list[str]:
        """The motors' names, in the order of u."""
        return [m["name"] for m in self.robot["motors"]]

    @property
    def completed_steps(self) -> list[StepSummary]:
        return [s for s in self.steps if s.completed]

    @property
    def steps_completed(self) -> int:
        return len(self.completed_steps)

    @property
    def touchdown_angle(self) -> float:
        return float(self.gait["touchdown_angle"])

    @property
    def leg_length(self) -> float:
        return float(self.gait["slip"]["leg_length"])

    def utilization(self, limits=None) -> np.ndarray:
        """(N, nu) how much of its bound each sampled torque takes (1: at the bound;
        :func:`~biped_slip.robot.actuators.utilization`), against ``limits`` (one ActuatorLimits per
        motor; default: the robot's own)."""
        if limits is None:
            limits = [ActuatorLimits.from_dict(m.get("limits")) for m in self.robot["motors"]]
        return utilization(limits, self.arrays["u"], self.arrays["rotor_speed"])

    def phase(self, step: int = 0, phase: int = 0) -> dict:
        """The trajectory's samples of one phase (0 stance, 1 flight) of one step."""
        a = self.arrays
        keep = (a["step"] == step) & (a["phase"] == phase)
        return {k: a[k][keep] for k in TRAJECTORY}

    def header(self) -> dict:
        """The run-level fields of the JSON (the robot, the law, the gait, the inputs)."""
        return {
            "kind": self.kind,
            "variant": self.variant,
            "synchronizable": True,
            "rotor_inertia": self.robot["rotor_inertia"],
            "gear_ratio": self.robot["gear_ratio"],
            "speed": self.gait.get("speed"),
            "touchdown_angle": self.gait.get("touchdown_angle"),
            "motors": [m["name"].replace("_", " ") for m in self.robot["motors"]],
            "law": self.steps[0].law if self.steps else self.inputs.get("law", "paper"),
            # each motor's limits, rotor side (null: none)
            "limits": {m["name"]: m.get("limits") for m in self.robot["motors"]},
            **self.extra,
        }

    # ------------------------------------------------------------------ JSON views
    def summary(self) -> dict:
        """The JSON of the whole result: the header, the steps that completed (``steps``), the one
        that failed if any (``failed_step``), the gait, the robot and the inputs."""
        failed = [s for s in self.steps if not s.completed]
        rg = self.robot_gait or {}
        return plain(
            {
                **self.header(),
                "steps_requested": self.steps_requested,
                "steps_completed": self.steps_completed,
                "end": self.end,
                "periodic_residual": rg.get("periodic_residual"),
                "angular_momentum_about_com": rg.get("angular_momentum_about_com"),
                "gait": self.gait,
                "robot_gait": self.robot_gait,
                "robot": self.robot,
                "inputs": self.inputs,
                "steps": [s.to_dict() for s in self.completed_steps],
                "failed_step": failed[-1].to_dict() if failed else None,
            }
        )

    def step_summary(self, index: int = 0) -> dict:
        """The JSON of one step: the header with the step's own fields (what ``biped-slip simulate``
        prints)."""
        return plain({**self.header(), **self.steps[index].to_dict()})

    # ------------------------------------------------------------------ files
    def save(self, path, extra: dict | None = None, recorded_as=None) -> Path:
        """Write ``path`` (.npz: every array and the summary as ``meta``) and the summary beside it
        (.json, with the trajectory's path, ``recorded_as`` where the files will end up (default
        ``path``), and ``extra``); returns the .npz path."""
        path = Path(path)
        meta = {"format": FORMAT, **self.summary(), "all_steps": [s.to_dict() for s in self.steps]}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(path, meta=json.dumps(meta), **self.arrays)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
        summary = self.summary() if self.kind == "run" else self.step_summary()
        trajectory = str(path if recorded_as is None else recorded_as)
        write_json(path.with_suffix(".json"), {**summary, "trajectory": trajectory, **(extra or {})})
        return path

    def save_csv(self, folder, stem: str = "step") -> Path:
        """Write ``<stem>.csv``: one row per trajectory sample, SI units in the column names."""
        a = self.arrays
        n, nu = a["q"].shape[1], a["u"].shape[1]
        header = (
            ["t_s", "phase", "step"]
            + [f"q{i + 1}_rad" for i in range(n)]
            + [f"qd{i + 1}_rad_s" for i in range(n)]
            + [f"u_{m}_Nm" for m in self.motors[:nu]]
            + [f"power_{m}_W" for m in self.motors[:nu]]
            + ["grf_x_N", "grf_y_N", "com_x_m", "com_y_m", "com_vx_m_s", "com_vy_m_s"]
            + ["stance_foot_x_m", "stance_foot_y_m", "slip_com_x_m", "slip_com_y_m"]
            + [f"rotor_speed_{m}_rad_s" for m in self.motors[:nu]]
        )
        cols = [a[k].reshape(len(a["t"]), -1) for k in TRAJECTORY]
        path = Path(folder) / f"{stem}.csv"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                w.writerows(np.column_stack(cols).tolist())
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
        return path


def _result_file(path, suffixes=(".npz",)) -> Path:
    """The result file ``path`` names: the file itself, or in a folder ``run.npz`` first (then
    ``run.json`` where ``.json`` is accepted), else the folder's only .npz."""
    path = Path(path)
    if path.is_dir():
        for name in ("run" + s for s in suffixes):
            if (path / name).is_file():
                return path / name
        candidates = sorted(path.glob("*.npz"))
        if len(candidates) != 1:
            raise OutputError(
                f"{path}: expected one result file (run.npz or a single .npz) in the folder, found "
                f"{', '.join(c.name for c in candidates) or 'none'} (write one with: biped-slip run --out DIR)"
            )
        return candidates[0]
    if path.suffix == ".json" and ".json" not in suffixes:
        path = path.with_suffix(".npz")
    if not path.is_file():
        raise OutputError(f"no result file {path} (write one with: biped-slip run --out DIR)")
    return path


def _unreadable(path, exc) -> OutputError:
    return OutputError(f"{path} is not a biped_slip result ({type(exc).__name__}: {exc}); write it anew")


def load_result(path) -> Result:
    """A :class:`Result` saved by :meth:`Result.save`, from its .npz or .json file or the folder
    that holds one (``run.npz`` first, else the folder's only .npz)."""
    path = _result_file(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise _unreadable(path, exc) from None
    _check_format(path, meta)
    try:
        steps = [StepSummary.from_dict(s) for s in meta["all_steps"]]
        keys = (
            "variant",
            "synchronizable",
            "rotor_inertia",
            "gear_ratio",
            "speed",
            "touchdown_angle",
            "motors",
            "law",
            "limits",
        )
        extra = {k: v for k, v in meta.items() if k in _EXTRA}
        return Result(
            kind=meta["kind"],
            robot=meta["robot"],
            inputs=meta["inputs"],
            gait=meta["gait"],
            steps=steps,
            steps_requested=meta["steps_requested"],
            end=meta["end"],
            arrays=arrays,
            robot_gait=meta.get("robot_gait"),
            extra={k: v for k, v in extra.items() if k not in keys},
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise _unreadable(path, exc) from None


def load_inputs(path) -> dict:
    """The inputs that rerun a saved result (``Result.inputs``), from its .npz or its .json alone
    (a folder: ``run.npz``, else ``run.json``)."""
    path = _result_file(path, (".npz", ".json"))
    if path.suffix == ".npz":
        return load_result(path).inputs
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise _unreadable(path, exc) from None
    if not isinstance(meta, dict) or not isinstance(meta.get("inputs"), dict):
        raise OutputError(f"{path} is not a biped_slip result (no inputs in it); write it anew")
    _check_format(path, meta, json_file=True)
    return meta["inputs"]


def _check_format(path, meta: dict, json_file: bool = False) -> None:
    if json_file and "format" not in meta:  # a run.json carries the summary, not the file format
        return
    if meta.get("format") != FORMAT:
        raise OutputError(
            f"{path} was written in another format ({meta.get('format', 'before biped_slip 0.3')}); "
            f"this version reads format {FORMAT}: rerun it"
        )


#: Header fields a result may carry beyond the common ones (a run's perturbations, the series law's).
_EXTRA = (
    "perturb_apex",
    "model_error",
    "series_stiffness",
    "friction",
    "allocation",
    "control_rate",
    "plant",
    "ground",
    "pushes",
    "ground_known",
)
