"""The SLIP step map for many states at once: vectorized stance, Poincare map, fixed points.

The fast path behind the stability maps and sweeps. :func:`batch_stance` integrates many
stances with fixed-step RK4 (take-off located on the Hermite interpolant), :func:`batch_poincare_map`
adds the closed-form flight, :func:`batch_periodic_gaits` finds many fixed points and their
stability at once. The references they are tested against are :func:`biped_slip.template.slip.simulate_slip_stance`
and :func:`biped_slip.template.gait.find_periodic_gait`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .coordinates import polar_to_cartesian
from .slip import POLICIES, SlipParams, slip_accelerations, touchdown_state

#: ``status`` of a cell of :func:`batch_periodic_gaits`: a fixed point was found.
CONVERGED = 1
#: No bracket of the fixed-point residual: no periodic gait in the searched range.
NO_GAIT = 0
#: A bracket exists but the iterations did not converge (or the map's Jacobian is not finite).
NOT_CONVERGED = 2


def _batch_f(l, a, ld, ad, k_over_m, l0, g):
    return (ld, ad, *slip_accelerations(l, a, ld, ad, k_over_m, l0, g))


def batch_stance(
    params: SlipParams, alpha, l_dot, alpha_dot, stiffness=None, steps_per_period: int = 400, t_max: float = 2.0
):
    """Many stance phases at once: fixed-step RK4, vectorized over touchdown states.

    Each stance starts at l = l0 with (``alpha``, ``l_dot``, ``alpha_dot``) (arrays of one shape);
    ``stiffness`` [N/m] may be an array too (default ``params.stiffness``). The step is the
    spring period 2 pi sqrt(m/k) over ``steps_per_period``; the take-off (l = l0, l_dot > 0) is
    located inside its step by the cubic Hermite interpolant of the two end states and Newton's
    method, so its error is that of RK4 itself (O(dt^4)), not of the step.

    Returns (takeoff state (4, B): l, alpha, l_dot, alpha_dot; stance time (B,) [s]; minimum leg
    length (B,) [m]); NaN where the SLIP fell or did not take off within ``t_max``. This is the
    fast path of the stability map; :func:`simulate_stance` is the reference.
    """
    alpha, l_dot, alpha_dot = (np.asarray(x, float).ravel() for x in np.broadcast_arrays(alpha, l_dot, alpha_dot))
    B = alpha.size
    k = np.broadcast_to(np.asarray(params.stiffness if stiffness is None else stiffness, float), (B,)).copy()
    m, l0, g = params.mass, params.leg_length, params.gravity
    kom = k / m
    dt = 2 * math.pi / np.sqrt(kom) / steps_per_period  # per cell
    out = np.full((4, B), np.nan)
    t_out = np.full(B, np.nan)
    lmin = np.full(B, l0)
    idx = np.arange(B)
    s = [np.full(B, l0), alpha.copy(), l_dot.copy(), alpha_dot.copy()]
    t = np.zeros(B)
    n_max = int(math.ceil(t_max / float(np.min(dt)))) + 1
    for _ in range(n_max):
        if idx.size == 0:
            break
        h, ko = dt[idx], kom[idx]
        f0 = _batch_f(*s, ko, l0, g)
        k1 = f0
        k2 = _batch_f(*(x + 0.5 * h * d for x, d in zip(s, k1)), ko, l0, g)
        k3 = _batch_f(*(x + 0.5 * h * d for x, d in zip(s, k2)), ko, l0, g)
        k4 = _batch_f(*(x + h * d for x, d in zip(s, k3)), ko, l0, g)
        s1 = [x + h / 6.0 * (a + 2 * b + 2 * c + d) for x, a, b, c, d in zip(s, k1, k2, k3, k4)]
        lmin[idx] = np.minimum(lmin[idx], s1[0])
        crossed = (s1[0] >= l0) & (s[0] < l0)
        fallen = (s1[0] * np.cos(s1[1]) <= 0) | (s1[0] < 0.05 * l0) | ~np.isfinite(s1[0])
        if np.any(crossed):
            c = np.nonzero(crossed)[0]
            hc = h[c]
            f1 = _batch_f(*(x[c] for x in s1), ko[c], l0, g)
            y0 = [x[c] for x in s]
            y1 = [x[c] for x in s1]
            d0 = [x[c] for x in f0]
            th = (l0 - y0[0]) / (y1[0] - y0[0])  # linear guess, then Newton on the Hermite cubic
            for _ in range(6):
                h00, h10, h01, h11 = (
                    2 * th**3 - 3 * th**2 + 1,
                    th**3 - 2 * th**2 + th,
                    -2 * th**3 + 3 * th**2,
                    th**3 - th**2,
                )
                p = h00 * y0[0] + h10 * hc * d0[0] + h01 * y1[0] + h11 * hc * f1[0]
                dp = (
                    (6 * th**2 - 6 * th) * y0[0]
                    + (3 * th**2 - 4 * th + 1) * hc * d0[0]
                    + (-6 * th**2 + 6 * th) * y1[0]
                    + (3 * th**2 - 2 * th) * hc * f1[0]
                )
                th = np.clip(th - (p - l0) / dp, 0.0, 1.0)
            h00, h10, h01, h11 = (
                2 * th**3 - 3 * th**2 + 1,
                th**3 - 2 * th**2 + th,
                -2 * th**3 + 3 * th**2,
                th**3 - th**2,
            )
            for i in range(4):
                out[i, idx[c]] = h00 * y0[i] + h10 * hc * d0[i] + h01 * y1[i] + h11 * hc * f1[i]
            out[0, idx[c]] = l0
            t_out[idx[c]] = t[c] + th * hc
        keep = ~(crossed | fallen)
        idx = idx[keep]
        s = [x[keep] for x in s1]
        t = t[keep] + h[keep]
    return out, t_out, lmin


def batch_poincare_map(
    params: SlipParams,
    alpha,
    l_dot,
    alpha_dot,
    touchdown_angle=None,
    policy: str = "fixed",
    stiffness=None,
    steps_per_period: int = 400,
):
    """:func:`poincare_map` for many section states at once (see :func:`batch_stance`).

    Returns (next section (3, B), take-off state (4, B), stance time (B,), flight time (B,),
    minimum leg length (B,)); NaN where there is no next touchdown.
    """
    alpha = np.asarray(alpha, float).ravel()
    td = alpha if touchdown_angle is None else np.broadcast_to(np.asarray(touchdown_angle, float), alpha.shape)
    x_to, t_st, lmin = batch_stance(params, alpha, l_dot, alpha_dot, stiffness, steps_per_period)
    l, a, ld, ad = x_to
    _, y, vx, vy = polar_to_cartesian(l, a, ld, ad)
    if policy == "fixed":
        a_next = np.array(td, float)
    elif policy == "mirror":
        a_next = -a
    else:
        raise ParameterError(f"unknown touchdown policy {policy!r}: valid policies are {', '.join(POLICIES)}")
    g, l0 = params.gravity, params.leg_length
    with np.errstate(invalid="ignore"):
        disc = vy * vy + 2 * g * (y - l0 * np.cos(a_next))
        ok = (vy > 0) & (disc >= 0) & (a_next > 0) & (a_next < math.pi / 2)
        tf = np.where(ok, (vy + np.sqrt(np.where(ok, disc, 0.0))) / g, np.nan)
        vy_td = vy - g * tf
        _, _, l_dot_td, alpha_dot_td = touchdown_state(params, a_next, vx, vy_td)
        nxt = np.array([np.where(ok, a_next, np.nan), l_dot_td, alpha_dot_td])
    return nxt, x_to, t_st, tf, lmin


def batch_periodic_gaits(
    speeds,
    touchdown_angles,
    params: SlipParams,
    policy: str = "fixed",
    stiffnesses=None,
    scan_points: int = 16,
    iterations: int = 40,
    fd_step: float = 1e-5,
    residual_tolerance: float = 1e-8,
):
    """Fixed points and their largest non-energy abs(eigenvalue) for many cells at once (arrays of one
    shape: speed [m/s], touchdown angle [rad], optionally stiffness [N/m]), vectorized.

    The same search as :func:`find_periodic_gait` (time-symmetric stance, lowest apex, Illinois
    iterations on the touchdown vertical speed, central finite-difference Jacobian of the 3-D
    map), on :func:`batch_poincare_map`. Returns (vy (B,), max abs(eigenvalue) (B,), status (B,)):
    vy and the eigenvalue are NaN where there is no fixed point; ``status`` is :data:`CONVERGED`,
    :data:`NO_GAIT` (no bracket of the symmetry residual) or :data:`NOT_CONVERGED` (a bracket, but
    the iterations did not bring the residual below ``residual_tolerance`` [rad], or the map's
    Jacobian there is not finite).
    """
    vx = np.asarray(speeds, float).ravel()
    alpha = np.broadcast_to(np.asarray(touchdown_angles, float), vx.shape).ravel()
    k = None if stiffnesses is None else np.broadcast_to(np.asarray(stiffnesses, float), vx.shape).ravel()
    B = vx.size
    l0, g = params.leg_length, params.gravity

    def residual(vy, cells):
        _, _, ld, ad = touchdown_state(params, alpha[cells], vx[cells], vy)
        x_to, _, _ = batch_stance(params, alpha[cells], ld, ad, None if k is None else k[cells])
        vy_to = polar_to_cartesian(*x_to)[3]
        return np.where(vy_to > 0, x_to[1] + alpha[cells], np.nan)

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
        # only the cells still open iterate, so a cell's result does not depend on its batch
        live = np.nonzero(np.abs(b_ - a_) >= 1e-12)[0]
        if live.size == 0:
            break
        a, b, f_a, f_b = a_[live], b_[live], fa[live], fb[live]
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.where(f_b != f_a, b - f_b * (b - a) / (f_b - f_a), 0.5 * (a + b))
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        c = np.where((c > lo) & (c < hi), c, 0.5 * (a + b))
        fc = residual(c, cells[live])
        bad = ~np.isfinite(fc)
        if np.any(bad):
            c = np.where(bad, 0.5 * (a + b), c)
            fc = np.where(bad, residual(c, cells[live]), fc)
        same = np.sign(fc) == np.sign(f_b)
        a_[live], fa[live] = np.where(same, a, b), np.where(same, f_a * 0.5, f_b)
        b_[live], fb[live] = c, fc
    vy = np.full(B, np.nan)
    status = np.full(B, NO_GAIT, dtype=np.int8)
    status[cells] = NOT_CONVERGED
    if cells.size:
        good = np.isfinite(fb) & (np.abs(fb) < residual_tolerance)
        vy[cells[good]] = b_[good]
    cells = np.nonzero(np.isfinite(vy))[0]
    rho = np.full(B, np.nan)
    if cells.size:
        x0 = touchdown_state(params, alpha[cells], vx[cells], vy[cells])[1:]  # (3, C)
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
        status[cells[finite]] = CONVERGED
    return vy, rho, status
