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
import numbers
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .. import defaults
from ..defaults import IntegrationOptions
from ..errors import ParameterError, SlipFallError
from .coordinates import cartesian_to_polar, polar_to_cartesian


@dataclass(frozen=True)
class SlipParams:
    """SLIP parameters (defaults: the paper's section IV).

    Attributes
    ----------
    mass : [kg]            leg_length : free leg length l0 [m]
    stiffness : k [N/m]    gravity : g [m/s^2], acting along -y
    hysteresis : epsilon, in (-1, 1): the leg's stiffness is k (1 + epsilon tanh(l_dot / v_h)), so
        it is softer in compression and stiffer in decompression for epsilon > 0 and the stance
        gains about epsilon k (l0 - l_min)^2 of energy (loses it for epsilon < 0); 0: the
        conservative SLIP (:mod:`biped_slip.template.policy` regulates the energy with it)
    hysteresis_speed : v_h [m/s], the leg speed over which the stiffness changes (the force stays
        continuous through the bottom of the stance)
    hip_torque : A [N m], a torque between the leg and the body, A sin^2(pi t / T_h) for
        t < T_h from touchdown (``hip_torque_time``), then 0: it adds A sin^2(..) / (m l^2) to
        alpha_ddot, the ground force then leaves the CoM line, and a multibody robot that follows
        this SLIP changes its angular momentum about its CoM by -A T_h / 2 over the stance
        (:mod:`biped_slip.template.policy` regulates H_G with it); 0: the SLIP of the paper
    hip_torque_time : T_h [s]
    rest_excess, rest_decay_time : delta [m] >= 0 and tau [s] > 0: the rest length is
        l0 + delta exp(-t / tau) in stance (:func:`rest_length_at`): a leg that touched down longer
        than l0 (an early contact) starts unloaded and its rest length shrinks back to l0, the
        take-off at about l0 instead of at the long length (:mod:`biped_slip.template.policy`);
        0: the rest length is l0
    """

    mass: float = defaults.SLIP_MASS
    leg_length: float = defaults.SLIP_LEG_LENGTH
    stiffness: float = defaults.SLIP_STIFFNESS
    gravity: float = defaults.GRAVITY
    hysteresis: float = 0.0
    hysteresis_speed: float = defaults.HYSTERESIS_SPEED
    hip_torque: float = 0.0
    hip_torque_time: float = 0.05
    rest_excess: float = 0.0
    rest_decay_time: float = 0.01

    def __post_init__(self):
        if not (isinstance(self.rest_excess, numbers.Real) and 0 <= self.rest_excess < math.inf):
            raise ParameterError(f"SLIP rest_excess = {self.rest_excess!r} m: it must be finite and >= 0")
        if not (isinstance(self.rest_decay_time, numbers.Real) and 0 < self.rest_decay_time < math.inf):
            raise ParameterError(f"SLIP rest_decay_time = {self.rest_decay_time!r} s: it must be finite and > 0")
        object.__setattr__(self, "rest_excess", float(self.rest_excess))
        object.__setattr__(self, "rest_decay_time", float(self.rest_decay_time))
        if not (isinstance(self.hip_torque, numbers.Real) and math.isfinite(self.hip_torque)):
            raise ParameterError(f"SLIP hip_torque = {self.hip_torque!r} N m: it must be finite")
        if not (isinstance(self.hip_torque_time, numbers.Real) and 0 < self.hip_torque_time < math.inf):
            raise ParameterError(f"SLIP hip_torque_time = {self.hip_torque_time!r} s: it must be finite and > 0")
        object.__setattr__(self, "hip_torque", float(self.hip_torque))
        object.__setattr__(self, "hip_torque_time", float(self.hip_torque_time))
        if not (isinstance(self.hysteresis, numbers.Real) and -1 < self.hysteresis < 1):
            raise ParameterError(f"SLIP hysteresis = {self.hysteresis!r}: it must be in (-1, 1)")
        object.__setattr__(self, "hysteresis", float(self.hysteresis))
        if not (isinstance(self.hysteresis_speed, numbers.Real) and 0 < self.hysteresis_speed < math.inf):
            raise ParameterError(f"SLIP hysteresis_speed = {self.hysteresis_speed!r} m/s: it must be finite and > 0")
        object.__setattr__(self, "hysteresis_speed", float(self.hysteresis_speed))
        for name, unit in (("mass", "kg"), ("leg_length", "m"), ("stiffness", "N/m"), ("gravity", "m/s^2")):
            value = getattr(self, name)
            # any real number (numpy integers and float32 too), stored as a Python float
            if not (
                isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value) and value > 0
            ):
                raise ParameterError(f"SLIP {name} = {value!r} {unit}: it must be a finite number > 0")
            object.__setattr__(self, name, float(value))

    @property
    def extended(self) -> bool:
        """Whether the stance has a term beyond the paper's SLIP (hysteresis, hip torque, a decaying
        rest length): its accelerations are then :func:`stance_accelerations`' (the fast paths of
        the stance integration and the law use the plain equations otherwise)."""
        return bool(self.hysteresis or self.hip_torque or self.rest_excess)


#: Integration options of the SLIP functions when none are given (tight, no step limit).
SLIP_OPTIONS = IntegrationOptions(rtol=defaults.SLIP_RTOL, atol=defaults.SLIP_ATOL, max_step=math.inf)


# ---------------------------------------------------------------------------- dynamics
def slip_matrices(params: SlipParams, l, alpha, l_dot, alpha_dot):
    """D_slip (eq. 9) and C_slip (eq. 10) at a stance state."""
    m, g, k, l0 = params.mass, params.gravity, params.stiffness, params.leg_length
    D = np.array([[m, 0.0], [0.0, m * l]])
    C = np.array(
        [
            -m * l * alpha_dot**2 + m * g * math.cos(alpha) + k * (l - l0),
            2 * m * l_dot * alpha_dot - m * g * math.sin(alpha),
        ]
    )
    return D, C


def slip_accelerations(l, alpha, l_dot, alpha_dot, k_over_m, l0, g):
    """The stance equations (eq. 8-10) solved for (l_ddot, alpha_ddot): the one place they are
    written. Floats or numpy arrays (``k_over_m`` = k / m may be an array too)."""
    if isinstance(alpha, float):
        c, s = math.cos(alpha), math.sin(alpha)
    else:
        c, s = np.cos(alpha), np.sin(alpha)
    return l * alpha_dot * alpha_dot - g * c - k_over_m * (l - l0), (g * s - 2.0 * l_dot * alpha_dot) / l


def hysteresis_factor(epsilon: float, speed: float, l_dot: float) -> float:
    """The leg's stiffness over k at leg speed ``l_dot`` [m/s]: 1 + epsilon tanh(l_dot / speed)
    (:class:`SlipParams`' ``hysteresis``)."""
    return 1.0 + epsilon * math.tanh(l_dot / speed)


def hip_torque_at(params: SlipParams, t: float) -> float:
    """[N m] :class:`SlipParams`' hip torque at ``t`` [s] from touchdown."""
    if not params.hip_torque or not 0.0 <= t < params.hip_torque_time:
        return 0.0
    s = math.sin(math.pi * t / params.hip_torque_time)
    return params.hip_torque * s * s


def rest_length_at(params: SlipParams, t: float) -> float:
    """[m] :class:`SlipParams`' rest length at ``t`` [s] from touchdown: l0 + delta exp(-t / tau)."""
    if not params.rest_excess:
        return params.leg_length
    return params.leg_length + params.rest_excess * math.exp(-max(t, 0.0) / params.rest_decay_time)


def unloads_at_once(params: SlipParams, x0) -> bool:
    """Whether a stance from ``x0`` starts at its rest length with the leg lengthening faster than
    the rest length (the force would pull at once)."""
    rest = rest_length_at(params, 0.0)
    rest_rate = -params.rest_excess / params.rest_decay_time
    return bool(x0[0] >= rest - 1e-12 and x0[2] > rest_rate)


def stance_accelerations(params: SlipParams, l, alpha, l_dot, alpha_dot, t: float = 0.0):
    """(l_ddot, alpha_ddot) = -D^-1 C of the stance phase, [m/s^2] and [rad/s^2] (``t`` [s] from
    touchdown: the hip torque's and the rest length's time)."""
    k_over_m = params.stiffness / params.mass
    if params.hysteresis:
        k_over_m *= hysteresis_factor(params.hysteresis, params.hysteresis_speed, l_dot)
    rest = rest_length_at(params, t)
    l_ddot, alpha_ddot = slip_accelerations(l, alpha, l_dot, alpha_dot, k_over_m, rest, params.gravity)
    if params.hip_torque:
        alpha_ddot += hip_torque_at(params, t) / (params.mass * l * l)
    return l_ddot, alpha_ddot


def stance_rhs(params: SlipParams):
    """Right-hand side f(t, [l, alpha, l_dot, alpha_dot]) of the stance phase."""

    def f(t, x):
        l_ddot, alpha_ddot = stance_accelerations(params, x[0], x[1], x[2], x[3], t)
        return [x[2], x[3], l_ddot, alpha_ddot]

    return f


def energy_stance(params: SlipParams, x) -> float:
    """Total energy [J] at a stance state [l, alpha, l_dot, alpha_dot]."""
    l, alpha, l_dot, alpha_dot = x
    m = params.mass
    return (
        0.5 * m * (l_dot**2 + (l * alpha_dot) ** 2)
        + m * params.gravity * l * math.cos(alpha)
        + 0.5 * params.stiffness * (l - params.leg_length) ** 2
    )


def energy_flight(params: SlipParams, x) -> float:
    """Total energy [J] at a flight state [x, y, vx, vy] (CoM)."""
    return 0.5 * params.mass * (x[2] ** 2 + x[3] ** 2) + params.mass * params.gravity * x[1]


def touchdown_state(params: SlipParams, alpha, vx, vy) -> np.ndarray:
    """Stance state [l0, alpha, l_dot, alpha_dot] at touchdown with CoM velocity (vx, vy)
    (floats or arrays of one shape)."""
    l0 = params.leg_length
    if all(isinstance(v, (int, float)) for v in (alpha, vx, vy)):
        return cartesian_to_polar(-l0 * math.sin(alpha), l0 * math.cos(alpha), vx, vy)
    return cartesian_to_polar(-l0 * np.sin(alpha), l0 * np.cos(alpha), vx, vy)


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
        return x[0] - rest_length_at(params, t)

    ev.terminal, ev.direction = True, 1.0  # type: ignore[attr-defined]  # solve_ivp reads them
    return ev


def _fall_event(t, x):
    return x[0] * math.cos(x[1])  # CoM height above the ground


_fall_event.terminal, _fall_event.direction = True, -1.0  # type: ignore[attr-defined]


def simulate_slip_stance(
    params: SlipParams, x0, options: IntegrationOptions | None = None, t_max: float = 5.0
) -> StanceResult:
    """Integrate the stance from ``x0`` = [l, alpha, l_dot, alpha_dot] until take-off.

    A leg at its rest length that lengthens against it (l_dot above the rest length's own rate:
    a decaying rest length that shrinks faster than the leg compresses) unloads at once: the stance
    takes no time and the take-off state is ``x0``.

    Raises
    ------
    SlipFallError
        The CoM reaches the ground, or the leg has not left the ground after ``t_max`` [s].
    """
    options = options or SLIP_OPTIONS
    x0 = np.asarray(x0, float)
    if not np.all(np.isfinite(x0)):
        raise ParameterError(f"stance initial state {x0} is not finite")
    if unloads_at_once(params, x0):
        return StanceResult(np.array([0.0]), x0[:, None], x0.copy(), 0.0, 0.0, None)
    sol = solve_ivp(stance_rhs(params), (0.0, t_max), x0, events=[_takeoff_event(params), _fall_event], **options.ivp())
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


def slip_stance_reference(
    params: SlipParams, x0, duration: float = 0.15, options: IntegrationOptions | None = None, samples: int = 1501
):
    """The SLIP's stance from ``x0`` = [l, alpha, l_dot, alpha_dot] as a function of time:
    ``reference(t) -> (l, alpha, l_dot, alpha_dot)`` on [0, ``duration``] [s] (the stance equations
    go on past the take-off, so a robot that takes off late still has a reference).

    The solution is stored at ``samples`` equally spaced times with its derivative (the stance
    equations) and read back by cubic Hermite interpolation in Python floats, which is exact to
    the integration tolerance (the spacing is 0.1 ms) and a few microseconds per call.
    """
    options = options or defaults.GAIT_OPTIONS
    grid = np.linspace(0.0, duration, samples)
    sol = solve_ivp(stance_rhs(params), (0.0, duration), np.asarray(x0, float), t_eval=grid, **options.ivp())
    if not sol.success:
        raise SlipFallError(f"the SLIP reference could not be integrated: {sol.message}")
    f = stance_rhs(params)
    return hermite_reference(grid, sol.y.T.tolist(), [f(float(t), x) for t, x in zip(grid, sol.y.T)])


def hermite_reference(grid, X, D):
    """``reference(t) -> state``: the cubic Hermite interpolant of the states ``X`` and their
    derivatives ``D`` (lists of lists of floats) at the equally spaced times ``grid`` [s], in Python
    floats; past the grid's end, the last interval's cubic extrapolated (the stance references)."""
    samples, duration = len(grid), float(grid[-1])
    h = float(grid[1] - grid[0])

    def reference(t: float):
        k = min(max(int(t / h), 0), samples - 2)
        s = min(max((t - k * h) / h, 0.0), 1.0) if t <= duration else (t - k * h) / h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        x0_, x1_, d0, d1 = X[k], X[k + 1], D[k], D[k + 1]
        return [h00 * a + h10 * h * da + h01 * b + h11 * h * db for a, b, da, db in zip(x0_, x1_, d0, d1)]

    return reference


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
    t = (vy0 + math.sqrt(disc)) / gravity
    if t <= 0:  # both roots in the past: already below the height and falling
        raise SlipFallError(
            f"the CoM is at {y0:.4f} m, falling at {vy0:.3f} m/s, already below the touchdown height {height:.4f} m"
        )
    return t


def simulate_slip_flight(
    params: SlipParams, state0, touchdown_angle: float, options: IntegrationOptions | None = None, t_max: float = 10.0
):
    """Integrate the ballistic flight from CoM state [x, y, vx, vy] until touchdown.

    Returns (t, X, touchdown state [x, y, vx, vy]).
    """
    options = options or SLIP_OPTIONS
    h = params.leg_length * math.cos(touchdown_angle)
    g = params.gravity

    def rhs(t, x):
        return [x[2], x[3], 0.0, -g]

    def ev(t, x):
        return x[1] - h

    ev.terminal, ev.direction = True, -1.0  # type: ignore[attr-defined]
    state0 = np.asarray(state0, float)
    apex = state0[1] + max(state0[3], 0.0) ** 2 / (2 * g)
    if apex < h:
        raise SlipFallError(
            f"the flight apex {apex:.4f} m is below the touchdown height {h:.4f} m (touchdown angle "
            f"{touchdown_angle:.4g} rad): the leg cannot reach the ground from above"
        )
    sol = solve_ivp(rhs, (0.0, t_max), state0, events=[ev], **options.ivp())
    if not len(sol.t_events[0]):
        raise SlipFallError(f"the SLIP did not touch down within {t_max} s of flight")
    return sol.t, sol.y, sol.y_events[0][0]


# ---------------------------------------------------------------------------- steps
POLICIES = defaults.SLIP_POLICIES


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


def simulate_slip_step(
    params: SlipParams,
    section_state,
    touchdown_angle: float | None = None,
    policy: str = "fixed",
    options: IntegrationOptions | None = None,
) -> Step:
    """One step from the touchdown section state [alpha, l_dot, alpha_dot] (l = l0).

    The next touchdown angle comes from ``policy``; for "fixed" it is ``touchdown_angle``
    (default: this step's touchdown angle).
    """
    alpha, l_dot, alpha_dot = (float(v) for v in section_state)
    x0 = np.array([params.leg_length, alpha, l_dot, alpha_dot])
    stance = simulate_slip_stance(params, x0, options)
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


def poincare_map(
    params: SlipParams,
    section_state,
    touchdown_angle: float | None = None,
    policy: str = "fixed",
    options: IntegrationOptions | None = None,
) -> np.ndarray:
    """The step-to-step map on the touchdown section [alpha, l_dot, alpha_dot] (eq. 22)."""
    return simulate_slip_step(params, section_state, touchdown_angle, policy, options).next_touchdown[1:]


def simulate_slip_steps(
    params: SlipParams,
    section_state,
    n_steps: int,
    touchdown_angle: float | None = None,
    policy: str = "fixed",
    options: IntegrationOptions | None = None,
) -> list[Step]:
    """``n_steps`` consecutive steps; stops early (raising) if the SLIP falls."""
    if n_steps < 1:
        raise ParameterError(f"n_steps = {n_steps}: it must be >= 1")
    steps, x = [], np.asarray(section_state, float)
    td = float(x[0]) if touchdown_angle is None else touchdown_angle
    for _ in range(n_steps):
        step = simulate_slip_step(params, x, td, policy, options)
        steps.append(step)
        x = step.next_touchdown[1:]
    return steps


def apex_return_map(
    params: SlipParams,
    apex_height: float,
    energy: float,
    touchdown_angle: float,
    options: IntegrationOptions | None = None,
) -> float:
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
    step = simulate_slip_step(params, x0[1:], touchdown_angle, "fixed", options)
    return step.apex_height
