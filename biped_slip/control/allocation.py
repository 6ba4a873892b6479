"""What the synchronization law does with the null space of B'.

Three motors and two CoM constraints leave B' (2 x nu) a null space: every u = u0 + N s with u0 the
minimum-norm solution pinv(B') r and N a basis of the null space gives the same polar
accelerations. The paper spends it on the minimum 2-norm (s = 0: :data:`MIN_NORM`). Here:

* :func:`minimax_shift` - the s that makes the largest weighted motor torque max_i abs(u_i) / w_i
  as small as the null space allows (:data:`MINIMAX`). For a one-dimensional null space (three
  motors) f(s) = max_i abs(a_i + s b_i) is convex and piecewise linear: its minimum is where two of
  the lines +-(a_i + s b_i) cross (or where one line crosses zero), so checking those few
  candidates is exact; a larger null space is a linear program (scipy's HiGHS).
* ``minimax-planned`` - the minimax shift plus a profile delta(t) [N m] over the stance, planned
  over the whole stance so that the peak is lower than instant by instant
  (:func:`~biped_slip.running.null_space.plan_shift_profile`);
* :func:`shift_interval` - the shifts s (one-dimensional null space) that keep lo <= u0 + s n <= hi:
  where that interval is not empty, the synchronization stays exact within the motor bounds.

All in Python floats for three motors (these run at every right-hand side evaluation).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

MIN_NORM = "min-norm"
MINIMAX = "minimax"
#: minimax plus a null-space shift planned over the whole stance
#: (:func:`~biped_slip.running.null_space.plan_shift_profile`)
MINIMAX_PLANNED = "minimax-planned"
#: The allocations the law knows.
ALLOCATIONS = (MIN_NORM, MINIMAX, MINIMAX_PLANNED)


def check_allocation(allocation: str) -> str:
    """``allocation`` if it is one of :data:`ALLOCATIONS`, else a ParameterError."""
    if allocation not in ALLOCATIONS:
        raise ParameterError(f"allocation = {allocation!r}: one of {', '.join(ALLOCATIONS)}")
    return allocation


def null_direction(br, bg) -> list:
    """A unit vector n with B' n = 0 for a 2 x 3 B' of rows ``br``, ``bg`` (their cross product);
    [0, 0, 0] where B' has no two independent rows."""
    a0, a1, a2 = br
    b0, b1, b2 = bg
    n = [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]
    norm = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    return [c / norm for c in n] if norm > 0 else [0.0, 0.0, 0.0]


def null_basis(B_prime: np.ndarray, rcond: float = 1e-10) -> np.ndarray:
    """(nu, k) an orthonormal basis of B''s null space (SVD)."""
    B_prime = np.atleast_2d(np.asarray(B_prime, float))
    _, s, vt = np.linalg.svd(B_prime)
    rank = int(np.sum(s > rcond * (s[0] if s.size else 0.0)))
    return vt[rank:].T


def minimax_shift_1d(a, b) -> float:
    """argmin over s of max_i abs(a_i + s b_i) (lists of floats): exact, by the crossing candidates."""
    k = len(a)
    candidates = [0.0]
    for i in range(k):
        if b[i] != 0.0:
            candidates.append(-a[i] / b[i])
        for j in range(i + 1, k):
            for sign in (1.0, -1.0):
                den = b[i] - sign * b[j]
                if den != 0.0:
                    candidates.append(-(a[i] - sign * a[j]) / den)
    best, best_f = 0.0, math.inf
    for s in candidates:
        f = max(abs(ai + s * bi) for ai, bi in zip(a, b))
        if f < best_f:
            best, best_f = s, f
    return best


def minimax_shift(u0, N, weights) -> np.ndarray:
    """The null-space coordinates s (k,) minimizing max_i abs(u0 + N s)_i / w_i.

    u0 : (nu,) a solution of B' u = r.  N : (nu, k) a basis of B''s null space.  weights : (nu,)
    positive scales (each motor's torque bound, or ones)."""
    u0, N, w = np.asarray(u0, float), np.atleast_2d(np.asarray(N, float)), np.asarray(weights, float)
    if N.shape[1] == 0:
        return np.zeros(0)
    a, B = u0 / w, N / w[:, None]
    if N.shape[1] == 1:
        return np.array([minimax_shift_1d(a.tolist(), B[:, 0].tolist())])
    from scipy.optimize import linprog

    k = N.shape[1]
    # minimize t over (s, t):  +-(a + B s) <= t
    A = np.vstack([np.hstack([B, -np.ones((a.size, 1))]), np.hstack([-B, -np.ones((a.size, 1))])])
    res = linprog(np.r_[np.zeros(k), 1.0], A_ub=A, b_ub=np.r_[-a, a], bounds=[(None, None)] * (k + 1), method="highs")
    if not res.success:  # pragma: no cover - the LP is always feasible and bounded below by 0
        raise ParameterError(f"the minimax allocation's linear program failed: {res.message}")
    return res.x[:k]


def shift_interval(u0, n, lo, hi) -> tuple[float, float]:
    """(s_lo, s_hi): the shifts s with lo <= u0 + s n <= hi componentwise (lists of floats); s_lo >
    s_hi where none does."""
    s_lo, s_hi = -math.inf, math.inf
    for ui, ni, l, h in zip(u0, n, lo, hi):
        if ni > 0.0:
            s_lo, s_hi = max(s_lo, (l - ui) / ni), min(s_hi, (h - ui) / ni)
        elif ni < 0.0:
            s_lo, s_hi = max(s_lo, (h - ui) / ni), min(s_hi, (l - ui) / ni)
        elif not l <= ui <= h:
            return math.inf, -math.inf
    return s_lo, s_hi


def allocation_weights(limits, nu: int) -> list:
    """The minimax weights per motor: each motor's largest torque
    (:attr:`~biped_slip.robot.records.ActuatorLimits.largest_torque`) where every motor has one; ones
    where none has; mixed, a motor without a bound weighs 1000 times the largest bound (nearly
    free, but the minimum stays unique)."""
    if not limits:
        return [1.0] * nu
    bounds = [lim.largest_torque for lim in limits]
    finite = [b for b in bounds if math.isfinite(b)]
    if not finite:
        return [1.0] * nu
    if len(finite) == len(bounds):
        return bounds
    return [b if math.isfinite(b) else 1e3 * max(finite) for b in bounds]
