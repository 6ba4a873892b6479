"""The spring-loaded inverted pendulum (SLIP): the template the robot must follow (eq. 8-10).

Stance coordinates (l, alpha): leg length [m] and leg angle from the vertical [rad],
counter-clockwise positive; the CoM relative to the foot is (-l sin alpha, l cos alpha), so
forward (+x) running touches down with alpha > 0 and alpha falls during stance.

* stance: D(l) [l_ddot, alpha_ddot] + C = 0 with D = diag(m, m l), eq. 9-10;
* take-off: the leg force k (l0 - l) reaches zero, l = l0 with l_dot > 0;
* flight: ballistic;
* touchdown: the leg, held at the touchdown angle, reaches the ground, y = l0 cos alpha_td.

Events are found by ``solve_ivp`` terminal events; the ballistic flight's touchdown also has a
closed form (:func:`flight_time_to_height`), used where speed matters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .errors import ParameterError, SlipFallError


@dataclass(frozen=True)
class SlipParams:
    """SLIP parameters (defaults: the paper's section IV).

    Attributes
    ----------
    mass : [kg]            leg_length : free leg length l0 [m]
    stiffness : k [N/m]    gravity : g [m/s^2], acting along -y
    """

    mass: float = 80.0
    leg_length: float = 0.69
    stiffness: float = 100e3
    gravity: float = 9.81

    def __post_init__(self):
        for name, unit in (("mass", "kg"), ("leg_length", "m"), ("stiffness", "N/m"), ("gravity", "m/s^2")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"SLIP {name} = {value!r} {unit}: it must be a finite number > 0")


@dataclass(frozen=True)
class IntegrationOptions:
    """Options forwarded to ``solve_ivp(method="RK45")``: tolerances and max step [s]."""

    rtol: float = 1e-10
    atol: float = 1e-10
    max_step: float = np.inf

    def __post_init__(self):
        for name in ("rtol", "atol", "max_step"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} = {getattr(self, name)}: it must be > 0")

    def kwargs(self) -> dict:
        return {"method": "RK45", "rtol": self.rtol, "atol": self.atol, "max_step": self.max_step}


# ---------------------------------------------------------------------------- dynamics
def slip_matrices(params: SlipParams, l, alpha, l_dot, alpha_dot):
    """D_slip (eq. 9) and C_slip (eq. 10) at a stance state."""
    m, g, k, l0 = params.mass, params.gravity, params.stiffness, params.leg_length
    D = np.array([[m, 0.0], [0.0, m * l]])
    C = np.array([-m * l * alpha_dot**2 + m * g * math.cos(alpha) + k * (l - l0),
                  2 * m * l_dot * alpha_dot - m * g * math.sin(alpha)])
    return D, C


def slip_accelerations(l, alpha, l_dot, alpha_dot, k_over_m, l0, g):
    """The stance equations (eq. 8-10) solved for (l_ddot, alpha_ddot): the one place they are
    written. Floats or numpy arrays (``k_over_m`` = k / m may be an array too)."""
    if isinstance(alpha, float):
        c, s = math.cos(alpha), math.sin(alpha)
    else:
        c, s = np.cos(alpha), np.sin(alpha)
    return l * alpha_dot * alpha_dot - g * c - k_over_m * (l - l0), (g * s - 2.0 * l_dot * alpha_dot) / l


def stance_accelerations(params: SlipParams, l, alpha, l_dot, alpha_dot):
    """(l_ddot, alpha_ddot) = -D^-1 C of the stance phase, [m/s^2] and [rad/s^2]."""
    return slip_accelerations(l, alpha, l_dot, alpha_dot, params.stiffness / params.mass,
                              params.leg_length, params.gravity)


def stance_rhs(params: SlipParams):
    """Right-hand side f(t, [l, alpha, l_dot, alpha_dot]) of the stance phase."""

    def f(t, x):
        l_ddot, alpha_ddot = stance_accelerations(params, x[0], x[1], x[2], x[3])
        return [x[2], x[3], l_ddot, alpha_ddot]

    return f


def leg_force(params: SlipParams, l) -> float:
    """Leg force k (l0 - l) [N] (compression positive)."""
    return params.stiffness * (params.leg_length - l)


def energy_stance(params: SlipParams, x) -> float:
    """Total energy [J] at a stance state [l, alpha, l_dot, alpha_dot]."""
    l, alpha, l_dot, alpha_dot = x
    m = params.mass
    return (0.5 * m * (l_dot**2 + (l * alpha_dot) ** 2) + m * params.gravity * l * math.cos(alpha)
            + 0.5 * params.stiffness * (l - params.leg_length) ** 2)


def energy_flight(params: SlipParams, x) -> float:
    """Total energy [J] at a flight state [x, y, vx, vy] (CoM)."""
    return 0.5 * params.mass * (x[2] ** 2 + x[3] ** 2) + params.mass * params.gravity * x[1]


# ---------------------------------------------------------------------------- coordinates
def polar_to_cartesian(l, alpha, l_dot, alpha_dot):
    """Stance state -> CoM position and velocity relative to the foot: (x, y, vx, vy)."""
    s, c = math.sin(alpha), math.cos(alpha)
    return np.array([-l * s, l * c, -l_dot * s - l * alpha_dot * c, l_dot * c - l * alpha_dot * s])


def cartesian_to_polar(x, y, vx, vy):
    """CoM position and velocity relative to the foot -> (l, alpha, l_dot, alpha_dot)."""
    l = math.hypot(x, y)
    alpha = math.atan2(-x, y)
    l_dot = (x * vx + y * vy) / l
    alpha_dot = (-y * vx + x * vy) / l**2
    return np.array([l, alpha, l_dot, alpha_dot])


def touchdown_state(params: SlipParams, alpha, vx, vy) -> np.ndarray:
    """Stance state [l0, alpha, l_dot, alpha_dot] at touchdown with CoM velocity (vx, vy)."""
    l0 = params.leg_length
    return cartesian_to_polar(-l0 * math.sin(alpha), l0 * math.cos(alpha), vx, vy)


# ---------------------------------------------------------------------------- phases
@dataclass
class StanceResult:
    """One SLIP stance phase: from touchdown to take-off (times in [s])."""

    t: np.ndarray
    x: np.ndarray  # (4, N): l, alpha, l_dot, alpha_dot
    takeoff: np.ndarray  # state at take-off
    duration: float
    peak_force: float
    ode: object = field(repr=False)


def _takeoff_event(params):
    def ev(t, x):
        return x[0] - params.leg_length

    ev.terminal, ev.direction = True, 1.0
    return ev


def _fall_event(t, x):
    return x[0] * math.cos(x[1])  # CoM height above the ground


_fall_event.terminal, _fall_event.direction = True, -1.0


def simulate_stance(params: SlipParams, x0, options: IntegrationOptions | None = None,
                    t_max: float = 5.0) -> StanceResult:
    """Integrate the stance from ``x0`` = [l, alpha, l_dot, alpha_dot] until take-off.

    Raises
    ------
    SlipFallError
        The CoM reaches the ground, or the leg has not left the ground after ``t_max`` [s].
    """
    options = options or IntegrationOptions()
    x0 = np.asarray(x0, float)
    if not np.all(np.isfinite(x0)):
        raise ParameterError(f"stance initial state {x0} is not finite")
    sol = solve_ivp(stance_rhs(params), (0.0, t_max), x0, events=[_takeoff_event(params), _fall_event],
                    **options.kwargs())
    if sol.status == 1 and len(sol.t_events[0]):
        xt = sol.y_events[0][0]
        force = params.stiffness * (params.leg_length - np.min(sol.y[0]))
        return StanceResult(sol.t, sol.y, xt, float(sol.t_events[0][0]), float(force), sol)
    if sol.status == 1:
        raise SlipFallError(
            f"the SLIP fell in stance (CoM reached the ground at t = {sol.t_events[1][0]:.4f} s) "
            f"from touchdown state l={x0[0]:.4g} m, alpha={x0[1]:.4g} rad, l_dot={x0[2]:.4g} m/s, "
            f"alpha_dot={x0[3]:.4g} rad/s"
        )
    raise SlipFallError(f"the SLIP leg did not leave the ground within {t_max} s (solver: {sol.message})")


def flight_time_to_height(y0, vy0, height, gravity) -> float:
    """Time [s] for a ballistic CoM at (y0, vy0) to come down through ``height`` (closed form).

    Returns NaN-free results only: raises SlipFallError when the apex is below ``height``.
    """
    # height = y0 + vy0 t - g t^2 / 2, the later root (coming down)
    disc = vy0 * vy0 + 2.0 * gravity * (y0 - height)
    if disc < 0:
        raise SlipFallError(
            f"the flight apex {y0 + vy0 * vy0 / (2 * gravity):.4f} m is below the touchdown height "
            f"{height:.4f} m: the leg cannot reach the ground at its touchdown angle from above"
        )
    return (vy0 + math.sqrt(disc)) / gravity


def simulate_flight(params: SlipParams, state0, touchdown_angle: float,
                    options: IntegrationOptions | None = None, t_max: float = 10.0):
    """Integrate the ballistic flight from CoM state [x, y, vx, vy] until touchdown.

    Returns (t, X, touchdown state [x, y, vx, vy]).
    """
    options = options or IntegrationOptions()
    h = params.leg_length * math.cos(touchdown_angle)
    g = params.gravity

    def rhs(t, x):
        return [x[2], x[3], 0.0, -g]

    def ev(t, x):
        return x[1] - h

    ev.terminal, ev.direction = True, -1.0
    state0 = np.asarray(state0, float)
    apex = state0[1] + max(state0[3], 0.0) ** 2 / (2 * g)
    if apex < h:
        raise SlipFallError(
            f"the flight apex {apex:.4f} m is below the touchdown height {h:.4f} m (touchdown angle "
            f"{touchdown_angle:.4g} rad): the leg cannot reach the ground from above"
        )
    sol = solve_ivp(rhs, (0.0, t_max), state0, events=[ev], **options.kwargs())
    if not len(sol.t_events[0]):
        raise SlipFallError(f"the SLIP did not touch down within {t_max} s of flight")
    return sol.t, sol.y, sol.y_events[0][0]


# ---------------------------------------------------------------------------- steps
POLICIES = ("fixed", "mirror")


def next_touchdown_angle(policy: str, touchdown_angle: float, takeoff_angle: float) -> float:
    """Touchdown-angle policy: "fixed" keeps ``touchdown_angle``; "mirror" (ref. [17]) uses
    minus the last take-off angle."""
    if policy == "fixed":
        return touchdown_angle
    if policy == "mirror":
        return -takeoff_angle
    raise ParameterError(f"unknown touchdown policy {policy!r}: valid policies are {', '.join(POLICIES)}")


@dataclass
class Step:
    """One SLIP step, touchdown to next touchdown."""

    touchdown: np.ndarray  # [l0, alpha, l_dot, alpha_dot]
    stance: StanceResult
    takeoff_cartesian: np.ndarray  # CoM [x, y, vx, vy] relative to the stance foot
    flight_time: float
    apex_height: float
    next_touchdown: np.ndarray  # [l0, alpha', l_dot', alpha_dot'] at the next touchdown
    next_touchdown_angle: float


def simulate_step(params: SlipParams, section_state, touchdown_angle: float | None = None,
                  policy: str = "fixed", options: IntegrationOptions | None = None) -> Step:
    """One step from the touchdown section state [alpha, l_dot, alpha_dot] (l = l0).

    The next touchdown angle comes from ``policy``; for "fixed" it is ``touchdown_angle``
    (default: this step's touchdown angle).
    """
    alpha, l_dot, alpha_dot = (float(v) for v in section_state)
    x0 = np.array([params.leg_length, alpha, l_dot, alpha_dot])
    stance = simulate_stance(params, x0, options)
    xc = polar_to_cartesian(*stance.takeoff)
    if xc[3] <= 0:
        raise SlipFallError(f"the SLIP takes off moving down (vy = {xc[3]:.4g} m/s): no flight phase")
    td = alpha if touchdown_angle is None else touchdown_angle
    new_alpha = next_touchdown_angle(policy, td, stance.takeoff[1])
    if not 0 < new_alpha < math.pi / 2:
        raise SlipFallError(f"the next touchdown angle {new_alpha:.4g} rad is outside (0, pi/2)")
    tf = flight_time_to_height(xc[1], xc[3], params.leg_length * math.cos(new_alpha), params.gravity)
    vy_td = xc[3] - params.gravity * tf
    nxt = touchdown_state(params, new_alpha, xc[2], vy_td)
    apex = xc[1] + xc[3] ** 2 / (2 * params.gravity)
    return Step(x0, stance, xc, tf, apex, nxt, new_alpha)


def poincare_map(params: SlipParams, section_state, touchdown_angle: float | None = None,
                 policy: str = "fixed", options: IntegrationOptions | None = None) -> np.ndarray:
    """The step-to-step map on the touchdown section [alpha, l_dot, alpha_dot] (eq. 22)."""
    return simulate_step(params, section_state, touchdown_angle, policy, options).next_touchdown[1:]


def simulate_steps(params: SlipParams, section_state, n_steps: int, touchdown_angle: float | None = None,
                   policy: str = "fixed", options: IntegrationOptions | None = None) -> list[Step]:
    """``n_steps`` consecutive steps; stops early (raising) if the SLIP falls."""
    if n_steps < 1:
        raise ParameterError(f"n_steps = {n_steps}: it must be >= 1")
    steps, x = [], np.asarray(section_state, float)
    td = float(x[0]) if touchdown_angle is None else touchdown_angle
    for _ in range(n_steps):
        step = simulate_step(params, x, td, policy, options)
        steps.append(step)
        x = step.next_touchdown[1:]
    return steps


def apex_return_map(params: SlipParams, apex_height: float, energy: float, touchdown_angle: float,
                    options: IntegrationOptions | None = None) -> float:
    """Apex height [m] after one step from an apex at ``apex_height`` [m], at fixed total energy
    ``energy`` [J] (so the apex speed is sqrt(2 (E/m - g y_apex))), fixed touchdown angle."""
    l0, g, m = params.leg_length, params.gravity, params.mass
    h_td = l0 * math.cos(touchdown_angle)
    if apex_height <= h_td:
        raise SlipFallError(f"apex height {apex_height:.4g} m is below the touchdown height {h_td:.4g} m")
    kinetic = energy / m - g * apex_height
    if kinetic <= 0:
        raise SlipFallError(f"energy {energy:.6g} J is too low for an apex at {apex_height:.4g} m")
    speed = math.sqrt(2 * kinetic)
    vy = -math.sqrt(2 * g * (apex_height - h_td))
    x0 = touchdown_state(params, touchdown_angle, speed, vy)
    step = simulate_step(params, x0[1:], touchdown_angle, "fixed", options)
    return step.apex_height


# ---------------------------------------------------------------------------- batches
def _batch_f(l, a, ld, ad, k_over_m, l0, g):
    return (ld, ad, *slip_accelerations(l, a, ld, ad, k_over_m, l0, g))


def batch_stance(params: SlipParams, alpha, l_dot, alpha_dot, stiffness=None, steps_per_period: int = 400,
                 t_max: float = 2.0):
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
                h00, h10, h01, h11 = 2 * th**3 - 3 * th**2 + 1, th**3 - 2 * th**2 + th, -2 * th**3 + 3 * th**2, th**3 - th**2
                p = h00 * y0[0] + h10 * hc * d0[0] + h01 * y1[0] + h11 * hc * f1[0]
                dp = ((6 * th**2 - 6 * th) * y0[0] + (3 * th**2 - 4 * th + 1) * hc * d0[0]
                      + (-6 * th**2 + 6 * th) * y1[0] + (3 * th**2 - 2 * th) * hc * f1[0])
                th = np.clip(th - (p - l0) / dp, 0.0, 1.0)
            h00, h10, h01, h11 = 2 * th**3 - 3 * th**2 + 1, th**3 - 2 * th**2 + th, -2 * th**3 + 3 * th**2, th**3 - th**2
            for i in range(4):
                out[i, idx[c]] = h00 * y0[i] + h10 * hc * d0[i] + h01 * y1[i] + h11 * hc * f1[i]
            out[0, idx[c]] = l0
            t_out[idx[c]] = t[c] + th * hc
        keep = ~(crossed | fallen)
        idx = idx[keep]
        s = [x[keep] for x in s1]
        t = t[keep] + h[keep]
    return out, t_out, lmin


def batch_poincare_map(params: SlipParams, alpha, l_dot, alpha_dot, touchdown_angle=None, policy: str = "fixed",
                       stiffness=None, steps_per_period: int = 400):
    """:func:`poincare_map` for many section states at once (see :func:`batch_stance`).

    Returns (next section (3, B), take-off state (4, B), stance time (B,), flight time (B,),
    minimum leg length (B,)); NaN where there is no next touchdown.
    """
    alpha = np.asarray(alpha, float).ravel()
    td = alpha if touchdown_angle is None else np.broadcast_to(np.asarray(touchdown_angle, float), alpha.shape)
    x_to, t_st, lmin = batch_stance(params, alpha, l_dot, alpha_dot, stiffness, steps_per_period)
    l, a, ld, ad = x_to
    sa, ca = np.sin(a), np.cos(a)
    vx = -ld * sa - l * ad * ca
    vy = ld * ca - l * ad * sa
    y = l * ca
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
        s, c = np.sin(a_next), np.cos(a_next)
        nxt = np.array([np.where(ok, a_next, np.nan), -vx * s + vy_td * c, (-vx * c - vy_td * s) / l0])
    return nxt, x_to, t_st, tf, lmin
