"""Design studies: the paper's untested claims, each a function that returns a JSON-ready dict.

* :func:`gear_ratio_study` - "lowering the gear ratio reduces the rotor inertia's effect but it
  reduces the output torque as well": peak motor torque and power against Kg, per variant;
* :func:`speed_study` - "impossible ... to run with human running high speeds using available
  electric motors": what running needs against speed, and how far a motor
  (:class:`~biped_slip.records.ActuatorLimits`, default :func:`paper_motor`) runs it;
* :func:`springs_study` - "by optimizing springs stiffness the energy efficiency can be improved":
  the parallel stiffnesses that minimize peak torque, and separately positive motor work;
* :func:`paper_posture_study` - which touchdown posture reproduces both of the paper's no-spring
  peaks (74 N m with rotor inertia, 27 N m without) at once;
* ``robustness`` (:func:`~biped_slip.terrain.robustness.robustness_study`) - the largest single step
  down and up the robot survives, blind and with the ground known;
* ``random-ground`` (:func:`~biped_slip.terrain.random_study.random_ground_study`) - the largest
  amplitude of a random ground every seed's 100-step run survives.

Every study runs its cases through :mod:`biped_slip.sweeps` (one row per case, failures as rows).
"""

from __future__ import annotations

import math

import numpy as np

from . import defaults
from .errors import ParameterError
from .parallel import pool_map, process_pool
from .records import ActuatorLimits
from .sweeps import CaseSpec, evaluate_case, motor_values
from .sweeps.cases import LIMIT_FIELDS


def _peaks(row: dict):
    """(largest peak torque [N m], largest peak power [W], total positive work [J]) of a row."""
    return (
        max(motor_values(row, "peak_torque")),
        max(motor_values(row, "peak_power")),
        sum(motor_values(row, "positive_work")),
    )


def _run(specs, workers: int | None, chunksize: int = 4):
    """Rows of ``specs`` in their order (local processes when there are many)."""
    if workers in (None, 1) or len(specs) < 8:
        return [evaluate_case(s) for s in specs]
    with process_pool(workers) as pool:
        return pool_map(pool, evaluate_case, specs, chunksize)


# ---------------------------------------------------------------------------- the motor
def paper_motor() -> ActuatorLimits:
    """The studies' motor: a DC motor whose torque-speed line peaks at the paper's 50 kW, stall
    torque :data:`~biped_slip.defaults.MOTOR_STALL_TORQUE` (assumed; the paper gives none) and
    no-load speed 4 P / stall torque (:data:`~biped_slip.defaults.MOTOR_NO_LOAD_SPEED`)."""
    return ActuatorLimits(stall_torque=defaults.MOTOR_STALL_TORQUE, no_load_speed=defaults.MOTOR_NO_LOAD_SPEED)


def _limit_fields(motor: ActuatorLimits | None) -> dict:
    """The CaseSpec fields of a motor (every motor the same)."""
    if motor is None:
        return {}
    return {case: getattr(motor, lim) for case, lim in LIMIT_FIELDS.items()}


def _motor_dict(motor: ActuatorLimits) -> dict:
    return {**motor.to_dict(), "largest_power": _line_power(motor)}


def _line_power(motor: ActuatorLimits) -> float | None:
    """[W] the largest u omega the motor gives (its power bound, or its line's peak, stall x w0 / 4)."""
    line = motor.stall_torque * motor.no_load_speed / 4 if math.isfinite(motor.no_load_speed) else math.inf
    p = min(motor.peak_power, line)
    return p if math.isfinite(p) else None


# ---------------------------------------------------------------------------- gear ratio
def gear_ratio_study(
    ratios=None,
    variants=("parallel", "nospring", "series"),
    speed: float = defaults.SPEED,
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE,
    rotor_inertia: float = defaults.ROTOR_INERTIA,
    workers: int | None = 2,
    motor: ActuatorLimits | None = None,
) -> dict:
    """Peak motor torque [N m] and power [W] against the gear ratio, per variant (the series robot
    with the dynamic extension, 3000 N m/rad); the torque-optimal ratio per variant.

    With a ``motor``: how much of the motor the synchronized stance needs at each ratio
    (``peak_utilization``, the torques against the motor's bounds at their rotor speeds; the robot
    runs unbounded so values above 1 say by how much it would not fit) and the ratios where it
    fits (``feasible_gear_ratios``, their range ``feasible_range``): a high Kg spins the rotor
    into the no-load speed, a low one asks more torque than the stall torque."""
    ratios = np.geomspace(5, 200, 24) if ratios is None else np.asarray(ratios, float)
    out = {
        "speed": speed,
        "touchdown_angle": touchdown_angle,
        "rotor_inertia": rotor_inertia,
        "gear_ratios": ratios.tolist(),
        "motor": None if motor is None else _motor_dict(motor),
        "variants": {},
    }
    for variant in variants:
        extra = dict(controller="dynamic-extension", series_stiffness=3000.0) if variant == "series" else {}
        specs = [
            CaseSpec(
                variant=variant,
                gear_ratio=float(k),
                speed=speed,
                touchdown_angle=touchdown_angle,
                rotor_inertia=rotor_inertia,
                enforce_limits=False,
                **_limit_fields(motor),
                **extra,
            )
            for k in ratios
        ]
        rows = _run(specs, workers)
        torque = [_peaks(r)[0] for r in rows]
        power = [_peaks(r)[1] for r in rows]
        finite = np.isfinite(torque)
        best = int(np.nanargmin(np.where(finite, torque, np.nan))) if finite.any() else None
        entry = {
            "peak_torque": torque,
            "peak_power": power,
            "peak_rotor_speed": [max(motor_values(r, "peak_rotor_speed")) for r in rows],
            "end": [r["end"] for r in rows],
            "optimal_gear_ratio": None if best is None else float(ratios[best]),
            "optimal_peak_torque": None if best is None else float(torque[best]),
            "peak_power_at_optimum": None if best is None else float(power[best]),
        }
        if motor is not None:
            share = [r["peak_utilization"] if r["end"] in ("takeoff", "completed") else math.nan for r in rows]
            fits = [float(k) for k, u in zip(ratios, share) if u <= 1.0]
            entry.update(
                peak_utilization=share,
                feasible_gear_ratios=fits,
                feasible_range=[min(fits), max(fits)] if fits else None,
                feasible_range_interpolated=_crossings(ratios, share) if fits else None,
            )
        out["variants"][variant] = entry
    return out


def _crossings(ratios, share) -> list:
    """[lowest, highest] Kg where the share of the motor crosses 1, interpolated linearly in
    log(Kg) between the grid's ratios on either side (a grid end where it does not cross)."""
    k, u = np.log(np.asarray(ratios, float)), np.asarray(share, float)
    inside = np.flatnonzero(u <= 1.0)
    lo_i, hi_i = int(inside[0]), int(inside[-1])

    def cross(i, j):
        if not (0 <= j < u.size and math.isfinite(u[j])):
            return float(np.exp(k[i]))
        return float(np.exp(k[i] + (1.0 - u[i]) * (k[j] - k[i]) / (u[j] - u[i])))

    return [cross(lo_i, lo_i - 1), cross(hi_i, hi_i + 1)]


# ---------------------------------------------------------------------------- speed and motors
def most_stable_touchdown_angle(speed: float, angles=None) -> float | None:
    """The rule of the speed study: at each speed the touchdown angle [rad] whose SLIP gait has the
    smallest largest non-energy abs(eigenvalue) (most self-stable), on a grid; None if no gait."""
    from .slip import SlipParams
    from .slip_batch import CONVERGED, batch_periodic_gaits

    angles = np.linspace(0.15, 0.5, 36) if angles is None else np.asarray(angles, float)
    _, rho, status = batch_periodic_gaits(np.full(angles.size, float(speed)), angles, SlipParams())
    ok = status == CONVERGED
    return float(angles[ok][np.argmin(rho[ok])]) if ok.any() else None


def speed_study(
    speeds=None,
    gear_ratios: dict | None = None,
    motor: ActuatorLimits | None = None,
    variants=("parallel", "nospring"),
    steps: int = defaults.STEPS,
    workers: int | None = 2,
) -> dict:
    """Can it run with these motors? Against speed (3 to 12 m/s; the touchdown angle per speed by
    :func:`most_stable_touchdown_angle`), at the gear ratios ``gear_ratios`` {variant: Kg}
    (default: the description's, ATRIAS's 50; the stance's torque-optimal ratio of
    :func:`gear_ratio_study` is no running gait's: at Kg 25 the parallel robot's periodic-gait
    search lands on a gait that falls), every motor ``motor`` (default :func:`paper_motor`):

    * what running needs: the peak torque and power of an unbounded run (2 steps of the periodic
      gait), and how much of the motor that is (``peak_utilization``; above 1: more than it gives);
    * what the motor does: ``steps`` steps with the motors' bounds (the paper's law clipped to
      them, the flights reshaped to fit; ``steps_completed``, ``end``, the time at a bound);
    * ``fastest_feasible_speed``: the fastest speed at which all ``steps`` complete with the
      motor's bounds; ``fastest_unsaturated_speed``: the fastest whose unbounded run fits the motor.
    """
    motor = motor or paper_motor()
    speeds = np.linspace(3, 12, 10) if speeds is None else np.asarray(speeds, float)
    if gear_ratios is None:
        gear_ratios = dict.fromkeys(variants, defaults.GEAR_RATIO)
    angles = [most_stable_touchdown_angle(v) for v in speeds]
    out = {
        "speeds": speeds.tolist(),
        "touchdown_angles": angles,
        "motor": _motor_dict(motor),
        "gear_ratios": gear_ratios,
        "steps": int(steps),
        "variants": {},
    }
    where = [i for i, a in enumerate(angles) if a is not None]

    def spec(variant, i, **kw):
        return CaseSpec(
            variant=variant,
            speed=float(speeds[i]),
            touchdown_angle=angles[i],
            gear_ratio=float(gear_ratios[variant]),
            controller="run",
            **_limit_fields(motor),
            **kw,
        )

    # every case in one batch, so the workers share them all
    specs = [spec(v, i, steps=2, enforce_limits=False) for v in variants for i in where]
    specs += [spec(v, i, steps=int(steps)) for v in variants for i in where]
    rows = _run(specs, workers, chunksize=1)  # runs differ in cost: one at a time balances the workers
    k = len(variants) * len(where)
    for j, variant in enumerate(variants):
        needs = rows[j * len(where) : (j + 1) * len(where)]
        runs = rows[k + j * len(where) : k + (j + 1) * len(where)]
        entry: dict = {key: [None] * speeds.size for key in _SPEED_KEYS}
        for i, need, r in zip(where, needs, runs):
            t, p, _ = _peaks(need)
            ok = need["end"] == "completed"
            entry["peak_torque"][i] = t if ok and math.isfinite(t) else None
            entry["peak_power"][i] = p if ok and math.isfinite(p) else None
            entry["peak_utilization"][i] = need["peak_utilization"] if ok else None
            entry["steps_completed"][i] = int(r["steps_completed"])
            entry["end"][i] = r["end"]
            entry["saturated_time"][i] = max(motor_values(r, "saturated_time"))
            entry["peak_torque_bounded"][i] = _peaks(r)[0] if r["steps_completed"] else None
            entry["peak_utilization_bounded"][i] = r["peak_utilization"] if r["steps_completed"] else None
        fits = [v for v, n in zip(speeds, entry["steps_completed"]) if n == steps]
        unsat = [v for v, u in zip(speeds, entry["peak_utilization"]) if u is not None and u <= 1.0]
        entry["fastest_feasible_speed"] = float(max(fits)) if fits else None
        entry["fastest_unsaturated_speed"] = float(max(unsat)) if unsat else None
        out["variants"][variant] = entry
    return out


#: The per-speed lists of a speed study's variant.
_SPEED_KEYS = (
    "peak_torque",
    "peak_power",
    "peak_utilization",
    "steps_completed",
    "end",
    "saturated_time",
    "peak_torque_bounded",
    "peak_utilization_bounded",
)


# ---------------------------------------------------------------------------- springs
def springs_study(
    objective: str = "peak_torque",
    speed: float = defaults.SPEED,
    touchdown_angle: float = defaults.TOUCHDOWN_ANGLE,
    maxiter: int = 120,
) -> dict:
    """The parallel robot's hip, stance-knee and swing-knee stiffnesses [N m/rad] (free angles as
    in the description) that minimize ``objective``: "peak_torque" (the largest peak abs(u) [N m]) or
    "positive_work" (positive motor work per step [J]); Nelder-Mead on log-stiffness from the
    paper's 200 / 1000 / 500."""
    from scipy.optimize import minimize

    if objective not in ("peak_torque", "positive_work"):
        raise ParameterError(f"objective {objective!r}: peak_torque or positive_work")
    which = 0 if objective == "peak_torque" else 2

    def row(log_k):
        k = np.exp(log_k)
        return evaluate_case(
            CaseSpec(
                variant="parallel",
                speed=speed,
                touchdown_angle=touchdown_angle,
                hip_stiffness=float(k[0]),
                knee_stiffness_stance=float(k[1]),
                knee_stiffness_swing=float(k[2]),
            )
        )

    def cost(log_k):
        value = _peaks(row(log_k))[which]
        return value if math.isfinite(value) else 1e9

    x0 = np.log([200.0, 1000.0, 500.0])
    paper = _peaks(row(x0))
    res = minimize(cost, x0, method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-3, "fatol": 1e-4})
    best = _peaks(row(res.x))
    return {
        "objective": objective,
        "speed": speed,
        "touchdown_angle": touchdown_angle,
        "paper_stiffness": [200.0, 1000.0, 500.0],
        "optimal_stiffness": np.exp(res.x).tolist(),
        "paper": {"peak_torque": paper[0], "peak_power": paper[1], "positive_work": paper[2]},
        "optimum": {"peak_torque": best[0], "peak_power": best[1], "positive_work": best[2]},
        "evaluations": int(res.nfev),
        "converged": bool(res.success),
    }


# ---------------------------------------------------------------------------- the paper's posture
def _posture_for_swing_leg(biped, q3, q4, rho, gamma, guess):
    """q1, q2 [rad] putting the CoM at (rho, gamma) with the swing leg at (q3, q4) (Gauss-Newton)."""
    from .com_polar import com_polar

    x = np.array(guess, float)
    data = biped.model.createData()
    for _ in range(30):
        q = biped.to_pinocchio(np.array([x[0], x[1], q3, q4]))
        p = com_polar(biped.model, data, q, np.zeros(4))
        r = np.array([p.rho - rho, p.gamma - gamma])
        if np.max(np.abs(r)) < 1e-12:
            return x
        J = np.vstack([p.jacobian_rho @ biped.T, p.jacobian_gamma @ biped.T])[:, :2]
        x = x - np.linalg.lstsq(J, r, rcond=None)[0]
    return None


def paper_posture_study(n: int = 16, q3_range=(-0.8, 0.4), q4_range=(-2.2, -0.2), targets=(74.0, 27.0)) -> dict:
    """Over touchdown postures with the CoM at the SLIP's touchdown point, parametrized by the swing
    leg (q3, q4) on an n x n grid (q1, q2 then solved), the no-spring robot's peak motor torque with
    rotor inertia and without (the paper's 74 and 27 N m): both maps, the posture whose two peaks
    are nearest the paper's (relative residuals), and how sensitive they are there [N m/rad]."""
    from .control import biped_law
    from .gait import find_periodic_gait
    from .initial_state import touchdown_velocity
    from .model import build_biped
    from .sim import simulate_robot_stance

    gait = find_periodic_gait()
    slip = gait.params
    x = np.array([slip.leg_length, *gait.section_state])
    from .slip import polar_to_cartesian

    v = polar_to_cartesian(*x)[2:]
    robots = {"with": build_biped("nospring"), "without": build_biped("nospring", rotor_inertia=0.0)}
    Q3, Q4 = np.linspace(*q3_range, n), np.linspace(*q4_range, n)
    peaks = {k: np.full((n, n), np.nan) for k in robots}
    postures = np.full((n, n, 4), np.nan)
    guess = (0.85, -1.05)

    def peak(b, q):
        try:
            qd = touchdown_velocity(b, q, v)
            st = simulate_robot_stance(b, q, qd, x, slip, law=biped_law(b, slip), record=True)
        except Exception:  # noqa: BLE001 - an unreachable or singular posture is a gap in the map
            return math.nan
        if st.end != "takeoff":
            return math.nan
        return float(np.max(np.abs(st.outputs(biped_law(b, slip))[0])))

    for i, q3 in enumerate(Q3):
        for j, q4 in enumerate(Q4):
            sol = _posture_for_swing_leg(robots["with"], q3, q4, x[0], x[1], guess)
            if sol is None or sol[1] > 0:
                continue
            q = np.array([sol[0], sol[1], q3, q4])
            postures[i, j] = q
            for k, b in robots.items():
                peaks[k][i, j] = peak(b, q)
    res = np.hypot(peaks["with"] / targets[0] - 1, peaks["without"] / targets[1] - 1)
    if not np.any(np.isfinite(res)):
        raise ParameterError("no posture on the grid completes a stance")
    i, j = np.unravel_index(np.nanargmin(res), res.shape)
    # refine the best cell: Nelder-Mead on (q3, q4)
    from scipy.optimize import minimize

    def residual(z):
        sol = _posture_for_swing_leg(robots["with"], z[0], z[1], x[0], x[1], postures[i, j, :2])
        if sol is None or sol[1] > 0:
            return 10.0
        q = np.array([sol[0], sol[1], z[0], z[1]])
        a, b = peak(robots["with"], q), peak(robots["without"], q)
        return float(np.hypot(a / targets[0] - 1, b / targets[1] - 1)) if math.isfinite(a + b) else 10.0

    fine = minimize(residual, [Q3[i], Q4[j]], method="Nelder-Mead", options={"maxiter": 60, "xatol": 1e-4})
    sol = _posture_for_swing_leg(robots["with"], fine.x[0], fine.x[1], x[0], x[1], postures[i, j, :2])
    best_q = np.array([sol[0], sol[1], fine.x[0], fine.x[1]])
    best = [peak(robots["with"], best_q), peak(robots["without"], best_q)]
    dq3, dq4 = Q3[1] - Q3[0], Q4[1] - Q4[0]
    sens = {
        k: [float(np.gradient(peaks[k], dq3, axis=0)[i, j]), float(np.gradient(peaks[k], dq4, axis=1)[i, j])]
        for k in peaks
    }
    return {
        "targets": list(targets),
        "q3": Q3.tolist(),
        "q4": Q4.tolist(),
        "peak_with_rotor": peaks["with"].tolist(),
        "peak_without_rotor": peaks["without"].tolist(),
        "best_posture": best_q.tolist(),
        "best_peaks": best,
        "best_relative_residuals": [best[0] / targets[0] - 1, best[1] / targets[1] - 1],
        "sensitivity_N_m_per_rad": sens,
    }


# ---------------------------------------------------------------------------- the studies by name
#: The design studies ``biped-slip study NAME`` runs.
STUDIES = ("gear-ratio", "speed", "springs", "paper-posture", "robustness", "random-ground")


def design_study(
    name: str,
    small: bool = False,
    workers: int | None = defaults.STUDY_WORKERS,
    motor: ActuatorLimits | None = None,
    speeds=None,
) -> dict:
    """Run the design study ``name`` (one of :data:`STUDIES`); ``small`` shrinks it (for tests and
    a quick look: 4 gear ratios, 2 speeds with 3 steps, 10 Nelder-Mead iterations, a 4 x 4 posture
    grid; the terrain studies as :func:`~biped_slip.terrain.robustness.terrain_study` shrinks them).
    ``motor``: the gear-ratio and speed studies' motor (default :func:`paper_motor`), and the
    terrain studies' (default none: no limits). ``speeds`` [m/s]: the speed and robustness
    studies' speeds instead of their own (the others have none to choose)."""
    given, motor = motor, motor or paper_motor()
    if speeds is not None:
        from .terrain.robustness import check_speeds

        if name not in ("speed", "robustness"):
            raise ParameterError(f"speeds: the {name} study has no speeds to choose (the speed and robustness ones do)")
        speeds = check_speeds(speeds)
    if name == "gear-ratio":
        return gear_ratio_study(ratios=[10.0, 25.0, 50.0, 100.0] if small else None, workers=workers, motor=motor)
    if name == "speed":
        return speed_study(
            speeds=list(speeds) if speeds is not None else ([6.0, 10.0] if small else None),
            motor=motor,
            workers=workers,
            steps=3 if small else defaults.STEPS,
        )
    if name == "springs":
        return {"studies": [springs_study(o, maxiter=10 if small else 400) for o in ("peak_torque", "positive_work")]}
    if name == "paper-posture":
        return paper_posture_study(n=4 if small else 16, q3_range=(-1.2, 0.9), q4_range=(-2.6, -0.1))
    if name in ("robustness", "random-ground"):
        from .terrain.robustness import terrain_study

        return terrain_study(name, small, workers, given, speeds)
    raise ParameterError(f"unknown study {name!r}: one of {', '.join(STUDIES)}")


def study_figure(name: str, d: dict):
    """The figure of study ``name`` from its result ``d``."""
    from . import plots

    return {
        "gear-ratio": plots.gear_ratio_study,
        "speed": plots.speed_study,
        "springs": lambda x: plots.springs_study(x["studies"]),
        "paper-posture": plots.paper_posture_study,
        "robustness": plots.robustness_study,
        "random-ground": plots.random_ground_study,
    }[name](d)


def describe_study(name: str, d: dict) -> str:
    """One line that says what study ``name`` found."""
    if name == "gear-ratio":
        return ", ".join(
            f"{v}: Kg {r['optimal_gear_ratio']:.0f} -> {r['optimal_peak_torque']:.1f} N m"
            + (
                f", fits the motor for Kg {r['feasible_range_interpolated'][0]:.1f} to "
                f"{r['feasible_range_interpolated'][1]:.1f}"
                if r.get("feasible_range")
                else ", fits the motor nowhere"
            )
            for v, r in d["variants"].items()
        )
    if name == "speed":
        return ", ".join(
            f"{v}: fastest with the motor {r['fastest_feasible_speed'] or 'none'} m/s "
            f"(unsaturated {r['fastest_unsaturated_speed'] or 'none'})"
            for v, r in d["variants"].items()
        )
    if name in ("robustness", "random-ground"):
        from .terrain import random_study, robustness

        return (robustness if name == "robustness" else random_study).describe(d)
    if name == "springs":
        return "; ".join(
            f"min {r['objective']}: {[round(k) for k in r['optimal_stiffness']]} N m/rad" for r in d["studies"]
        )
    return (
        f"best posture {[round(q, 3) for q in d['best_posture']]} rad: peaks {d['best_peaks'][0]:.1f} / "
        f"{d['best_peaks'][1]:.1f} N m (paper 74 / 27)"
    )
