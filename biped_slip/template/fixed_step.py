"""One SLIP stance by fixed-step RK4 on Python floats: the fast path of the terrain policy's searches
and of the sampled controller's SLIP references.

:func:`biped_slip.template.slip.simulate_slip_stance` (scipy's RK45 at rtol 1e-10, the reference) costs about
2.3 ms a stance (8 ms under a profiler), nearly all of it the solver's per-step overhead on a
four-state system; the terrain policy runs a hundred or more stances per step in its root-finds,
and this path about 0.28 ms. :func:`fixed_step_stance`
integrates the same equations (:func:`biped_slip.template.slip.stance_accelerations`: hysteresis, hip torque
and decaying rest length included) with classical RK4 at a fixed step, the spring period over
``steps_per_period``, on scalars, and locates the take-off on the cubic Hermite interpolant of the
step's end states, as :func:`biped_slip.template.batch.batch_stance` does for many plain stances at once.
A fixed step makes the result a smooth function of the parameters and the initial state (an adaptive
step's accept/reject pattern puts steps of its own tolerance into it), which is what a root-find on
it needs. Its error against the reference is a test (1.2e-8 m of apex, 5e-10 s of stance time;
:func:`fixed_step_reference` 1.1e-8 over the stance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..errors import ParameterError, SlipFallError
from .slip import SlipParams, hermite_reference, rest_length_at, slip_accelerations, unloads_at_once

#: RK4 steps per spring period 2 pi sqrt(m/k) (about 100 over a stance at the paper's numbers).
STEPS_PER_PERIOD = 400
#: with hysteresis, the steps where abs(l_dot) < this many v_h are this many times finer
HYSTERESIS_ZONE, HYSTERESIS_REFINE = 10.0, 4
#: [s] a stance that has not taken off after this long is a fall (as the reference's).
T_MAX = 5.0
#: Newton iterations on the Hermite cubic for the take-off inside its step.
_NEWTON = 8


@dataclass(frozen=True)
class FixedStepStance:
    """What a stance search needs from one stance (SI units).

    Attributes
    ----------
    takeoff : numpy.ndarray
        (4,) the state [l, alpha, l_dot, alpha_dot] at take-off.
    duration : float
        [s] touchdown to take-off.
    min_length : float
        [m] the shortest leg over the step ends.
    """

    takeoff: np.ndarray
    duration: float
    min_length: float


def fixed_step_stance(params: SlipParams, x0, steps_per_period: int = STEPS_PER_PERIOD) -> FixedStepStance:
    """The stance of ``params`` from ``x0`` = [l, alpha, l_dot, alpha_dot] until take-off (the leg
    back at its rest length, lengthening), by RK4 at the step 2 pi sqrt(m/k) / ``steps_per_period``.

    A leg that unloads at once (:func:`biped_slip.template.slip.unloads_at_once`) takes off at ``x0`` after
    no time, as in the reference.

    Raises
    ------
    ParameterError
        ``x0`` not finite, or ``steps_per_period`` below 16.
    SlipFallError
        The CoM reaches the ground, or the leg has not left it after :data:`T_MAX`.
    """
    x = [float(v) for v in np.asarray(x0, float).ravel()]
    if len(x) != 4 or not all(math.isfinite(v) for v in x):
        raise ParameterError(f"stance initial state {x0!r}: it must be 4 finite numbers")
    if not (isinstance(steps_per_period, int) and steps_per_period >= 16):
        raise ParameterError(f"steps_per_period = {steps_per_period!r}: it must be an integer >= 16")
    if unloads_at_once(params, x):
        state = np.array(x)
        state.setflags(write=False)
        return FixedStepStance(state, 0.0, x[0])
    delta, tau = params.rest_excess, params.rest_decay_time
    f = _accelerations(params)
    rest = partial(rest_length_at, params)
    h_coarse, zone = _step_and_zone(params, steps_per_period)
    l, a, ld, ad = x
    t = 0.0
    p1, q1 = f(t, l, a, ld, ad)
    lmin = l
    while t < T_MAX:
        # the hysteretic stiffness turns over abs(l_dot) ~ v_h, within about one coarse step: finer there
        h = h_coarse / HYSTERESIS_REFINE if abs(ld) < zone else h_coarse
        try:
            l1, a1, ld1, ad1, p5, q5 = _rk4_step(f, t, h, l, a, ld, ad, p1, q1)
        except (ValueError, OverflowError):  # math.cos of an infinite angle: the state blew up
            l1 = a1 = math.nan
        if not math.isfinite(l1) or not math.isfinite(a1) or l1 * math.cos(a1) <= 0.0:
            raise SlipFallError(
                f"the SLIP fell in stance (CoM reached the ground at t = {t + h:.4f} s) from touchdown state "
                f"l={x[0]:.4g} m, alpha={x[1]:.4g} rad, l_dot={x[2]:.4g} m/s, alpha_dot={x[3]:.4g} rad/s"
            )
        lmin = min(lmin, l1)
        if l1 >= rest(t + h) and l < rest(t):
            s0, d0, s1, d1 = [l, a, ld, ad], [ld, ad, p1, q1], [l1, a1, ld1, ad1], [ld1, ad1, p5, q5]
            th = _takeoff_fraction(s0, d0, s1, d1, h, t, rest, delta, tau)
            state = np.array([_hermite(s0[i], d0[i], s1[i], d1[i], h, th) for i in range(4)])
            state.setflags(write=False)
            return FixedStepStance(state, t + th * h, lmin)
        t, l, a, ld, ad, p1, q1 = t + h, l1, a1, ld1, ad1, p5, q5
    raise SlipFallError(f"the SLIP leg did not leave the ground within {T_MAX} s")


def fixed_step_reference(params: SlipParams, x0, duration: float, samples: int = 1501):
    """The SLIP's stance from ``x0`` as a function of time on [0, ``duration``] [s] (and beyond, the
    stance equations going on past take-off), as :func:`biped_slip.template.slip.slip_stance_reference`
    gives it, integrated by RK4 between the ``samples`` equally spaced times (finer where the spring
    period or the hysteresis asks) instead of RK45 at rtol 1e-12: the sampled controller asks for
    one at each landing.

    Raises
    ------
    SlipFallError
        The state stops being finite (the leg through the foot).
    """
    f = _accelerations(params)
    grid = np.linspace(0.0, float(duration), int(samples))
    spacing = float(grid[1] - grid[0])
    h_coarse, zone = _step_and_zone(params, STEPS_PER_PERIOD)
    coarse = max(1, math.ceil(spacing / h_coarse))
    l, a, ld, ad = (float(v) for v in np.asarray(x0, float).ravel())
    p1, q1 = f(0.0, l, a, ld, ad)
    X, D = [[l, a, ld, ad]], [[ld, ad, p1, q1]]
    for i in range(len(grid) - 1):
        n = coarse * HYSTERESIS_REFINE if abs(ld) < zone else coarse
        h, t = spacing / n, float(grid[i])
        try:
            for j in range(n):
                l, a, ld, ad, p1, q1 = _rk4_step(f, t + j * h, h, l, a, ld, ad, p1, q1)
        except (ValueError, OverflowError):  # math.cos of an infinite angle: the state blew up
            l = math.nan
        if not math.isfinite(l) or l <= 0.0:
            raise SlipFallError(
                f"the SLIP reference left the stance's domain (leg length {l!r} m at t = {grid[i + 1]:.4f} s)"
            )
        X.append([l, a, ld, ad])
        D.append([ld, ad, p1, q1])
    return hermite_reference(grid, X, D)


def _step_and_zone(params: SlipParams, steps_per_period: int) -> tuple[float, float]:
    """([s] the coarse RK4 step, the spring period over ``steps_per_period``; [m/s] the leg speed
    below which the steps are :data:`HYSTERESIS_REFINE` times finer, -1 without hysteresis)."""
    h = 2.0 * math.pi * math.sqrt(params.mass / params.stiffness) / steps_per_period
    return h, (HYSTERESIS_ZONE * params.hysteresis_speed if params.hysteresis else -1.0)


def _rk4_step(f, t: float, h: float, l: float, a: float, ld: float, ad: float, p1: float, q1: float):
    """One classical RK4 step of the stance from t to t + h; (p1, q1): the accelerations at t. Returns
    the state at t + h and its accelerations."""
    hh = 0.5 * h
    v2, w2 = ld + hh * p1, ad + hh * q1
    p2, q2 = f(t + hh, l + hh * ld, a + hh * ad, v2, w2)
    v3, w3 = ld + hh * p2, ad + hh * q2
    p3, q3 = f(t + hh, l + hh * v2, a + hh * w2, v3, w3)
    v4, w4 = ld + h * p3, ad + h * q3
    p4, q4 = f(t + h, l + h * v3, a + h * w3, v4, w4)
    h6 = h / 6.0
    l1 = l + h6 * (ld + 2.0 * v2 + 2.0 * v3 + v4)
    a1 = a + h6 * (ad + 2.0 * w2 + 2.0 * w3 + w4)
    ld1 = ld + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
    ad1 = ad + h6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
    p5, q5 = f(t + h, l1, a1, ld1, ad1)
    return l1, a1, ld1, ad1, p5, q5


def _accelerations(params: SlipParams):
    """f(t, l, alpha, l_dot, alpha_dot) -> (l_ddot, alpha_ddot): :func:`biped_slip.template.slip.stance_accelerations`
    with the parameters' constants taken out of the loop (the plain equations are
    :func:`~biped_slip.template.slip.slip_accelerations`, the one copy; the hysteresis, rest length and hip
    torque terms are :class:`~biped_slip.template.slip.SlipParams`' and equal to the reference's, a test)."""
    k_over_m, l0, g = params.stiffness / params.mass, params.leg_length, params.gravity
    eps, vh = params.hysteresis, params.hysteresis_speed
    delta, tau = params.rest_excess, params.rest_decay_time
    torque, t_h = params.hip_torque / params.mass, params.hip_torque_time
    w = math.pi / t_h
    tanh, exp, sin = math.tanh, math.exp, math.sin

    def f(t: float, l: float, a: float, ld: float, ad: float):
        ko = k_over_m * (1.0 + eps * tanh(ld / vh)) if eps else k_over_m
        rest = l0 + delta * exp(-t / tau) if delta else l0
        l_ddot, a_ddot = slip_accelerations(l, a, ld, ad, ko, rest, g)
        if torque and 0.0 <= t < t_h:
            s = sin(w * t)
            a_ddot += torque * s * s / (l * l)
        return l_ddot, a_ddot

    return f


def _hermite(y0: float, d0: float, y1: float, d1: float, h: float, th: float) -> float:
    """The cubic Hermite interpolant of (y0, d0) at 0 and (y1, d1) at h, at th h."""
    th2, th3 = th * th, th * th * th
    return (
        (2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * d0 + (-2 * th3 + 3 * th2) * y1 + (th3 - th2) * h * d1
    )


def _takeoff_fraction(x, d, x1, d1, h: float, t: float, rest, delta: float, tau: float) -> float:
    """The fraction of the step [t, t + h] at which the leg's Hermite cubic meets its rest length
    l0 + ``delta`` exp(-t / ``tau``) (Newton from the linear guess, kept inside the step)."""
    g0, g1 = x[0] - rest(t), x1[0] - rest(t + h)
    th = -g0 / (g1 - g0) if g1 != g0 else 1.0
    for _ in range(_NEWTON):
        th2 = th * th
        p = _hermite(x[0], d[0], x1[0], d1[0], h, th) - rest(t + th * h)
        dp = (
            (6 * th2 - 6 * th) * x[0]
            + (3 * th2 - 4 * th + 1) * h * d[0]
            + (-6 * th2 + 6 * th) * x1[0]
            + (3 * th2 - 2 * th) * h * d1[0]
        )
        if delta:  # the rest length shrinks: d/dth of -rest(t + th h)
            dp += h * delta / tau * math.exp(-(t + th * h) / tau)
        step = p / dp if dp else 0.0
        th = min(1.0, max(0.0, th - step))
        if abs(step) < 1e-15:
            break
    return th
