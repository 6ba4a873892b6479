"""Trajectories of the robot's shape in flight: quintic plans with a free "bump".

A :class:`QuinticPlan` takes each shape coordinate from its take-off value, rate and acceleration
to its touchdown value, rate and acceleration in the flight time T (six conditions, one quintic
per coordinate). Matching the accelerations at both ends keeps the motor torques continuous
across take-off and touchdown (the stance law's torques flow into the flight's and back), which
a cubic or a cubic spline cannot; Bezier curves of degree 5 are the same polynomials in another
basis. The plan also carries a bump b 64 tau^3 (1 - tau)^3 per coordinate (tau = t / T): it
vanishes with its first two derivatives at both ends, so it changes the path, and with it the
orientation that angular-momentum conservation gives at touchdown, without touching the end
conditions. That is the planner's free parameter for closing the orientation.

Under motor limits the plan may carry more such terms (``terms``, (k, m)): amplitudes of
64 tau^3 (1 - tau)^3 (2 tau - 1)^j, j = 1..k, which vanish the same way at both ends; they reshape
how each coordinate moves between its fixed end states, so the planner can lower the peak torque
(:func:`~biped_slip.running.planning.fit_plan_to_limits`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


def quintic_coefficients(T: float, s0, v0, a0, s1, v1, a1) -> np.ndarray:
    """(6, m) coefficients c_k of s(tau) = sum c_k tau^k, tau = t / T, meeting (s, ds/dt, d2s/dt2)
    = (s0, v0, a0) at t = 0 and (s1, v1, a1) at t = T (arrays of m coordinates)."""
    s0, v0, a0, s1, v1, a1 = (np.asarray(x, float) for x in (s0, v0, a0, s1, v1, a1))
    d, V0, V1, A0, A1 = s1 - s0, v0 * T, v1 * T, a0 * T * T, a1 * T * T
    return np.array(
        [
            s0,
            V0,
            A0 / 2,
            10 * d - 6 * V0 - 4 * V1 - (3 * A0 - A1) / 2,
            -15 * d + 8 * V0 + 7 * V1 + (3 * A0 - 2 * A1) / 2,
            6 * d - 3 * (V0 + V1) - (A0 - A1) / 2,
        ]
    )


@dataclass(frozen=True)
class QuinticPlan:
    """Shape s(t) [rad] for t in [0, T] [s]: a quintic per coordinate plus the bump ``bump``
    [rad] (its value at mid-flight). After T the plan goes on at the final rate (no acceleration)."""

    duration: float
    coefficients: np.ndarray  # (6, m)
    bump: np.ndarray  # (m,)
    terms: np.ndarray | None = None  # (k, m) amplitudes of 64 tau^3 (1 - tau)^3 (2 tau - 1)^j, j = 1..k
    jerks: np.ndarray | None = None  # (2, m) [rad/s^3] the shape's third derivative at t = 0 and at T
    jerk_window: float = math.inf  # [s] how long after take-off and before touchdown the jerks' correction acts
    snaps: np.ndarray | None = None  # (2, m) [rad/s^4] its fourth derivative there too (with ``jerks``)

    def __post_init__(self):
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"plan duration = {self.duration} s: it must be finite and > 0")
        if self.terms is not None:
            terms = np.atleast_2d(np.asarray(self.terms, float))
            if terms.shape[1] != np.asarray(self.coefficients).shape[1] or not np.all(np.isfinite(terms)):
                raise ParameterError(f"plan terms {terms.tolist()}: k rows of one finite value per coordinate")
            object.__setattr__(self, "terms", terms if np.any(terms) else None)
        if self.jerks is not None:
            jerks = np.asarray(self.jerks, float)
            if jerks.shape != (2, np.asarray(self.coefficients).shape[1]) or not np.all(np.isfinite(jerks)):
                raise ParameterError(f"plan jerks {jerks.tolist()}: two rows (t = 0, t = T) of one per coordinate")
            object.__setattr__(self, "jerks", jerks)
            if not self.jerk_window > 0:
                raise ParameterError(f"plan jerk_window = {self.jerk_window!r} s: it must be > 0 (inf: half the plan)")
        if self.snaps is not None:
            snaps = np.asarray(self.snaps, float)
            if self.jerks is None or snaps.shape != self.jerks.shape or not np.all(np.isfinite(snaps)):
                raise ParameterError(
                    f"plan snaps {snaps.tolist()}: with jerks, two rows of one finite value per coordinate"
                )
            object.__setattr__(self, "snaps", snaps)

    @classmethod
    def between(
        cls, duration: float, start, end, bump=None, jerks=None, jerk_window: float = math.inf, snaps=None
    ) -> "QuinticPlan":
        """The plan from ``start`` = (s, ds/dt, d2s/dt2) to ``end`` (each a tuple of three arrays);
        ``jerks`` (2, m) [rad/s^3] and ``snaps`` (2, m) [rad/s^4]: its third and fourth derivatives
        at both ends too (None: the quintic's), corrected within ``jerk_window`` [s] of each end (at
        most half the plan: inf, the default)."""
        c = quintic_coefficients(duration, *start, *end)
        bump = np.zeros(c.shape[1]) if bump is None else np.asarray(bump, float)
        return cls(float(duration), c, bump, None, jerks, float(jerk_window), snaps)

    def with_bump(self, bump) -> "QuinticPlan":
        bump = np.asarray(bump, float)
        return QuinticPlan(self.duration, self.coefficients, bump, self.terms, self.jerks, self.jerk_window, self.snaps)

    def with_terms(self, terms) -> "QuinticPlan":
        """The plan with the shape terms ``terms`` (k, m) (None: none)."""
        return QuinticPlan(self.duration, self.coefficients, self.bump, terms, self.jerks, self.jerk_window, self.snaps)

    def with_jerks(self, jerks, window: float | None = None, snaps=None) -> "QuinticPlan":
        """The plan with the third derivatives ``jerks`` (2, m) [rad/s^3] at both ends (None: the
        quintic's own, whatever they are), and the fourth ``snaps`` [rad/s^4] (None: the
        correction's), corrected within ``window`` [s] of each end (None: as now)."""
        w = self.jerk_window if window is None else float(window)
        return QuinticPlan(self.duration, self.coefficients, self.bump, self.terms, jerks, w, snaps)

    def end_jerks(self) -> np.ndarray:
        """(2, m) [rad/s^3] the plan's third derivative at t = 0 and at t = T."""
        if self.jerks is not None:
            return self.jerks.copy()
        return self._free_derivatives(3)

    def end_snaps(self) -> np.ndarray:
        """(2, m) [rad/s^4] the plan's fourth derivative at t = 0 and at t = T."""
        if self.snaps is not None:
            return self.snaps.copy()
        free = self._free_derivatives(4)
        if self.jerks is None:
            return free
        (c1, _), (d1, _) = self._correction()
        e = self._window_length
        return free + np.array([-20.0 * c1 / e, 20.0 * d1 / e])

    def _free_derivatives(self, k: int) -> np.ndarray:
        """(2, m) the k-th time derivative [rad/s^k] at t = 0 and at T of the quintic, the bump and
        the terms (no jerk correction)."""
        cached = self.__dict__.setdefault("_free", {})
        if k not in cached:
            d = np.polynomial.polynomial.polyder(self._polynomial(), k, axis=0)
            cached[k] = np.array([d[0], d.sum(axis=0)]) / self.duration**k
        return cached[k]

    def _polynomial(self) -> np.ndarray:
        """(K, m) the ascending coefficients in tau of the quintic, the bump and the terms."""
        P = np.zeros((16, np.asarray(self.coefficients).shape[1]))
        P[:6] = np.asarray(self.coefficients, float)
        bump = 64.0 * np.polynomial.polynomial.polypow([0.0, 1.0, -1.0], 3)  # 64 tau^3 (1 - tau)^3
        P[: bump.size] += np.outer(bump, self.bump)
        if self.terms is not None:
            for j, row in enumerate(self.terms, start=1):
                poly = np.polynomial.polynomial.polymul(bump, np.polynomial.polynomial.polypow([-1.0, 2.0], j))
                P[: poly.size] += np.outer(poly, row)
        return P

    @property
    def _window_length(self) -> float:
        return min(self.jerk_window, 0.5 * self.duration)

    def _correction(self):
        """((c1, c2) at t = 0, (d1, d2) at T): the amplitudes (m,) of the two window polynomials at
        each end (:func:`_window`) that give the plan its ``jerks`` (and ``snaps``; without them,
        c2 = d2 = 0); None without ``jerks``. Each window vanishes with four derivatives at its
        other edge, so the plan stays four times differentiable."""
        if self.jerks is None:
            return None
        cached = self.__dict__.get("_J")
        if cached is None:
            e = self._window_length
            j_free = self._free_derivatives(3)
            c1 = self.jerks[0] - j_free[0]  # the third derivative p^(3)(0) = 1
            d1 = self.jerks[1] - j_free[1]
            if self.snaps is None:
                c2 = d2 = np.zeros_like(c1)
            else:  # q^(4)(0) = 1, and p^(4)(0) = -20 (in t: -20 / e)
                s_free = self._free_derivatives(4)
                c2 = self.snaps[0] - s_free[0] + 20.0 * c1 / e
                d2 = self.snaps[1] - s_free[1] - 20.0 * d1 / e
            cached = ((c1, c2), (d1, d2))
            object.__setattr__(self, "_J", cached)
        return cached

    def _correction_at(self, tau):
        """(3 m,) or (N, 3 m): the jerk correction's [s | ds/dt | d2s/dt2] at ``tau`` (a float or
        an array). Near t = 0: e^3 (c1 p(x) + c2 e q(x)), x = t / e; near T: -e^3 (d1 p(y) - d2 e
        q(y)), y = (T - t) / e; e the window's length."""
        (c1, c2), (d1, d2) = self._correction()
        T, e = self.duration, self._window_length
        t = np.asarray(tau, float) * T
        p0, q0 = _window(t / e)  # each (value, d/dx, d2/dx2), zero past the window
        p1, q1 = _window((T - t) / e)
        rows = []
        for k in range(3):  # d^k/dt^k: (1/e)^k, and (-1)^k at the end (y runs backwards)
            start = np.multiply.outer(p0[k], c1) + e * np.multiply.outer(q0[k], c2)
            end = np.multiply.outer(p1[k], d1) - e * np.multiply.outer(q1[k], d2)
            rows.append(e ** (3 - k) * (start - (-1.0) ** k * end))
        return np.concatenate(rows, axis=-1)

    def __call__(self, t: float):
        """(s, ds/dt, d2s/dt2) at time ``t`` [s] from take-off."""
        T = self.duration
        if t > T:
            s, v, _ = self._at(1.0)
            return s + v * (t - T), v, np.zeros_like(v)
        return self._at(max(t, 0.0) / T)

    def at_many(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, ds/dt, d2s/dt2), each (N, m), at the N times ``t`` [s] from take-off (past the plan's
        end: at the final rate), evaluated at once: the planner's quadratures and predictions.
        Agrees with :meth:`__call__` to rounding (the sums run in another order)."""
        t = np.asarray(t, float)
        T = self.duration
        tau = np.clip(t, 0.0, T) / T
        basis = _basis_rows(tau, np.ones_like(tau))
        K = self._matrix
        r = basis[0][:, None] * K[0]
        for b, row in zip(basis[1:], K[1:]):
            r = r + b[:, None] * row
        if self.terms is not None:
            polys = self._term_polynomials()
            for j, row in enumerate(polys):  # the j-th term's value and derivatives
                vals = [_horner(c, tau) for c in row]
                r = r + np.concatenate([vals[i][:, None] * self.terms[j] for i in range(3)], axis=1)
        if self.jerks is not None:
            r = r + self._correction_at(tau)
        m = r.shape[1] // 3
        s, v, a = r[:, :m], r[:, m : 2 * m], r[:, 2 * m :]
        late = t > T
        if np.any(late):
            s, v, a = s.copy(), v.copy(), a.copy()
            s[late] = s[late] + v[late] * (t[late] - T)[:, None]
            a[late] = 0.0
        return s, v, a

    def vector(self, t: float) -> np.ndarray:
        """(3 m,) [s, ds/dt, d2s/dt2] at ``t`` [s] in one array (the plan's fast path)."""
        T = self.duration
        if t > T:
            s, v, a = self(t)
            return np.concatenate([s, v, a])
        tau = max(t, 0.0) / T
        r = self._basis(tau) @ self._matrix
        if self.terms is not None:
            r = r + self._terms_at(tau)
        if self.jerks is not None:
            r = r + self._correction_at(tau)
        return r

    @staticmethod
    def _basis(tau: float) -> np.ndarray:
        """The powers of tau and the bump with its first two derivatives in tau: the rows of
        :attr:`_matrix` they multiply."""
        return np.array(_basis_rows(tau, 1.0))

    def _at(self, tau: float):
        r = self._basis(tau) @ self._matrix
        if self.terms is not None:
            r = r + self._terms_at(tau)
        if self.jerks is not None:
            r = r + self._correction_at(tau)
        m = r.size // 3
        return r[:m], r[m : 2 * m], r[2 * m :]

    def _terms_at(self, tau: float) -> np.ndarray:
        """(3 m,) the shape terms' [s | ds/dt | d2s/dt2] at ``tau``."""
        polys = self._term_polynomials()
        vals = np.array([[_horner(c, tau) for c in row] for row in polys])  # (k, 3)
        return np.concatenate([vals[:, i] @ self.terms for i in range(3)])

    def _term_polynomials(self) -> list:
        """Per shape term j: the ascending coefficients in tau of its value and its first two time
        derivatives."""
        return _term_coefficients(self.duration, self.terms.shape[0])

    @property
    def _matrix(self) -> np.ndarray:
        """(9, 3 m): [s | ds/dt | d2s/dt2] = basis(tau) @ this (coefficients, their derivatives
        scaled by 1/T and 1/T^2, the bump in the last three rows; cached)."""
        cached = self.__dict__.get("_K")
        if cached is None:
            C, T = np.asarray(self.coefficients, float), self.duration
            bump, m = np.asarray(self.bump, float), C.shape[1]
            cached = np.zeros((9, 3 * m))
            cached[:6, :m] = C
            for k in range(1, 6):
                cached[k - 1, m : 2 * m] += k * C[k] / T
            for k in range(2, 6):
                cached[k - 2, 2 * m :] += k * (k - 1) * C[k] / (T * T)
            cached[6, :m], cached[7, m : 2 * m], cached[8, 2 * m :] = bump, bump / T, bump / (T * T)
            object.__setattr__(self, "_K", cached)
        return cached


@functools.lru_cache(maxsize=256)
def _term_coefficients(duration: float, k: int) -> list:
    """Per shape term j = 1..k of a plan of ``duration`` [s]: the ascending coefficients in tau of
    64 tau^3 (1 - tau)^3 (2 tau - 1)^j and of its first two time derivatives."""
    base = np.polynomial.Polynomial([0, 0, 0, 64, -192, 192, -64])  # 64 tau^3 (1 - tau)^3
    p = np.polynomial.Polynomial([-1, 2])
    phi = [base * p**j for j in range(1, k + 1)]
    T = duration
    return [[g.coef.tolist() for g in (f, f.deriv(1) / T, f.deriv(2) / (T * T))] for f in phi]


def _horner(c: list, x):
    """The polynomial with ascending coefficients ``c`` at ``x`` (a float or an array), in the
    operations numpy's ``polyval`` does (so a plan's values are numpy Polynomial's to the bit)."""
    acc = c[-1] + x * 0.0
    for ci in reversed(c[:-1]):
        acc = ci + acc * x
    return acc


def _window(x):
    """The two window polynomials on [0, 1] (zero elsewhere), each as (value, d/dx, d2/dx2):
    p(x) = x^3 (1 - x)^5 / 6 (third derivative 1 and fourth -20 at x = 0) and q(x) = x^4 (1 - x)^5
    / 24 (third derivative 0 and fourth 1 there); both vanish with their first four derivatives at
    x = 1, and with their first two at x = 0."""
    x = np.asarray(x, float)
    inside = (x >= 0.0) & (x <= 1.0)
    y = np.where(inside, x, 0.0)
    w = 1.0 - y
    zero = np.zeros_like(y)
    out = []
    for a, scale in ((3, 6.0), (4, 24.0)):  # y^a w^5 / scale and its first two derivatives
        v = y**a * w**5 / scale
        dv = (a * y ** (a - 1) * w**5 - 5 * y**a * w**4) / scale
        ddv = (a * (a - 1) * y ** (a - 2) * w**5 - 10 * a * y ** (a - 1) * w**4 + 20 * y**a * w**3) / scale
        out.append(tuple(np.where(inside, z, zero) for z in (v, dv, ddv)))
    return out[0], out[1]


def _basis_rows(tau, one) -> tuple:
    """The nine rows of :meth:`QuinticPlan._basis` at ``tau`` (a float, or an array with ``one``
    its ones): the powers of tau, and the bump 64 tau^3 (1 - tau)^3 with its first two
    derivatives in tau."""
    w = 1.0 - tau
    t2 = tau * tau
    return (
        one,
        tau,
        t2,
        t2 * tau,
        t2 * t2,
        t2 * t2 * tau,
        64.0 * t2 * tau * w * w * w,
        192.0 * t2 * w * w * (w - tau),
        384.0 * tau * w * (w * w - 3.0 * tau * w + t2),
    )
