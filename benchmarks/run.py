#!/usr/bin/env python
"""Benchmarks of biped_slip: how fast the synchronized simulation runs, measured side by side.

    python benchmarks/run.py            # full run, writes benchmarks/results.json
    python benchmarks/run.py --quick    # a shrunk run (the test suite uses it)

Every entry holds the median, min and max over repeated runs in this one process, so ratios
are measured under the same load. Targets are reported, never asserted: this machine is
shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

TARGETS = {
    "rhs_pinocchio_us": ("<", 25.0),
    "rhs_overhead_ratio": ("<", 6.0),
    "full_step_ms": ("<", 50.0),
    "stability_map_50x50_s": ("<", 5.0),
    "reproduce_s": ("<", 30.0),
    "run_20_steps_s": ("<", 1.0),
    "run_20_steps_units": ("<=", 10.0),
    "find_robot_gait_s": ("<", 10.0),
    "sweep_1000_local_s": ("<", 30.0),
    "sweep_dask_over_local": ("<", 1.25),
    "qp_rhs_ratio_bound": ("<=", 3.0),
    "sampled_mujoco_wall_over_simulated": ("<", 1.0),
}


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import pinocchio
    import scipy

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def stats(samples, scale=1.0) -> dict:
    s = [x * scale for x in samples]
    return {"median": statistics.median(s), "min": min(s), "max": max(s), "runs": len(s)}


def timed(fn, repeat):
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def bench_rhs(quick: bool) -> dict:
    from biped_slip.robot.model import build_biped
    from biped_slip.sim import SimulationOptions
    from biped_slip.sim.stance import StanceSystem
    from biped_slip.template.slip import SlipParams
    from biped_slip.verification.symbolic import SymbolicBiped

    biped, slip = build_biped("parallel"), SlipParams()
    sym = SymbolicBiped("parallel")
    rng = np.random.default_rng(0)
    states = []
    for _ in range(20):
        q = np.array([rng.uniform(0.5, 1.0), rng.uniform(-1.3, -0.6), rng.uniform(-0.5, 0.2), rng.uniform(-1.5, -0.8)])
        qd = rng.uniform(-5, 5, 4)
        states.append((q, qd, np.array([0.68, rng.uniform(-0.3, 0.3), rng.uniform(-3, 3), rng.uniform(-14, -12)])))
    system = StanceSystem(biped, slip, SimulationOptions())
    pin_y = [np.concatenate([*biped.to_pinocchio(q, qd), s]) for q, qd, s in states]
    sym_y = [np.concatenate([q, qd, s]) for q, qd, s in states]
    f_sym = sym.synchronized_rhs(slip)
    # the same states through both: the accelerations agree (a check, not a timing)
    for yp, ys in zip(pin_y, sym_y):
        system._key = None
        a_pin = biped.T_inv @ system.rhs(0.0, yp)[4:8]
        np.testing.assert_allclose(a_pin, f_sym(0.0, ys)[4:8], rtol=1e-7, atol=1e-7)
    n_calls = 200 if quick else 2000
    repeat = 3 if quick else 7

    def run_pin():
        for k in range(n_calls):
            system._key = None  # no cache hits: every call evaluates the law
            system.rhs(0.0, pin_y[k % len(pin_y)])

    def run_sym():
        for k in range(n_calls // 10):
            f_sym(0.0, sym_y[k % len(sym_y)])

    p = stats(timed(run_pin, repeat), 1e6 / n_calls)
    s = stats(timed(run_sym, repeat), 1e6 / (n_calls // 10))
    # the model terms alone: Pinocchio's four calls against the lambdified sympy function
    import pinocchio as pin

    m, d = biped.model, biped.data
    qp, vp = biped.to_pinocchio(states[0][0], states[0][1])
    z = np.zeros(m.nv)

    def pin_terms():
        for _ in range(n_calls):
            pin.computeMinverse(m, d, qp)
            pin.nonLinearEffects(m, d, qp, vp)
            pin.centerOfMass(m, d, qp, vp, z)
            pin.jacobianCenterOfMass(m, d, False)

    def sym_terms():
        for _ in range(n_calls // 10):
            sym._fn(states[0][0], states[0][1], sym._p)

    pt = stats(timed(pin_terms, repeat), 1e6 / n_calls)
    stt = stats(timed(sym_terms, repeat), 1e6 / (n_calls // 10))
    return {
        "pinocchio_us": p["median"],
        "symbolic_us": s["median"],
        "ratio": s["median"] / p["median"],
        "overhead_ratio": p["median"] / pt["median"],
        "pinocchio": p,
        "symbolic": s,
        "calls_per_run": n_calls,
        "model_terms": {
            "pinocchio_us": pt["median"],
            "symbolic_us": stt["median"],
            "ratio": stt["median"] / pt["median"],
            "pinocchio": pt,
            "symbolic": stt,
        },
    }


def bench_qp(quick: bool) -> dict:
    """The stance right-hand side with the QP law over the paper law's, at the same states of the
    no-spring robot's paper stance: with no bound binding (the QP takes the exact solution), and
    with 60 N m bounds (the QP binds on most of the stance: 80.9 N m unbounded); the minimax
    allocation's cost beside them."""
    from biped_slip.control.laws import biped_law
    from biped_slip.robot.initial_state import initial_state
    from biped_slip.robot.model import build_biped
    from biped_slip.robot.records import ActuatorLimits
    from biped_slip.sim import SimulationOptions
    from biped_slip.sim.stance import StanceSystem, simulate_robot_stance
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait()
    slip = gait.params
    biped = build_biped("nospring")
    x = np.array([slip.leg_length, *gait.section_state])
    q, qd = initial_state(biped, x, slip)
    st = simulate_robot_stance(biped, q, qd, x, slip)
    ys = [st.y[:, i] for i in range(st.t.size)]
    laws = {
        "paper": biped_law(biped, slip),
        "qp": biped_law(biped, slip, qp=True),
        "minimax": biped_law(biped, slip, allocation="minimax"),
        "paper_60": biped_law(biped, slip, limits=[ActuatorLimits(peak_torque=60.0)] * 3),
        "qp_60": biped_law(biped, slip, qp=True, limits=[ActuatorLimits(peak_torque=60.0)] * 3),
    }
    systems = {k: StanceSystem(biped, slip, SimulationOptions(), law) for k, law in laws.items()}
    n_calls = 200 if quick else 2000
    repeat = 3 if quick else 7

    def runner(system):
        def run():
            for k in range(n_calls):
                system._key = None
                system.rhs(0.0, ys[k % len(ys)])

        return run

    # interleaved, so each ratio is measured under the same load
    samples = {k: [] for k in systems}
    for _ in range(repeat):
        for k, system in systems.items():
            samples[k] += timed(runner(system), 1)
    st_us = {k: stats(v, 1e6 / n_calls) for k, v in samples.items()}
    solved = laws["qp_60"].solver.solves
    return {
        "qp": {
            "rhs_us": st_us,
            "ratio_no_bound": st_us["qp"]["median"] / st_us["paper"]["median"],
            "ratio_bound": st_us["qp_60"]["median"] / st_us["paper"]["median"],
            "ratio_minimax": st_us["minimax"]["median"] / st_us["paper"]["median"],
            "bound_states_solved": solved / (repeat * n_calls),
            "states": len(ys),
        }
    }


def bench_phases(quick: bool) -> dict:
    from biped_slip.robot.initial_state import initial_state
    from biped_slip.robot.model import build_biped
    from biped_slip.running import simulate_step
    from biped_slip.sim import simulate_robot_stance
    from biped_slip.template.gait import find_periodic_gait

    repeat = 3 if quick else 7
    biped = build_biped("parallel")
    gait = find_periodic_gait()
    td = np.array([gait.params.leg_length, *gait.section_state])
    q0, qd0 = initial_state(biped, td, gait.params)
    st = simulate_robot_stance(biped, q0, qd0, td, gait.params)
    stance = stats(timed(lambda: simulate_robot_stance(biped, q0, qd0, td, gait.params), repeat), 1e3)
    step = simulate_step(biped, gait).steps[0]
    full = stats(timed(lambda: simulate_step(biped, gait), repeat), 1e3)
    gait_t = stats(timed(lambda: find_periodic_gait(), repeat), 1e3)
    tracemalloc.start()
    simulate_robot_stance(biped, q0, qd0, td, gait.params)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "stance_ms": {**stance, "rhs_calls": st.nfev},
        "full_step_ms": {**full, "rhs_calls": step.rhs_evaluations},
        "find_periodic_gait_ms": gait_t,
        "stance_peak_python_memory_MB": peak / 1e6,
    }


def bench_map(quick: bool) -> dict:
    from biped_slip.template.gait import stability_map

    n = 12 if quick else 50
    repeat = 1 if quick else 3
    angles, speeds = np.linspace(0.15, 0.45, n), np.linspace(3.0, 12.0, n)
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as pool:
        t = stats(timed(lambda: stability_map(angles, speeds=speeds, executor=pool), repeat))
    tracemalloc.start()
    stability_map(angles, speeds=speeds)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {f"stability_map_{n}x{n}_s": t, "stability_map_peak_python_memory_MB (one process)": peak / 1e6}


def cost_unit(biped, repeat: int = 5) -> float:
    """[s] The run-cost unit: 10000 evaluations of the flight model's crba + nonLinearEffects +
    jacobianCenterOfMass in this process (the fastest of ``repeat`` tries, like the runs' median is
    taken under the same load)."""
    import pinocchio as pin

    m = biped.flight_model
    d = m.createData()
    q, v = pin.neutral(m), np.zeros(m.nv)

    def unit():
        for _ in range(10000):
            pin.crba(m, d, q)
            pin.nonLinearEffects(m, d, q, v)
            pin.jacobianCenterOfMass(m, d, q)

    return statistics.median(timed(unit, repeat))


def bench_running(quick: bool) -> dict:
    """The robot's periodic gait search and a 20-step run on it (parallel, 10 m/s, 0.33 rad), the
    run's cost also in units of Pinocchio evaluations (:func:`cost_unit`), measured beside it."""
    from biped_slip.robot.model import build_biped
    from biped_slip.running import RunOptions, find_robot_gait, run
    from biped_slip.template.gait import find_periodic_gait

    biped, gait = build_biped("parallel"), find_periodic_gait()
    repeat = 1 if quick else 5
    steps = 3 if quick else 20
    robot_gait = find_robot_gait(biped, gait)
    search = stats(timed(lambda: find_robot_gait(biped, gait), 1 if quick else 3))
    result = run(biped, gait, steps=steps, robot_gait=robot_gait)
    assert result.end == "completed", result.end
    unit_before = cost_unit(biped, 1 if quick else 5)
    runs = stats(timed(lambda: run(biped, gait, steps=steps, robot_gait=robot_gait), repeat))
    unit = min(unit_before, cost_unit(biped, 1 if quick else 5))
    # the default foot guidance ("late") checks every flight at 0.8 of it; on the exact model it never
    # guides, so it should cost what the shape plan alone ("never") costs
    never = RunOptions(guide_foot="never")
    unchecked = stats(timed(lambda: run(biped, gait, steps=steps, robot_gait=robot_gait, options=never), repeat))
    # the same run integrated by DOP853 (8th order) without a step limit: fewer, longer steps
    import dataclasses
    import math

    sim = dataclasses.replace(RunOptions().simulation, method="DOP853", max_step=math.inf)
    dop = RunOptions(simulation=sim)
    dop_result = run(biped, gait, steps=steps, robot_gait=robot_gait, options=dop)
    dop_runs = stats(timed(lambda: run(biped, gait, steps=steps, robot_gait=robot_gait, options=dop), repeat))

    def accuracy(r):
        return {
            "samples": int(r.arrays["t"].size),
            "rhs_evaluations": int(sum(s.rhs_evaluations for s in r.steps)),
            "largest_sync_error": max(s.largest_sync_error for s in r.steps),
            "largest_landing_foot_speed": max(s.landing_foot_speed for s in r.steps),
            "peak_torque": max(max(s.peak_torque) for s in r.steps),
        }

    # a rough world (a blind 5 cm step down at 3 m, which both swings survive): the default there,
    # the clearance swing, against the fold swing
    from biped_slip.terrain import parse_ground

    down = parse_ground("3.0:-0.05")
    fold = RunOptions(swing="fold")
    rough = {}
    for name, o in (("clearance", RunOptions()), ("fold", fold)):
        r = run(biped, gait, steps=steps, robot_gait=robot_gait, ground=down, options=o)
        assert r.end == "completed" and r.inputs["plan"]["swing"] == name, (name, r.end)
        rough[name] = stats(
            timed(lambda o=o: run(biped, gait, steps=steps, robot_gait=robot_gait, ground=down, options=o), repeat)
        )
    lighter = run(biped, gait, steps=steps, robot_gait=robot_gait, model_error=-0.05)
    assert lighter.end == "completed", lighter.end
    guided = stats(timed(lambda: run(biped, gait, steps=steps, robot_gait=robot_gait, model_error=-0.05), repeat))
    return {
        "find_robot_gait_s": search,
        f"run_{steps}_steps_s": runs,
        "cost_unit_s": unit,
        f"run_{steps}_steps_units": runs["median"] / unit,
        "run_rk45": accuracy(result),
        f"run_{steps}_steps_dop853_s": dop_runs,
        f"run_{steps}_steps_dop853_units": dop_runs["median"] / unit,
        "run_dop853": accuracy(dop_result),
        f"run_{steps}_steps_guide_foot_never_s": unchecked,
        "run_guidance_check_cost_ratio": runs["median"] / unchecked["median"],
        f"run_{steps}_steps_model_error_-0.05_guided_s": guided,
        f"run_{steps}_steps_rough_clearance_s": rough["clearance"],
        f"run_{steps}_steps_rough_fold_s": rough["fold"],
        "run_rough_clearance_over_fold": rough["clearance"]["median"] / rough["fold"]["median"],
        "run_steps": steps,
        "periodic_residual": robot_gait.residual,
    }


def bench_sampled(quick: bool) -> dict:
    """The controller sampled at 1 kHz (biped_slip.plant): wall time over simulated time for a run
    on the project's engine and on MuJoCo (20 steps each; 3 quick)."""
    from biped_slip.plant import run_sampled
    from biped_slip.robot.model import build_biped
    from biped_slip.running import find_robot_gait
    from biped_slip.template.gait import find_periodic_gait

    biped, gait = build_biped("parallel"), find_periodic_gait()
    robot_gait = find_robot_gait(biped, gait)
    steps = 3 if quick else 20
    out = {}
    for plant, n in (("pinocchio", steps), ("mujoco", steps)):
        result = None

        def go(plant=plant, n=n):
            nonlocal result
            result = run_sampled(biped, gait, steps=n, control_rate=1000.0, plant=plant, robot_gait=robot_gait)

        wall = stats(timed(go, 1 if quick else 3))
        simulated = float(result.arrays["t"][-1] - result.arrays["t"][0])
        out[f"sampled_{plant}_{n}_steps_s"] = wall
        out[f"sampled_{plant}_wall_over_simulated"] = wall["median"] / simulated
    return out


def _import_engine():
    import biped_slip.running.single  # noqa: F401
    import biped_slip.sim.stance  # noqa: F401
    import biped_slip.sweeps  # noqa: F401


def bench_sweep(quick: bool) -> dict:
    """1000 single-step cases (gear ratio x speed x variant) on 2 local processes, then the same
    cases on a Dask LocalCluster with 2 workers (fresh files, so nothing is skipped)."""
    from biped_slip.sweeps.cases import grid
    from biped_slip.sweeps.execute import run_sweep

    n_gear, n_speed = (4, 5) if quick else (50, 10)
    cases = grid(
        {"gear_ratio": list(np.linspace(10, 120, n_gear)), "speed": list(np.linspace(8, 12, n_speed))},
        variants=("parallel", "nospring"),
    )
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        local = run_sweep(cases, Path(d) / "local.parquet", workers=2, progress=False)
        t_local = time.perf_counter() - t
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
            # the local pool forks workers that have the libraries imported already; give the cluster's
            # workers the same start (imports only: no model, no gait is cached)
            from distributed import Client

            with Client(cluster) as client:
                client.run(_import_engine)
            t = time.perf_counter()
            remote = run_sweep(cases, Path(d) / "dask.parquet", scheduler=cluster.scheduler_address, progress=False)
            t_dask = time.perf_counter() - t
    assert local.computed == remote.computed == len(cases)
    key = "sweep_1000_local_s" if not quick else f"sweep_{len(cases)}_local_s"
    return {
        key: {"median": t_local, "min": t_local, "max": t_local, "runs": 1},
        "sweep_dask_s": {"median": t_dask, "min": t_dask, "max": t_dask, "runs": 1},
        "sweep_dask_over_local": t_dask / t_local,
        "sweep_cases": len(cases),
        "sweep_failed": local.failed,
    }


def bench_reproduce(quick: bool) -> dict:
    exe = Path(sys.executable).with_name("biped-slip")
    # the paper's study alone (the claim's 16 running cases take ~40 s more: --no-claim)
    cmd = [str(exe) if exe.exists() else "biped-slip", "reproduce", "--quiet", "--no-claim"]
    samples = []
    for _ in range(1 if quick else 3):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            subprocess.run(cmd + ["--out", d], check=True, capture_output=True)
            samples.append(time.perf_counter() - t)
    return {"reproduce_s": stats(samples)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shrunk run (fewer repeats, 12 x 12 map)")
    ap.add_argument("--out", default=str(Path(__file__).with_name("results.json")))
    args = ap.parse_args(argv)
    results = {"machine": machine(), "quick": args.quick}
    results["rhs"] = bench_rhs(args.quick)
    results.update(bench_qp(args.quick))
    results.update(bench_phases(args.quick))
    results.update(bench_map(args.quick))
    results.update(bench_running(args.quick))
    results.update(bench_sampled(args.quick))
    results.update(bench_sweep(args.quick))
    results.update(bench_reproduce(args.quick))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    results["process_peak_rss_MB"] = rss
    Path(args.out).write_text(json.dumps(results, indent=2))

    map_key = next(k for k in results if k.startswith("stability_map_") and k.endswith("_s"))
    rows = [
        ("rhs, Pinocchio [us/call]", results["rhs"]["pinocchio"], "rhs_pinocchio_us"),
        ("rhs, lambdified sympy [us/call]", results["rhs"]["symbolic"], None),
        ("one stance phase [ms]", results["stance_ms"], None),
        ("one full step [ms]", results["full_step_ms"], "full_step_ms"),
        ("find_periodic_gait [ms]", results["find_periodic_gait_ms"], None),
        (
            f"{map_key.replace('_s', '').replace('_', ' ')}, 2 processes [s]",
            results[map_key],
            "stability_map_50x50_s" if not args.quick else None,
        ),
        ("biped-slip reproduce [s]", results["reproduce_s"], "reproduce_s"),
        ("find_robot_gait (periodic running gait) [s]", results["find_robot_gait_s"], "find_robot_gait_s"),
        (
            f"run, {results['run_steps']} steps [s]",
            results[f"run_{results['run_steps']}_steps_s"],
            "run_20_steps_s" if not args.quick else None,
        ),
        (
            f"sweep, {results['sweep_cases']} single-step cases, 2 local processes [s]",
            results[f"sweep_{results['sweep_cases']}_local_s"],
            "sweep_1000_local_s" if not args.quick else None,
        ),
        ("sweep, the same cases on a Dask LocalCluster, 2 workers [s]", results["sweep_dask_s"], None),
    ]

    def verdict(key, value):
        if key is None:
            return ""
        op, limit = TARGETS[key]
        ok = {"<": value < limit, "<=": value <= limit, ">": value > limit}[op]
        return f"{op} {limit:g}: {'met' if ok else 'MISSED'}"

    print(
        f"machine: {results['machine']['cpu']}, {results['machine']['cores']} cores, "
        f"Python {results['machine']['python']}, pinocchio {results['machine']['pinocchio']}"
    )
    print("| benchmark | median | min | max | target |\n|---|---|---|---|---|")
    for name, st, key in rows:
        print(f"| {name} | {st['median']:.4g} | {st['min']:.4g} | {st['max']:.4g} | {verdict(key, st['median'])} |")
    ratio = results["rhs"]["ratio"]
    print(f"| rhs ratio sympy / Pinocchio | {ratio:.1f}x | | | |")
    mt = results["rhs"]["model_terms"]
    print(
        f"| model terms only: Pinocchio {mt['pinocchio_us']:.2f} us, sympy {mt['symbolic_us']:.1f} us | "
        f"{mt['ratio']:.1f}x | | | |"
    )
    units = results[f"run_{results['run_steps']}_steps_units"]
    key = "run_20_steps_units" if not args.quick else None
    print(
        f"| run cost, {results['run_steps']} steps, in units of 10000 flight-model crba + nle + CoM Jacobian "
        f"({1e3 * results['cost_unit_s']:.1f} ms) | {units:.1f} | | | {verdict(key, units)} |"
    )
    n = results["run_steps"]
    print(
        f"| run, {n} steps over a blind 5 cm step down: the clearance swing (the default there) / the fold | "
        f"{results['run_rough_clearance_over_fold']:.2f}x | | | clearance "
        f"{results[f'run_{n}_steps_rough_clearance_s']['median']:.2f} s, fold {results[f'run_{n}_steps_rough_fold_s']['median']:.2f} s |"
    )
    for plant in ("pinocchio", "mujoco"):
        r = results[f"sampled_{plant}_wall_over_simulated"]
        key = "sampled_mujoco_wall_over_simulated" if plant == "mujoco" else None
        print(f"| sampled control at 1 kHz on {plant}: wall time / simulated time | {r:.2f} | | | {verdict(key, r)} |")
    dop = results[f"run_{results['run_steps']}_steps_dop853_units"]
    a, b = results["run_rk45"], results["run_dop853"]
    print(
        f"| the same run by DOP853, no step limit, in units | {dop:.1f} | | | "
        f"samples {b['samples']} (RK45 {a['samples']}), rhs {b['rhs_evaluations']} ({a['rhs_evaluations']}), "
        f"sync {b['largest_sync_error']:.1e} ({a['largest_sync_error']:.1e}), landing foot "
        f"{b['largest_landing_foot_speed']:.1e} ({a['largest_landing_foot_speed']:.1e}) m/s, peak torque "
        f"{b['peak_torque']:.2f} ({a['peak_torque']:.2f}) N m |"
    )
    dr = results["sweep_dask_over_local"]
    print(f"| sweep: Dask / local processes | {dr:.2f}x | | | {verdict('sweep_dask_over_local', dr)} |")
    qp = results["qp"]
    print(
        f"| stance rhs, QP law / paper law, 60 N m bounds ({100 * qp['bound_states_solved']:.0f} % of the states "
        f"pose a QP) | {qp['ratio_bound']:.2f}x | | | {verdict('qp_rhs_ratio_bound', qp['ratio_bound'])} |"
    )
    print(
        f"| stance rhs, QP law / paper law, no bound binding | {qp['ratio_no_bound']:.2f}x | | | "
        f"minimax allocation / min-norm {qp['ratio_minimax']:.2f}x; paper law {qp['rhs_us']['paper']['median']:.1f} us |"
    )
    over = results["rhs"]["overhead_ratio"]
    print(f"| rhs overhead: rhs / Pinocchio's calls alone | {over:.1f}x | | | {verdict('rhs_overhead_ratio', over)} |")
    print(
        f"rhs calls: stance {results['stance_ms']['rhs_calls']}, full step {results['full_step_ms']['rhs_calls']}; "
        f"peak Python memory: stance {results['stance_peak_python_memory_MB']:.2f} MB, map (one process) "
        f"{results[[k for k in results if 'map_peak' in k][0]]:.1f} MB; process peak RSS {rss:.0f} MB"
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
