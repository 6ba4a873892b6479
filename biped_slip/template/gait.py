"""Periodic SLIP running gaits: fixed points of the step-to-step map and their stability.

The Poincare section is the touchdown state [alpha, l_dot, alpha_dot] (l = l0), the paper's
choice. A periodic gait at forward speed ``vx`` (the horizontal CoM speed, constant in flight)
is found from the stance's time symmetry: a stance that starts at alpha_td and ends at
-alpha_td returns vy -> -vy, so the flight brings the CoM back to the same touchdown state.
That makes the search one-dimensional (touchdown vertical speed, or touchdown angle for a
given apex height); the full 3-D map is then checked at the fixed point (residual) and
linearized through its variational equations (:func:`map_jacobian_variational`), checked
against central finite differences (:func:`map_jacobian`) in the tests.

Energy is conserved, so one eigenvalue of the 3-D map is always 1 (the neighbouring gait at
another energy); the verdict stable / unstable / neutral is taken on the other eigenvalues,
which equal the return map restricted to the energy level (the apex-height map).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .. import defaults
from ..defaults import GAIT_OPTIONS, IntegrationOptions
from ..errors import NoPeriodicGaitError, ParameterError, SlipFallError
from .batch import CONVERGED, NOT_CONVERGED, batch_periodic_gaits
from .coordinates import polar_to_cartesian, polar_to_cartesian_jacobian
from .slip import (
    POLICIES,
    SlipParams,
    poincare_map,
    simulate_slip_stance,
    simulate_slip_step,
    slip_accelerations,
    touchdown_state,
)

#: The verdicts a gait (or a map cell) can get; "unknown" when its stability was not computed,
#: "no_gait" and "not_converged" for map cells without a fixed point.
VERDICTS = ("stable", "neutral", "unstable", "unknown", "no_gait", "not_converged")


def classify_stability(max_abs_eigenvalue: float, neutral_tolerance: float = defaults.NEUTRAL_TOLERANCE) -> str:
    """The one stability criterion (gaits, maps and the CLI): "stable" when the largest non-energy
    abs(eigenvalue) is below 1 - ``neutral_tolerance``, "unstable" above 1 + ``neutral_tolerance``,
    "neutral" in between, "unknown" when it is NaN."""
    if not math.isfinite(max_abs_eigenvalue):
        return "unknown"
    if max_abs_eigenvalue < 1.0 - neutral_tolerance:
        return "stable"
    if max_abs_eigenvalue > 1.0 + neutral_tolerance:
        return "unstable"
    return "neutral"


@dataclass
class PeriodicGait:
    """A SLIP fixed point and its linear stability. Units: SI, angles in rad."""

    params: SlipParams
    policy: str
    speed: float
    touchdown_angle: float
    section_state: np.ndarray  # [alpha, l_dot, alpha_dot]
    vx: float
    vy: float
    stance_time: float
    flight_time: float
    apex_height: float
    peak_force: float
    residual: float
    jacobian: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray = field(repr=False)
    energy_eigenvalue: complex = 1.0
    max_abs_eigenvalue: float = 0.0  # largest |lambda| apart from the energy eigenvalue
    verdict: str = "unknown"

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    @property
    def stride_length(self) -> float:
        """[m] the CoM's travel over one stance and one flight (one step: where the next foot lands)."""
        return float(self.vx * (self.stance_time + self.flight_time))

    @property
    def touchdown(self) -> dict:
        a, ld, ad = (float(v) for v in self.section_state)
        return {"alpha": a, "l_dot": ld, "alpha_dot": ad, "vx": float(self.vx), "vy": float(self.vy)}

    def to_dict(self) -> dict:
        eig = sorted(self.eigenvalues, key=lambda z: -abs(z))
        return {
            "speed": self.speed,
            "touchdown_angle": self.touchdown_angle,
            "policy": self.policy,
            "slip": {
                "mass": self.params.mass,
                "leg_length": self.params.leg_length,
                "stiffness": self.params.stiffness,
                "gravity": self.params.gravity,
            },
            "touchdown": self.touchdown,
            "stance_time": self.stance_time,
            "flight_time": self.flight_time,
            "apex_height": self.apex_height,
            "peak_force": self.peak_force,
            "residual": self.residual,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "eigenvalue_magnitudes": [float(abs(z)) for z in eig],
            "energy_eigenvalue": float(abs(self.energy_eigenvalue)),
            "max_abs_eigenvalue": self.max_abs_eigenvalue,
            "stable": self.stable,
            "verdict": self.verdict,
        }


def _check_inputs(speed, touchdown_angle, params, policy):
    if not (isinstance(speed, numbers.Real) and math.isfinite(speed) and speed > 0):
        raise ParameterError(f"speed = {speed!r} m/s: it must be a finite number > 0")
    if touchdown_angle is not None and not 0 < touchdown_angle < math.pi / 2:
        raise ParameterError(f"touchdown_angle = {touchdown_angle!r} rad: it must be in (0, pi/2)")
    if policy not in POLICIES:
        raise ParameterError(f"unknown policy {policy!r}: valid policies are {', '.join(POLICIES)}")
    if not isinstance(params, SlipParams):
        raise ParameterError("params must be a SlipParams")


def _symmetry_residual(params, alpha, vx, vy, options):
    """alpha_takeoff + alpha_touchdown (zero for the time-symmetric, periodic stance)."""
    st = simulate_slip_stance(params, touchdown_state(params, alpha, vx, vy), options)
    if polar_to_cartesian(*st.takeoff)[3] <= 0:
        raise SlipFallError("takes off moving down")
    return st.takeoff[1] + alpha


def _bracket_roots(fun, grid):
    values = []
    for x in grid:
        try:
            values.append(fun(x))
        except SlipFallError:
            values.append(np.nan)
    values = np.array(values)
    out = []
    for i in range(len(grid) - 1):
        a, b = values[i], values[i + 1]
        if np.isfinite(a) and np.isfinite(b) and a * b <= 0:
            out.append((grid[i], grid[i + 1]))
    return out


def _classify(J, neutral_tol):
    eig = np.linalg.eigvals(J)
    i_energy = int(np.argmin(np.abs(eig - 1.0)))
    rest = np.delete(eig, i_energy)
    rho = float(np.max(np.abs(rest))) if rest.size else 0.0
    return eig, eig[i_energy], rho, classify_stability(rho, neutral_tol)


def central_jacobian(fun, x, step: float = 1e-5) -> np.ndarray:
    """Central finite-difference Jacobian of ``fun`` at ``x``, each step ``step`` max(1, abs(x_j))
    (the SLIP's section map here, the robot's step map in :mod:`biped_slip.sim.running`)."""
    x = np.asarray(x, float)
    columns = []
    for j in range(x.size):
        h = step * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        columns.append((np.asarray(fun(xp)) - np.asarray(fun(xm))) / (2 * h))
    return np.column_stack(columns)


def map_jacobian(params, section_state, touchdown_angle, policy, options=GAIT_OPTIONS, step=1e-5):
    """Central finite-difference Jacobian of the touchdown-section map at ``section_state``."""
    return central_jacobian(lambda x: poincare_map(params, x, touchdown_angle, policy, options), section_state, step)


def map_jacobian_variational(params, section_state, touchdown_angle, policy, options=GAIT_OPTIONS):
    """Jacobian of the touchdown-section map from the linearized dynamics (no finite differences).

    The stance's variational equations dPhi/dt = A(x) Phi are integrated with the stance; the
    take-off event l = l0 moves with the initial state, which the saltation term
    f(x_e) (dt_e/dx0) accounts for; the ballistic flight and the touchdown-angle policy are
    differentiated in closed form.
    """
    from scipy.integrate import solve_ivp

    m, g, k, l0 = params.mass, params.gravity, params.stiffness, params.leg_length
    kom = k / m

    def rhs(t, z):
        l, a, ld, ad = z[:4]
        f3, f4 = slip_accelerations(l, a, ld, ad, kom, l0, g)
        A = np.array(
            [
                [0, 0, 1, 0],
                [0, 0, 0, 1],
                [ad * ad - kom, g * math.sin(a), 0.0, 2 * l * ad],
                [-(g * math.sin(a) - 2 * ld * ad) / l**2, g * math.cos(a) / l, -2 * ad / l, -2 * ld / l],
            ]
        )
        Phi = z[4:].reshape(4, 4)
        return np.concatenate([[ld, ad, f3, f4], (A @ Phi).ravel()])

    def takeoff(t, z):
        return z[0] - l0

    takeoff.terminal, takeoff.direction = True, 1.0
    x0 = np.array([l0, *np.asarray(section_state, float)])
    sol = solve_ivp(rhs, (0.0, 5.0), np.concatenate([x0, np.eye(4).ravel()]), events=[takeoff], **options.ivp())
    if not len(sol.t_events[0]):
        raise SlipFallError("the SLIP did not take off: no step map to linearize")
    ze = sol.y_events[0][0]
    xe, Phi = ze[:4], ze[4:].reshape(4, 4)
    fe = np.array([xe[2], xe[3], *slip_accelerations(*xe, kom, l0, g)])
    dte = -Phi[0] / fe[0]  # grad h = e_l: the event time's sensitivity
    dxe = Phi + np.outer(fe, dte)  # saltation: the take-off state on the moving event surface
    _, y, vx, vy = polar_to_cartesian(*xe)
    _, dy, dvx, dvy = polar_to_cartesian_jacobian(*xe)
    a = xe[1]
    if policy == "fixed":
        an, dan = touchdown_angle, np.zeros(4)
    else:
        an, dan = -a, np.array([0.0, -1.0, 0.0, 0.0])
    sn, cn = math.sin(an), math.cos(an)
    D = vy * vy + 2 * g * (y - l0 * cn)
    if D <= 0:
        raise SlipFallError("the flight apex is below the touchdown height: no step map to linearize")
    r = math.sqrt(D)
    w = -r  # vertical speed at the next touchdown
    dw = -(vy * dvy + g * dy + g * l0 * sn * dan) / r
    dld = -sn * dvx + cn * dw + (-vx * cn - w * sn) * dan
    dad = (-cn * dvx - sn * dw + (vx * sn - w * cn) * dan) / l0
    J_to = np.vstack([dan, dld, dad])  # d(next section) / d(take-off state)
    return J_to @ dxe[:, 1:]


def find_periodic_gait(
    speed: float = defaults.SPEED,
    touchdown_angle: float | None = None,
    apex_height: float | None = None,
    params: SlipParams | None = None,
    policy: str = defaults.SLIP_POLICY,
    options: IntegrationOptions = GAIT_OPTIONS,
    scan_points: int = 24,
    neutral_tol: float = defaults.NEUTRAL_TOLERANCE,
    with_stability: bool = True,
) -> PeriodicGait:
    """The periodic SLIP gait at forward speed ``speed`` [m/s].

    Give either ``touchdown_angle`` [rad] (default 0.33) or ``apex_height`` [m]. Where several
    fixed points exist, the one with the lowest apex is returned.

    Raises
    ------
    ParameterError : non-positive speed, angle outside (0, pi/2), unknown policy.
    NoPeriodicGaitError : no fixed point in the searched range (named in the message).
    """
    params = params or SlipParams()
    if touchdown_angle is not None and apex_height is not None:
        raise ParameterError("give touchdown_angle or apex_height, not both")
    if touchdown_angle is None and apex_height is None:
        touchdown_angle = defaults.TOUCHDOWN_ANGLE
    _check_inputs(speed, touchdown_angle, params, policy)
    g, l0 = params.gravity, params.leg_length

    if touchdown_angle is not None:
        vy_max = math.sqrt(2 * g * 3 * l0) + speed  # searched |vy| range
        grid = -np.geomspace(1e-4, vy_max, scan_points)[::-1]
        brackets = _bracket_roots(lambda vy: _symmetry_residual(params, touchdown_angle, speed, vy, options), grid)
        if not brackets:
            raise NoPeriodicGaitError(
                f"no periodic SLIP gait at speed {speed} m/s, touchdown angle {touchdown_angle} rad "
                f"(k = {params.stiffness:g} N/m, l0 = {l0} m, m = {params.mass} kg): searched touchdown "
                f"vertical speeds from {-vy_max:.3g} to -1e-4 m/s"
            )
        a, b = brackets[-1]  # smallest |vy|: lowest apex
        vy = brentq(
            lambda v: _symmetry_residual(params, touchdown_angle, speed, v, options),
            a,
            b,
            xtol=1e-15,
            rtol=4 * np.finfo(float).eps,
            maxiter=200,
        )
        alpha = touchdown_angle
    else:
        if not (math.isfinite(apex_height) and apex_height > 0):
            raise ParameterError(f"apex_height = {apex_height!r} m: it must be > 0")
        a_min = math.acos(min(1.0, apex_height / l0)) + 1e-9
        grid = np.linspace(a_min, math.pi / 2 - 1e-3, scan_points)

        def res(alpha):
            vy = -math.sqrt(max(0.0, 2 * g * (apex_height - l0 * math.cos(alpha))))
            return _symmetry_residual(params, alpha, speed, vy, options)

        brackets = _bracket_roots(res, grid)
        if not brackets:
            raise NoPeriodicGaitError(
                f"no periodic SLIP gait at speed {speed} m/s with apex height {apex_height} m "
                f"(k = {params.stiffness:g} N/m, l0 = {l0} m): searched touchdown angles "
                f"{a_min:.4f} to {math.pi / 2 - 1e-3:.4f} rad"
            )
        alpha = brentq(res, *brackets[0], xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
        vy = -math.sqrt(2 * g * (apex_height - l0 * math.cos(alpha)))
        touchdown_angle = alpha

    x_td = touchdown_state(params, alpha, speed, vy)
    section = x_td[1:]
    step = simulate_slip_step(params, section, touchdown_angle, policy, options)
    residual = float(np.max(np.abs(step.next_touchdown[1:] - section)))
    if with_stability:
        J = map_jacobian_variational(params, section, touchdown_angle, policy, options)
        eig, e_energy, rho, verdict = _classify(J, neutral_tol)
    else:
        J, eig, e_energy, rho, verdict = np.full((3, 3), np.nan), np.zeros(3, complex), 1.0, float("nan"), "unknown"
    return PeriodicGait(
        params=params,
        policy=policy,
        speed=float(speed),
        touchdown_angle=float(touchdown_angle),
        section_state=section,
        vx=float(speed),
        vy=float(vy),
        stance_time=step.stance.duration,
        flight_time=float(step.flight_time),
        apex_height=float(step.apex_height),
        peak_force=step.stance.peak_force,
        residual=residual,
        jacobian=J,
        eigenvalues=eig,
        energy_eigenvalue=e_energy,
        max_abs_eigenvalue=rho,
        verdict=verdict,
    )


# ---------------------------------------------------------------------------- stability map
@dataclass
class StabilityMap:
    """Existence and stability of periodic gaits over a grid.

    ``max_abs_eigenvalue[i, j]`` is for ``touchdown_angles[j]`` and ``values[i]`` (speeds [m/s]
    or stiffnesses [N/m], named by ``axis``); NaN where no fixed point was found. ``status[i, j]``
    tells why: :data:`~biped_slip.template.batch.CONVERGED`, ``NO_GAIT`` or ``NOT_CONVERGED``.
    """

    axis: str
    values: np.ndarray
    touchdown_angles: np.ndarray
    max_abs_eigenvalue: np.ndarray
    status: np.ndarray
    policy: str
    params: SlipParams
    speed: float | None = None
    neutral_tolerance: float = defaults.NEUTRAL_TOLERANCE

    @property
    def exists(self) -> np.ndarray:
        """Cells with a periodic gait."""
        return self.status == CONVERGED

    @property
    def not_converged(self) -> np.ndarray:
        """Cells where a gait seems to exist but its search did not converge."""
        return self.status == NOT_CONVERGED

    @property
    def verdict(self) -> np.ndarray:
        """Per cell, one of :data:`VERDICTS`, by :func:`classify_stability` (the CLI's criterion)."""
        out = np.full(self.status.shape, "no_gait", dtype=object)
        out[self.status == NOT_CONVERGED] = "not_converged"
        for idx in zip(*np.nonzero(self.exists)):
            out[idx] = classify_stability(float(self.max_abs_eigenvalue[idx]), self.neutral_tolerance)
        return out

    @property
    def stable(self) -> np.ndarray:
        return self.verdict == "stable"

    def counts(self) -> dict:
        """How many cells got each verdict."""
        v = self.verdict
        return {name: int(np.sum(v == name)) for name in VERDICTS if name != "unknown"}


def map_cells(job) -> tuple[np.ndarray, np.ndarray]:
    """One chunk of a stability map, (max abs(eigenvalue), status) of shape (rows, angles): the
    function an executor runs (a plain, picklable module function)."""
    axis, values, angles, params, policy, speed = job
    V, A = np.meshgrid(values, angles, indexing="ij")
    if axis == "stiffness":
        _, rho, status = batch_periodic_gaits(np.full(V.size, speed), A.ravel(), params, policy, stiffnesses=V.ravel())
    else:
        _, rho, status = batch_periodic_gaits(V.ravel(), A.ravel(), params, policy)
    return rho.reshape(V.shape), status.reshape(V.shape)


def stability_map(
    touchdown_angles,
    speeds=None,
    stiffnesses=None,
    speed: float = defaults.SPEED,
    params: SlipParams | None = None,
    policy: str = "fixed",
    executor=None,
    chunks: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> StabilityMap:
    """Self-stability map over touchdown angle x speed (or x stiffness, at ``speed`` [m/s]).

    Parameters
    ----------
    executor : anything with ``map(fn, iterable)`` that keeps the order, e.g. a
        ``concurrent.futures.ProcessPoolExecutor`` or a Dask ``Client.get_executor()``;
        None runs the chunks here, one after another.
    chunks : number of row chunks (default: 4 per executor worker, or 1 without an executor).
    progress : called with the number of cells each finished chunk holds.
    """
    params = params or SlipParams()
    if (speeds is None) == (stiffnesses is None):
        raise ParameterError("give speeds or stiffnesses (one of them)")
    axis = "speed" if speeds is not None else "stiffness"
    values = np.asarray(speeds if speeds is not None else stiffnesses, float)
    angles = np.asarray(touchdown_angles, float)
    if values.size == 0 or angles.size == 0:
        raise ParameterError("the map needs at least one value on each axis")
    if np.any(values <= 0):
        raise ParameterError(f"{axis} values must be > 0")
    if np.any((angles <= 0) | (angles >= math.pi / 2)):
        raise ParameterError("touchdown angles must be in (0, pi/2)")
    if chunks is None:
        workers = getattr(executor, "_max_workers", None) or (2 if executor is not None else 1)
        chunks = 1 if executor is None else 4 * workers
    # rows of the grid in chunks, each chunk one vectorized batch
    jobs = [
        (axis, c, angles, params, policy, speed) for c in np.array_split(values, min(values.size, chunks)) if c.size
    ]
    rho, status = [], []
    for r, st in map(map_cells, jobs) if executor is None else executor.map(map_cells, jobs):
        rho.append(r)
        status.append(st)
        if progress is not None:
            progress(r.size)
    return StabilityMap(
        axis, values, angles, np.vstack(rho), np.vstack(status), policy, params, speed if axis == "stiffness" else None
    )


def most_stable_touchdown_angle(speed: float, angles=None) -> float | None:
    """The rule of the speed study: at each speed the touchdown angle [rad] whose SLIP gait has the
    smallest largest non-energy abs(eigenvalue) (most self-stable), on a grid; None if no gait."""
    angles = np.linspace(0.15, 0.5, 36) if angles is None else np.asarray(angles, float)
    _, rho, status = batch_periodic_gaits(np.full(angles.size, float(speed)), angles, SlipParams())
    ok = status == CONVERGED
    return float(angles[ok][np.argmin(rho[ok])]) if ok.any() else None
