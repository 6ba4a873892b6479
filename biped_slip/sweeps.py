"""Sweeps: many cases, one row each, on two cores or on a Dask cluster, stored in Parquet.

A sweep is a list of :class:`CaseSpec` (frozen, serializable: every field a number or a string),
usually the grid of :func:`grid` over parameters such as the gear ratio and the speed. Each case
is one synchronized step of the robot (or its dynamic extension for series springs, or a run of
N steps), and gives one row (:func:`evaluate_case`): the inputs, the end event, peak abs(u) and
peak abs(power) per motor, positive motor work, the mechanical cost of transport, the
synchronization error and the wall time. A case that fails (no SLIP gait, an event ends the
stance) is a row with its reason, never a crashed sweep.

:func:`run_sweep` executes the cases on local processes (each worker builds a model and a gait
once and keeps them for the cases that need the same ones) or, given a scheduler address, on a
Dask ``distributed`` cluster: the same function on the same specs, so the rows are equal bit for
bit. Rows go to one Parquet file (pandas / pyarrow; the package version and the command in its
metadata) as they arrive, so a sweep that dies loses no finished row, and a rerun into the same
file computes only the cases that are missing.

Needs the ``sweeps`` extra (pandas, pyarrow; dask[distributed] for clusters).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from . import defaults
from .errors import BipedSlipError, OutputError, ParameterError


class SweepError(BipedSlipError):
    """A sweep could not go on (a worker died); its finished rows are kept in its file."""


#: The parameters a sweep can vary (CaseSpec fields), with their units.
PARAMETERS = {
    "speed": "m/s",
    "touchdown_angle": "rad",
    "gear_ratio": "1",
    "rotor_inertia": "kg m^2",
    "hip_stiffness": "N m/rad",
    "knee_stiffness_stance": "N m/rad",
    "knee_stiffness_swing": "N m/rad",
    "series_stiffness": "N m/rad",
    "steps": "1",
    "model_error": "1",
}
CONTROLLERS = ("paper", "dynamic-extension", "run")


@dataclass(frozen=True)
class CaseSpec:
    """One case of a sweep (SI units; NaN stiffness = the description's).

    controller : "paper" (one step, the paper's law), "dynamic-extension" (series springs) or
        "run" (``steps`` running steps).

    model_error : (runs only) the controller's hip mass is off by this fraction from the robot's.
    """

    variant: str = "parallel"
    speed: float = defaults.SPEED
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE
    gear_ratio: float = defaults.GEAR_RATIO
    rotor_inertia: float = defaults.ROTOR_INERTIA
    hip_stiffness: float = math.nan
    knee_stiffness_stance: float = math.nan
    knee_stiffness_swing: float = math.nan
    series_stiffness: float = math.nan
    controller: str = "paper"
    steps: int = 1
    model_error: float = 0.0
    urdf: str = ""  # a user's kneed-biped URDF (its SRDF beside it) instead of the variant's files

    def __post_init__(self):
        from .assets import VARIANTS

        if self.urdf:
            from pathlib import Path as _Path

            if not _Path(self.urdf).is_file():
                raise ParameterError(f"urdf {self.urdf!r}: no such file")
        elif self.variant not in VARIANTS:
            raise ParameterError(f"unknown variant {self.variant!r}: valid variants are {', '.join(VARIANTS)}")
        if self.controller not in CONTROLLERS:
            raise ParameterError(f"unknown controller {self.controller!r}: valid are {', '.join(CONTROLLERS)}")
        for name in ("speed", "gear_ratio"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                unit = "" if PARAMETERS[name] == "1" else f" {PARAMETERS[name]}"
                raise ParameterError(f"{name} = {value!r}{unit}: it must be finite and > 0")
        if not 0 < self.touchdown_angle < math.pi / 2:
            raise ParameterError(f"touchdown_angle = {self.touchdown_angle!r} rad: it must be in (0, pi/2)")
        if not (math.isfinite(self.rotor_inertia) and self.rotor_inertia >= 0):
            raise ParameterError(f"rotor_inertia = {self.rotor_inertia!r} kg m^2: it must be finite and >= 0")
        for name in ("hip_stiffness", "knee_stiffness_stance", "knee_stiffness_swing", "series_stiffness"):
            value = getattr(self, name)
            if not (math.isnan(value) or (math.isfinite(value) and value >= 0)):
                raise ParameterError(f"{name} = {value!r} N m/rad: it must be >= 0 (NaN: the description's)")
        if not (isinstance(self.steps, int) and self.steps >= 1):
            raise ParameterError(f"steps = {self.steps!r}: an integer >= 1")
        object.__setattr__(self, "steps", int(self.steps))
        if not (math.isfinite(self.model_error) and self.model_error > -1):
            raise ParameterError(f"model_error = {self.model_error!r}: the hip mass fraction must be finite and > -1")
        if self.model_error and self.controller != "run":
            raise ParameterError(f"model_error = {self.model_error!r}: only a run (--controller run) has a model error")

    def key(self) -> str:
        """A stable identity of the case (its fields as JSON, hashed): what a resumed sweep skips."""
        fields_ = asdict(self)
        if not fields_["model_error"]:  # added later: keys of cases without one stay what they were
            del fields_["model_error"]
        return hashlib.sha1(json.dumps(fields_, sort_keys=True).encode()).hexdigest()[:16]


def _values(name: str, text: str) -> list:
    """``start:stop:count`` (linspace) or ``v1,v2,...``."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n, lo, hi = int(count), float(start), float(stop)
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(f"--param {name}={text}: give start:stop:count or comma-separated numbers") from None
    if ":" in text:
        if n < 1:
            raise ParameterError(f"--param {name}={text}: the range is empty (count {n}); give a count >= 1")
        return [lo] if n == 1 else [lo + (hi - lo) * i / (n - 1) for i in range(n)]
    if not values:
        raise ParameterError(f"--param {name}={text}: no values")
    return values


def parse_param(text: str) -> tuple[str, list]:
    """``name=start:stop:count`` or ``name=v1,v2`` -> (name, values); names: :data:`PARAMETERS`."""
    if "=" not in text:
        raise ParameterError(
            f"--param {text!r}: write name=start:stop:count or name=v1,v2 (parameters: {', '.join(PARAMETERS)})"
        )
    name, spec = text.split("=", 1)
    name = name.strip().replace("-", "_")
    if name not in PARAMETERS:
        raise ParameterError(f"unknown sweep parameter {name!r}; parameters: {', '.join(PARAMETERS)}")
    values = _values(name, spec)
    if name == "steps":
        values = [int(round(v)) for v in values]
    return name, values


def grid(params: dict, variants=("parallel",), controller: str = "paper", **fixed) -> list[CaseSpec]:
    """The cartesian product of ``params`` {name: values} and ``variants``; ``fixed`` sets other
    fields. Every spec is validated here, before any case runs."""
    unknown = [n for n in params if n not in PARAMETERS]
    if unknown:
        raise ParameterError(f"unknown sweep parameter(s) {', '.join(unknown)}; parameters: {', '.join(PARAMETERS)}")
    names = list(params)
    cases = []
    for variant in variants:
        for combo in itertools.product(*(params[n] for n in names)):
            cases.append(CaseSpec(variant=variant, controller=controller, **fixed, **dict(zip(names, combo))))
    if not cases:
        raise ParameterError("the sweep has no cases")
    return cases


# ---------------------------------------------------------------------------- one case
@functools.lru_cache(maxsize=16)
def _model(variant, gear_ratio, rotor_inertia, hip, knee_st, knee_sw, series, urdf=""):
    from .model import build_biped

    stiffness = {}
    if variant == "series":
        if not math.isnan(series):
            stiffness = dict.fromkeys(("hip_spring", "stance_knee_spring", "swing_knee_spring"), series)
    else:
        for name, value in (("hip_spring", hip), ("stance_knee_spring", knee_st), ("swing_knee_spring", knee_sw)):
            if not math.isnan(value):
                stiffness[name] = value
    return build_biped(
        variant, rotor_inertia=rotor_inertia, gear_ratio=gear_ratio, stiffness=stiffness or None, urdf_path=urdf or None
    )


@functools.lru_cache(maxsize=64)
def _gait(speed, touchdown_angle):
    from .gait import find_periodic_gait

    return find_periodic_gait(speed, touchdown_angle=touchdown_angle, with_stability=False)


@functools.lru_cache(maxsize=16)
def _robot_gait(model_key: tuple, gait_key: tuple):
    """The robot's periodic gait of a model and a SLIP gait (the same whatever the model error or
    the number of steps, so a sweep over those searches it once per worker)."""
    from .sim.running import find_robot_gait

    return find_robot_gait(_model(*model_key), _gait(*gait_key))


def _summarize(spec: CaseSpec):
    import numpy as np

    model_key = (
        spec.variant,
        spec.gear_ratio,
        spec.rotor_inertia,
        spec.hip_stiffness,
        spec.knee_stiffness_stance,
        spec.knee_stiffness_swing,
        spec.series_stiffness,
        spec.urdf,
    )
    biped = _model(*model_key)
    gait = _gait(spec.speed, spec.touchdown_angle)
    weight = biped.total_mass * defaults.GRAVITY
    if spec.controller == "run":
        from .sim.running import run

        r = run(
            biped,
            gait,
            steps=spec.steps,
            model_error=spec.model_error,
            robot_gait=_robot_gait(model_key, (spec.speed, spec.touchdown_angle)),
        )
        steps = r.steps
        if not steps:
            return {"end": r.end}
        length = sum(s["step_length"] for s in steps)
        u, p = np.abs(r.arrays["u"]), r.arrays["power"]
        work = np.trapezoid(np.clip(p, 0, None), r.arrays["t"], axis=0) / len(steps)
        return {
            "end": r.end,
            "peak_torque": np.max(u, axis=0),
            "peak_power": np.max(np.abs(p), axis=0),
            "positive_work": work,
            "cost_of_transport": float(np.sum(work) * len(steps) / (weight * length)),
            "sync_error": max(s["sync_error"] for s in steps),
            "steps_completed": len(steps),
        }
    if spec.controller == "dynamic-extension":
        from .sim.series import simulate_series_step

        d = simulate_series_step(biped, gait, with_flight=False).summary()
    else:
        from .sim import simulate_robot_step

        d = simulate_robot_step(biped, gait, with_flight=False).summary()
    # the step's length on the SLIP: the CoM's travel over stance + flight (the foot lands there)
    length = gait.vx * (gait.stance_time + gait.flight_time)
    work = np.array(d["positive_work"])
    return {
        "end": d["stance_end"],
        "peak_torque": d["peak_torque"],
        "peak_power": d["peak_power"],
        "positive_work": work,
        "cost_of_transport": float(np.sum(work) / (weight * length)),
        "sync_error": max(d["sync_error"].values()),
        "steps_completed": 1 if d["stance_end"] == "takeoff" else 0,
    }


#: The columns of a sweep's rows (beyond the spec's fields), with their units.
COLUMNS = {
    "key": "",
    "end": "",
    "reason": "",
    "peak_torque_hip": "N m",
    "peak_torque_stance_knee": "N m",
    "peak_torque_swing_knee": "N m",
    "peak_power_hip": "W",
    "peak_power_stance_knee": "W",
    "peak_power_swing_knee": "W",
    "positive_work_hip": "J",
    "positive_work_stance_knee": "J",
    "positive_work_swing_knee": "J",
    "cost_of_transport": "1",
    "sync_error": "m, rad",
    "steps_completed": "1",
    "wall_time": "s",
}
_MOTORS = ("hip", "stance_knee", "swing_knee")


def evaluate_case(spec: CaseSpec) -> dict:
    """The row of one case: its fields, ``key``, the results (NaN where the case failed), ``end``
    (the event that ended it, or "error") and ``reason`` (empty, or why it failed)."""
    t0 = time.perf_counter()
    row = {**asdict(spec), "key": spec.key(), "reason": ""}
    nan3 = [math.nan] * 3
    out = {
        "end": "error",
        "peak_torque": nan3,
        "peak_power": nan3,
        "positive_work": nan3,
        "cost_of_transport": math.nan,
        "sync_error": math.nan,
        "steps_completed": 0,
    }
    try:
        out.update(_summarize(spec))
    except BipedSlipError as exc:  # no gait, unreachable posture, B' = 0 ...: a row with its reason
        row["reason"] = f"{type(exc).__name__}: {exc}"
    for what in ("peak_torque", "peak_power", "positive_work"):
        for motor, value in zip(_MOTORS, out[what]):
            row[f"{what}_{motor}"] = float(value)
    row.update(
        end=str(out["end"]),
        cost_of_transport=float(out["cost_of_transport"]),
        sync_error=float(out["sync_error"]),
        steps_completed=int(out["steps_completed"]),
        wall_time=time.perf_counter() - t0,
    )
    if row["end"] not in ("takeoff", "completed", "error") and not row["reason"]:
        row["reason"] = f"ended by {row['end']}"
    return row


def _evaluate_chunk(specs) -> list[dict]:
    """The rows of several cases (one task on a cluster)."""
    return [evaluate_case(s) for s in specs]


# ---------------------------------------------------------------------------- storage
def _frame(rows):
    import pandas as pd

    columns = [f.name for f in fields(CaseSpec)] + list(COLUMNS)
    return pd.DataFrame(rows, columns=columns)


def read_rows(path) -> list[dict]:
    """The rows already in a sweep's Parquet file (empty if there is none)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        return []
    try:
        rows = pd.read_parquet(path).to_dict("records")
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types on a broken file
        raise OutputError(f"{path} is not a readable sweep file ({type(exc).__name__}: {exc}); move it away") from None
    # a file from before a field existed (model_error): its rows had the field's default
    defaults_ = {f.name: f.default for f in fields(CaseSpec)}
    return [{**{k: v for k, v in defaults_.items() if k not in row}, **row} for row in rows]


def write_rows(path, rows, command: str = "") -> Path:
    """Write all rows to ``path`` atomically (a temporary file renamed over it), with the package
    version and the command in the Parquet metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from . import __version__

    path = Path(path)
    table = pa.Table.from_pandas(_frame(rows), preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta.update(
        {
            b"biped_slip_version": __version__.encode(),
            b"biped_slip_command": command.encode(),
            b"biped_slip_units": json.dumps({**PARAMETERS, **COLUMNS}).encode(),
        }
    )
    table = table.replace_schema_metadata(meta)
    tmp = path.with_name(path.name + ".part")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


# ---------------------------------------------------------------------------- execution
@dataclass
class SweepReport:
    """What a sweep did: its file, how many cases it has, computed now, found done, failed, and
    the wall time [s]."""

    out: str
    cases: int
    computed: int
    skipped: int
    failed: int
    seconds: float

    def to_dict(self) -> dict:
        return asdict(self)


def run_sweep(
    cases,
    out,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    command: str = "",
    flush_every: float = 2.0,
) -> SweepReport:
    """Evaluate ``cases`` into the Parquet file ``out``, skipping the cases already there.

    workers : local processes (default: all cores; 1 runs here). scheduler : a Dask scheduler
    address (``tcp://host:port``) to send the cases to instead. Rows are written as they arrive
    (at most every ``flush_every`` seconds), so an interrupted sweep keeps every finished row.
    """
    cases = list(cases)
    t0 = time.perf_counter()
    rows = read_rows(out)
    done = {r["key"] for r in rows}
    todo = [c for c in cases if c.key() not in done]
    from tqdm.auto import tqdm

    bar = tqdm(total=len(todo), desc="sweep", unit="case", disable=not progress)
    failed = 0
    last = time.perf_counter()

    def collect(row):
        nonlocal failed, last
        rows.append(row)
        failed += row["end"] == "error" or bool(row["reason"])
        bar.update(1)
        if time.perf_counter() - last >= flush_every:
            write_rows(out, rows, command)
            last = time.perf_counter()

    try:
        if scheduler is not None:
            from distributed import Client, as_completed

            with Client(scheduler, timeout="20s") as client:
                # chunks of cases per task: a cluster's scheduling costs milliseconds per task,
                # as much as a single-step case takes; 4 chunks per worker thread keep the load even
                threads = max(1, sum(client.nthreads().values()))
                size = max(1, len(todo) // (4 * threads))
                chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
                for future in as_completed(client.map(_evaluate_chunk, chunks, pure=False)):
                    for row in future.result():
                        collect(row)
        else:
            workers = workers or os.cpu_count() or 1
            if workers <= 1 or len(todo) <= 1:
                for spec in todo:
                    collect(evaluate_case(spec))
            else:
                import multiprocessing as mp
                from concurrent.futures import ProcessPoolExecutor
                from concurrent.futures import as_completed as done_first

                ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
                from concurrent.futures.process import BrokenProcessPool

                with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
                    # one case per task: a row is stored as soon as it is done; each worker keeps
                    # the models and gaits it built (lru caches) for the cases that follow
                    futures = [pool.submit(evaluate_case, spec) for spec in todo]
                    try:
                        for future in done_first(futures):
                            collect(future.result())
                    except BrokenProcessPool:
                        for future in futures:  # the rows finished before the death are kept
                            if future.done() and not future.exception():
                                row = future.result()
                                if row not in rows:
                                    rows.append(row)
                        raise SweepError(
                            f"a worker process died; the {len(rows)} finished rows are in {out}: "
                            "run the same sweep again to compute the rest"
                        ) from None
    finally:
        bar.close()
        if rows:
            order = {c.key(): i for i, c in enumerate(cases)}
            rows.sort(key=lambda r: order.get(r["key"], -1))
            write_rows(out, rows, command)
    return SweepReport(str(out), len(cases), len(todo), len(cases) - len(todo), failed, time.perf_counter() - t0)
