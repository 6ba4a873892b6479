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
import os
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .errors import NoPeriodicGaitError, ParameterError, SlipFallError
from .slip import (POLICIES, IntegrationOptions, SlipParams, polar_to_cartesian, poincare_map,
                   simulate_stance, simulate_step, touchdown_state)

#: Tolerances used for fixed points (tight, so the residual is <= 1e-9).
GAIT_OPTIONS = IntegrationOptions(rtol=1e-12, atol=1e-12)
#: Default forward speed [m/s] and touchdown angle [rad] (CONVENTIONS.md).
DEFAULT_SPEED = 10.0
DEFAULT_TOUCHDOWN_ANGLE = 0.33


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
    verdict: str = "neutral"

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    @property
    def touchdown(self) -> dict:
        a, ld, ad = (float(v) for v in self.section_state)
        return {"alpha": a, "l_dot": ld, "alpha_dot": ad, "vx": float(self.vx), "vy": float(self.vy)}

    def to_dict(self) -> dict:
        eig = sorted(self.eigenvalues, key=lambda z: -abs(z))
        return {
            "speed": self.speed, "touchdown_angle": self.touchdown_angle, "policy": self.policy,
            "slip": {"mass": self.params.mass, "leg_length": self.params.leg_length,
                     "stiffness": self.params.stiffness, "gravity": self.params.gravity},
            "touchdown": self.touchdown,
            "stance_time": self.stance_time, "flight_time": self.flight_time,
            "apex_height": self.apex_height, "peak_force": self.peak_force,
            "residual": self.residual,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "eigenvalue_magnitudes": [float(abs(z)) for z in eig],
            "energy_eigenvalue": float(abs(self.energy_eigenvalue)),
            "max_abs_eigenvalue": self.max_abs_eigenvalue,
            "stable": self.stable, "verdict": self.verdict,
        }


def _check_inputs(speed, touchdown_angle, params, policy):
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ParameterError(f"speed = {speed!r} m/s: it must be a finite number > 0")
    if touchdown_angle is not None and not 0 < touchdown_angle < math.pi / 2:
        raise ParameterError(f"touchdown_angle = {touchdown_angle!r} rad: it must be in (0, pi/2)")
    if policy not in POLICIES:
        raise ParameterError(f"unknown policy {policy!r}: valid policies are {', '.join(POLICIES)}")
    if not isinstance(params, SlipParams):
        raise ParameterError("params must be a SlipParams")


def _symmetry_residual(params, alpha, vx, vy, options):
    """alpha_takeoff + alpha_touchdown (zero for the time-symmetric, periodic stance)."""
    st = simulate_stance(params, touchdown_state(params, alpha, vx, vy), options)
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
    if rho < 1.0 - neutral_tol:
        verdict = "stable"
    elif rho > 1.0 + neutral_tol:
        verdict = "unstable"
    else:
        verdict = "neutral"
    return eig, eig[i_energy], rho, verdict


def map_jacobian(params, section_state, touchdown_angle, policy, options=GAIT_OPTIONS, step=1e-5):
    """Central finite-difference Jacobian of the touchdown-section map at ``section_state``."""
    x = np.asarray(section_state, float)
    J = np.empty((3, 3))
    for j in range(3):
        h = step * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (poincare_map(params, xp, touchdown_angle, policy, options)
                   - poincare_map(params, xm, touchdown_angle, policy, options)) / (2 * h)
    return J


def map_jacobian_variational(params, section_state, touchdown_angle, policy, options=GAIT_OPTIONS):
    """Jacobian of the touchdown-section map from the linearized dynamics (no finite differences).

    The stance's variational equations dPhi/dt = A(x) Phi are integrated with the stance; the
    take-off event l = l0 moves with the initial state, which the saltation term
    f(x_e) (dt_e/dx0) accounts for; the ballistic flight and the touchdown-angle policy are
    differentiated in closed form.
    """
    from scipy.integrate import solve_ivp

    from .slip import slip_accelerations

    m, g, k, l0 = params.mass, params.gravity, params.stiffness, params.leg_length
    kom = k / m

    def rhs(t, z):
        l, a, ld, ad = z[:4]
        f3, f4 = slip_accelerations(l, a, ld, ad, kom, l0, g)
        A = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                      [ad * ad - kom, g * math.sin(a), 0.0, 2 * l * ad],
                      [-(g * math.sin(a) - 2 * ld * ad) / l**2, g * math.cos(a) / l, -2 * ad / l, -2 * ld / l]])
        Phi = z[4:].reshape(4, 4)
        return np.concatenate([[ld, ad, f3, f4], (A @ Phi).ravel()])

    def takeoff(t, z):
        return z[0] - l0

    takeoff.terminal, takeoff.direction = True, 1.0
    x0 = np.array([l0, *np.asarray(section_state, float)])
    sol = solve_ivp(rhs, (0.0, 5.0), np.concatenate([x0, np.eye(4).ravel()]), events=[takeoff], **options.kwargs())
    if not len(sol.t_events[0]):
        raise SlipFallError("the SLIP did not take off: no step map to linearize")
    ze = sol.y_events[0][0]
    xe, Phi = ze[:4], ze[4:].reshape(4, 4)
    fe = np.array([xe[2], xe[3], *slip_accelerations(*xe, kom, l0, g)])
    dte = -Phi[0] / fe[0]  # grad h = e_l: the event time's sensitivity
    dxe = Phi + np.outer(fe, dte)  # saltation: the take-off state on the moving event surface
    l, a, ld, ad = xe
    sa, ca = math.sin(a), math.cos(a)
    y, vx, vy = l * ca, -ld * sa - l * ad * ca, ld * ca - l * ad * sa
    dy = np.array([ca, -l * sa, 0, 0])
    dvx = np.array([-ad * ca, -ld * ca + l * ad * sa, -sa, -l * ca])
    dvy = np.array([-ad * sa, -ld * sa - l * ad * ca, ca, -l * sa])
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


def find_periodic_gait(speed: float = DEFAULT_SPEED, touchdown_angle: float | None = None,
                       apex_height: float | None = None, params: SlipParams | None = None,
                       policy: str = "fixed", options: IntegrationOptions = GAIT_OPTIONS,
                       scan_points: int = 24, neutral_tol: float = 1e-3,
                       with_stability: bool = True) -> PeriodicGait:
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
        touchdown_angle = DEFAULT_TOUCHDOWN_ANGLE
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
        vy = brentq(lambda v: _symmetry_residual(params, touchdown_angle, speed, v, options), a, b,
                    xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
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
    step = simulate_step(params, section, touchdown_angle, policy, options)
    residual = float(np.max(np.abs(step.next_touchdown[1:] - section)))
    if with_stability:
        J = map_jacobian_variational(params, section, touchdown_angle, policy, options)
        eig, e_energy, rho, verdict = _classify(J, neutral_tol)
    else:
        J, eig, e_energy, rho, verdict = np.full((3, 3), np.nan), np.zeros(3, complex), 1.0, float("nan"), "neutral"
    return PeriodicGait(
        params=params, policy=policy, speed=float(speed), touchdown_angle=float(touchdown_angle),
        section_state=section, vx=float(speed), vy=float(vy), stance_time=step.stance.duration,
        flight_time=float(step.flight_time), apex_height=float(step.apex_height), peak_force=step.stance.peak_force,
        residual=residual, jacobian=J, eigenvalues=eig, energy_eigenvalue=e_energy,
        max_abs_eigenvalue=rho, verdict=verdict,
    )


# ---------------------------------------------------------------------------- stability map
@dataclass
class StabilityMap:
    """Existence and stability of periodic gaits over a grid.

    ``max_abs_eigenvalue[i, j]`` is for ``touchdown_angles[j]`` and ``values[i]`` (speeds [m/s]
    or stiffnesses [N/m], named by ``axis``); NaN where no fixed point exists.
    """

    axis: str
    values: np.ndarray
    touchdown_angles: np.ndarray
    max_abs_eigenvalue: np.ndarray
    policy: str
    params: SlipParams
    speed: float | None = None

    @property
    def exists(self) -> np.ndarray:
        return np.isfinite(self.max_abs_eigenvalue)

    @property
    def stable(self) -> np.ndarray:
        return np.where(self.exists, self.max_abs_eigenvalue < 1.0, False)


def batch_periodic_gaits(speeds, touchdown_angles, params: SlipParams, policy: str = "fixed", stiffnesses=None,
                         scan_points: int = 16, iterations: int = 40, fd_step: float = 1e-5):
    """Fixed points and their largest non-energy |eigenvalue| for many cells at once (arrays of one
    shape: speed [m/s], touchdown angle [rad], optionally stiffness [N/m]), vectorized.

    The same search as :func:`find_periodic_gait` (time-symmetric stance, lowest apex, Illinois
    iterations on the touchdown vertical speed, central finite-difference Jacobian of the 3-D
    map), on :func:`~biped_slip.slip.batch_poincare_map`. Returns (vy (B,), max |eigenvalue|
    (B,)), NaN where there is no fixed point.
    """
    from .slip import batch_poincare_map, batch_stance

    vx = np.asarray(speeds, float).ravel()
    alpha = np.broadcast_to(np.asarray(touchdown_angles, float), vx.shape).ravel()
    k = None if stiffnesses is None else np.broadcast_to(np.asarray(stiffnesses, float), vx.shape).ravel()
    B = vx.size
    l0, g = params.leg_length, params.gravity
    sa, ca = np.sin(alpha), np.cos(alpha)

    def residual(vy, cells):
        ld = -vx[cells] * sa[cells] + vy * ca[cells]
        ad = (-vx[cells] * ca[cells] - vy * sa[cells]) / l0
        x_to, _, _ = batch_stance(params, alpha[cells], ld, ad, None if k is None else k[cells])
        l, a, ldt, adt = x_to
        vy_to = ldt * np.cos(a) - l * adt * np.sin(a)
        return np.where(vy_to > 0, a + alpha[cells], np.nan)

    vy_max = math.sqrt(2 * g * 3 * l0) + vx
    grid = -np.exp(np.linspace(np.log(vy_max), np.log(1e-4), scan_points).T)  # (B, G), increasing
    all_cells = np.repeat(np.arange(B), scan_points)
    r = residual(grid.ravel(), all_cells).reshape(B, scan_points)
    ok = np.isfinite(r[:, :-1]) & np.isfinite(r[:, 1:]) & (r[:, :-1] * r[:, 1:] <= 0)
    has = ok.any(axis=1)
    last = scan_points - 2 - np.argmax(ok[:, ::-1], axis=1)  # the bracket with the smallest |vy|
    cells = np.nonzero(has)[0]
    a_, b_ = grid[cells, last[cells]], grid[cells, last[cells] + 1]
    fa, fb = r[cells, last[cells]], r[cells, last[cells] + 1]
    for _ in range(iterations):  # Illinois (regula falsi with halving), vectorized
        if cells.size == 0 or np.all(np.abs(b_ - a_) < 1e-12):
            break
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.where(fb != fa, b_ - fb * (b_ - a_) / (fb - fa), 0.5 * (a_ + b_))
        lo, hi = np.minimum(a_, b_), np.maximum(a_, b_)
        c = np.where((c > lo) & (c < hi), c, 0.5 * (a_ + b_))
        fc = residual(c, cells)
        bad = ~np.isfinite(fc)
        if np.any(bad):
            c = np.where(bad, 0.5 * (a_ + b_), c)
            fc = np.where(bad, residual(c, cells), fc)
        same = np.sign(fc) == np.sign(fb)
        a_, fa = np.where(same, a_, b_), np.where(same, fa * 0.5, fb)
        b_, fb = c, fc
    vy = np.full(B, np.nan)
    if cells.size:
        good = np.isfinite(fb) & (np.abs(fb) < 1e-8)
        vy[cells[good]] = b_[good]
    cells = np.nonzero(np.isfinite(vy))[0]
    rho = np.full(B, np.nan)
    if cells.size:
        x0 = np.array([alpha[cells], -vx[cells] * sa[cells] + vy[cells] * ca[cells],
                       (-vx[cells] * ca[cells] - vy[cells] * sa[cells]) / l0])  # (3, C)
        C = cells.size
        X = np.repeat(x0[:, :, None], 6, axis=2)  # (3, C, 6): +h and -h for each coordinate
        hs = fd_step * np.maximum(1.0, np.abs(x0))
        for j in range(3):
            X[j, :, 2 * j] += hs[j]
            X[j, :, 2 * j + 1] -= hs[j]
        td = np.repeat(alpha[cells], 6)
        kk = None if k is None else np.repeat(k[cells], 6)
        nxt, *_ = batch_poincare_map(params, X[0].ravel(), X[1].ravel(), X[2].ravel(), td, policy, kk)
        nxt = nxt.reshape(3, C, 6)
        J = np.empty((C, 3, 3))
        for j in range(3):
            J[:, :, j] = ((nxt[:, :, 2 * j] - nxt[:, :, 2 * j + 1]) / (2 * hs[j])).T
        finite = np.all(np.isfinite(J), axis=(1, 2))
        mag = np.full((C, 3), np.nan)
        eig = np.linalg.eigvals(J[finite])
        i_energy = np.argmin(np.abs(eig - 1.0), axis=1)
        m_ = np.abs(eig)
        m_[np.arange(eig.shape[0]), i_energy] = -np.inf
        mag[finite] = m_
        rho[cells] = np.where(finite, np.max(np.where(np.isfinite(mag), mag, -np.inf), axis=1), np.nan)
    return vy, rho


def _map_chunk(args):
    axis, values, angles, params, policy, speed = args
    V, A = np.meshgrid(values, angles, indexing="ij")
    if axis == "stiffness":
        _, rho = batch_periodic_gaits(np.full(V.size, speed), A.ravel(), params, policy, stiffnesses=V.ravel())
    else:
        _, rho = batch_periodic_gaits(V.ravel(), A.ravel(), params, policy)
    return rho.reshape(V.shape)


def stability_map(touchdown_angles, speeds=None, stiffnesses=None, speed: float = DEFAULT_SPEED,
                  params: SlipParams | None = None, policy: str = "fixed", processes: int | None = None,
                  progress: bool = True) -> StabilityMap:
    """Self-stability map over touchdown angle x speed (or x stiffness, at ``speed``).

    ``processes`` worker processes (default: all cores); ``progress`` shows a progress bar.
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
    processes = processes or os.cpu_count() or 1
    # rows of the grid in chunks, each chunk one vectorized batch; chunks spread over the processes
    n_chunks = min(values.size, max(1, processes) * 4)
    jobs = [(axis, c, angles, params, policy, speed) for c in np.array_split(values, n_chunks) if c.size]
    from tqdm.auto import tqdm

    bar = tqdm(total=values.size * angles.size, desc=f"stability map ({axis})", unit="cell",
               disable=not progress, leave=False)
    out = []
    if processes > 1 and len(jobs) > 1:
        import multiprocessing as mp

        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context()
        with ctx.Pool(processes) as pool:
            for r in pool.imap(_map_chunk, jobs):
                out.append(r)
                bar.update(r.size)
    else:
        for job in jobs:
            out.append(_map_chunk(job))
            bar.update(out[-1].size)
    bar.close()
    grid = np.vstack(out)
    return StabilityMap(axis, values, angles, grid, policy, params, speed if axis == "stiffness" else None)


def plot_stability_map(smap: StabilityMap, path=None, ax=None):
    """Draw the map: colour = largest |eigenvalue| (stable < 1), grey = no fixed point."""
    import matplotlib

    if path is not None and ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    data = np.ma.masked_invalid(smap.max_abs_eigenvalue)
    cmap = plt.get_cmap("RdYlGn_r").with_extremes(bad="0.85")
    norm = TwoSlopeNorm(vmin=0.0, vcenter=1.0, vmax=3.0)  # |lambda| > 3 saturates
    scale = 1e-3 if smap.axis == "stiffness" else 1.0
    im = ax.pcolormesh(smap.touchdown_angles, smap.values * scale, data, cmap=cmap, norm=norm, shading="nearest")
    if np.any(smap.exists) and smap.values.size > 1 and smap.touchdown_angles.size > 1:
        ax.contour(smap.touchdown_angles, smap.values * scale, np.nan_to_num(smap.max_abs_eigenvalue, nan=10.0),
                   levels=[1.0], colors="k", linewidths=1.2)
    cb = plt.colorbar(im, ax=ax, extend="max")
    cb.set_label("largest |eigenvalue| of the step map (energy mode removed)")
    ax.set_xlabel("touchdown angle alpha_td [rad]")
    ax.set_ylabel("forward speed [m/s]" if smap.axis == "speed" else "leg stiffness k [kN/m]")
    at = f" at {smap.speed:g} m/s" if smap.axis == "stiffness" else ""
    title = f"SLIP self-stability{at} ({smap.policy} touchdown angle); grey: no periodic gait; black: |lambda| = 1"
    ax.set_title(title, fontsize=9)
    if fig is not None:
        fig.tight_layout()
        if path is not None:
            fig.savefig(path)
            plt.close(fig)
    return ax
