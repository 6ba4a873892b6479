"""Sweeps: specs validated up front, rows for failures, Parquet with metadata, resume, Dask = local."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from biped_slip.errors import ParameterError
from biped_slip.sweeps.cases import CaseSpec, grid, parse_param
from biped_slip.sweeps.evaluate import evaluate_case
from biped_slip.sweeps.execute import run_sweep


def test_bad_specs_fail_before_any_case_runs():
    with pytest.raises(ParameterError, match="unknown sweep parameter 'nonsense'"):
        parse_param("nonsense=1:2:2")
    with pytest.raises(ParameterError, match="empty"):
        parse_param("speed=1:2:0")
    with pytest.raises(ParameterError, match="gear_ratio = -5.0: it must be finite and > 0"):
        grid(dict([parse_param("gear_ratio=-5,10")]))
    with pytest.raises(ParameterError, match="unknown variant"):
        grid({"speed": [10.0]}, variants=("nonsense",))
    assert parse_param("gear_ratio=10:120:12")[1][-1] == pytest.approx(120.0)


def test_a_failing_case_is_a_row_with_its_reason():
    row = evaluate_case(CaseSpec(speed=5.0, touchdown_angle=0.45))  # no SLIP gait there
    assert row["end"] == "error" and "NoPeriodicGaitError" in row["reason"]
    assert math.isnan(row["peak_torque_hip"]) and row["steps_completed"] == 0
    row = evaluate_case(CaseSpec(variant="series"))  # the paper's law: B' = 0
    assert row["end"] == "error" and "SynchronizationImpossible" in row["reason"]
    ok = evaluate_case(CaseSpec())
    assert (
        ok["end"] == "takeoff" and ok["reason"] == "" and ok["peak_torque_stance_knee"] == pytest.approx(72.2, abs=0.1)
    )
    assert 0 < ok["cost_of_transport"] < 10 and ok["sync_error"] < 1e-6


def test_sweep_writes_parquet_with_metadata_and_resumes(tmp_path):
    cases = grid({"gear_ratio": [30.0, 50.0], "speed": [10.0]}, variants=("parallel", "nospring"))
    out = tmp_path / "s.parquet"
    r = run_sweep(cases, out, workers=1, progress=False, command="biped-slip sweep --test")
    assert (r.cases, r.computed, r.skipped, r.failed) == (4, 4, 0, 0)
    df = pd.read_parquet(out)
    assert len(df) == 4 and df["gear_ratio"].dtype == np.float64 and df["variant"].tolist()[:2] == ["parallel"] * 2
    meta = pq.read_schema(out).metadata
    assert meta[b"biped_slip_command"] == b"biped-slip sweep --test" and b"biped_slip_version" in meta
    again = run_sweep(cases + grid({"gear_ratio": [70.0]}), out, workers=1, progress=False)
    assert (again.computed, again.skipped) == (1, 4) and len(pd.read_parquet(out)) == 5


def test_a_killed_sweep_keeps_its_rows_and_resumes(tmp_path):
    out = tmp_path / "k.parquet"
    args = [
        sys.executable,
        "-m",
        "biped_slip.cli",
        "sweep",
        "--param",
        "gear_ratio=10:120:300",
        "--variant",
        "parallel",
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
    ]
    proc = subprocess.Popen(args, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not out.exists():
        time.sleep(0.2)
    assert out.exists(), "no rows were written before the kill"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(pd.read_parquet(out))
    assert 0 < n_before < 300
    done = subprocess.run(args[:-1] + ["--json"], capture_output=True, text=True, timeout=600)
    report = json.loads(done.stdout)
    assert report["skipped"] == n_before and report["computed"] == 300 - n_before
    df = pd.read_parquet(out)
    assert len(df) == 300 and df["key"].is_unique


def test_dask_cluster_gives_the_local_rows_bit_for_bit(tmp_path):
    distributed = pytest.importorskip("distributed")
    cases = grid({"gear_ratio": [20.0, 50.0, 80.0]}, variants=("parallel", "nospring"))
    local = run_sweep(cases, tmp_path / "local.parquet", workers=2, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True, dashboard_address=None
    ) as cluster:
        remote = run_sweep(cases, tmp_path / "dask.parquet", scheduler=cluster.scheduler_address, progress=False)
    assert local.computed == remote.computed == 6
    a = pd.read_parquet(tmp_path / "local.parquet").drop(columns="wall_time")
    b = pd.read_parquet(tmp_path / "dask.parquet").drop(columns="wall_time")
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_sweep_on_a_users_description(tmp_path):
    from test_engine import modified_description

    urdf = modified_description(tmp_path)
    rows = [evaluate_case(c) for c in grid({"gear_ratio": [40.0]}, urdf=str(urdf))]
    assert rows[0]["end"] == "takeoff" and rows[0]["urdf"] == str(urdf)
    default = evaluate_case(CaseSpec(gear_ratio=40.0))
    assert rows[0]["peak_torque_stance_knee"] != pytest.approx(default["peak_torque_stance_knee"], rel=1e-3)
    with pytest.raises(ParameterError, match="no such file"):
        CaseSpec(urdf=str(tmp_path / "missing.urdf"))


def _dies_on_the_third_gear(spec):
    from biped_slip.sweeps.evaluate import evaluate_case

    if spec.gear_ratio == 30.0:
        os._exit(1)  # the worker process dies
    return evaluate_case(spec)


def test_a_dead_worker_loses_no_finished_row(tmp_path, monkeypatch):
    from biped_slip import sweeps
    from biped_slip.sweeps import execute

    monkeypatch.setattr(execute, "evaluate_case", _dies_on_the_third_gear)
    cases = grid({"gear_ratio": [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]})
    out = tmp_path / "d.parquet"
    with pytest.raises(sweeps.SweepError, match="worker process died"):
        run_sweep(cases, out, workers=2, progress=False)
    kept = pd.read_parquet(out) if out.exists() else pd.DataFrame({"gear_ratio": []})
    assert 30.0 not in kept["gear_ratio"].tolist()
    monkeypatch.setattr(execute, "evaluate_case", sweeps.evaluate_case)
    again = run_sweep(cases, out, workers=1, progress=False)
    assert again.skipped == len(kept) and len(pd.read_parquet(out)) == 6


def test_model_error_is_a_run_parameter():
    """A run case can carry a model error (the controller's hip mass off by a fraction): the row's
    sync error is then the CoM estimate's mm bias, against 1e-10 on the exact model. A case without
    one keeps the key it had before the field existed, so old sweep files resume."""
    with pytest.raises(ParameterError, match="only a run"):
        CaseSpec(model_error=0.05)
    with pytest.raises(ParameterError, match="model_error"):
        grid(dict([parse_param("model_error=-1.5,0")]), controller="run")
    assert CaseSpec(controller="run", steps=3).key() == "75639790c3ed237c"  # the key before model_error
    assert CaseSpec(controller="run", steps=3, model_error=0.05).key() != CaseSpec(controller="run", steps=3).key()
    exact, wrong = (evaluate_case(CaseSpec(controller="run", steps=2, model_error=e)) for e in (0.0, 0.05))
    assert exact["end"] == wrong["end"] == "completed"
    assert exact["sync_error"] < 1e-8 < 1e-4 < wrong["sync_error"] < 1e-2
    assert wrong["model_error"] == 0.05


def test_a_file_from_before_model_error_resumes_with_its_default(tmp_path):
    """Rows written before CaseSpec had model_error read back with model_error = 0, keep their
    keys, and are skipped by a resumed sweep."""
    import pandas as pd

    from biped_slip.sweeps.storage import read_rows

    row = evaluate_case(CaseSpec(speed=5.0, touchdown_angle=0.45))  # a fast (failing) case
    old = {k: v for k, v in row.items() if k != "model_error"}
    path = tmp_path / "old.parquet"
    pd.DataFrame([old]).to_parquet(path)
    (back,) = read_rows(path)
    assert back["model_error"] == 0.0 and back["key"] == CaseSpec(speed=5.0, touchdown_angle=0.45).key()
    r = run_sweep([CaseSpec(speed=5.0, touchdown_angle=0.45)], path, workers=1, progress=False)
    assert r.skipped == 1 and r.computed == 0
