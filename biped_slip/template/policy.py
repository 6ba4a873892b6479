"""A template policy that survives ground it does not see: the touchdown angle chosen at each take-off
and the SLIP's energy regulated in each stance.

* **Energy** (:meth:`TerrainPolicy.stance_slip`): a stance's SLIP has a hysteretic leg
  (:class:`~biped_slip.template.slip.SlipParams`' ``hysteresis``: softer in compression and stiffer in
  decompression, or the reverse), so the motors change its energy by about epsilon k (l0 - l_min)^2
  without a jump in the force. epsilon is chosen at touchdown (secant steps on the SLIP's
  stance) to correct ``energy_gain`` of the gap between the measured CoM energy above the stance
  ground and the gait's (apex height and speed), within ``max_hysteresis``.
* **Touchdown angle** (:meth:`TerrainPolicy.touchdown_angle`): at take-off the flight is ballistic,
  so the next touchdown on the ground the controller stands on (it is blind to any other) is a
  function of the angle alone; the angle is the one whose next stance (with the energy correction
  it will get) returns the apex to the gait's height: deadbeat on the apex height (Wu & Geyer
  2013, for the ground the robot knows).
* **A ground that is not there** (a late contact): the landing leg reaches for it in the posture
  the angle asks for (``RunOptions.late_landing`` "reach"); an early or late contact is an impact
  (:func:`~biped_slip.sim.touchdown.touch_down`) and the next stance's SLIP starts from the
  measured post-contact CoM state, its rest length starting at the CoM's distance from the foot
  where the leg arrives longer than l0 (so the leg never pulls on the ground) and decaying to l0;
  its stiffness, hysteresis and hip torque chosen there (:meth:`TerrainPolicy.stance_slip`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..errors import ParameterError, SlipFallError
from .coordinates import polar_to_cartesian
from .fixed_step import FixedStepStance, fixed_step_stance
from .slip import SlipParams, rest_length_at, touchdown_state

#: [m] a leg this much longer than l0 at contact starts a SLIP whose rest length starts there.
REST_TOLERANCE = 1e-6
#: [J/kg] an energy gap below this is left alone (the conservative SLIP, bit for bit).
ENERGY_DEADBAND = 1e-6
#: the energy regulation's secant steps at most, and the energy [J/kg] they stop within.
SECANT_STEPS, ENERGY_TOLERANCE = 6, 1e-9
#: [m] a stance whose take-off misses the gait's apex by less keeps its stiffness.
APEX_DEADBAND = 1e-5
#: the adapted stiffness stays within k / this and k * this.
STIFFNESS_RANGE = 4.0
#: [kg m^2/s] an H_G gap below this is left alone.
H_DEADBAND = 1e-6
#: the hip torque acts over this share of the plain SLIP's stance (it ends before the take-off).
HIP_TORQUE_SHARE = 0.9
#: [rad] the touchdown angles the deadbeat search brackets within, about the gait's.
ANGLE_SEARCH = 0.35
#: [rad] the bracket about the first angle found in which the deadbeat angle with its own energy
#: correction is searched
REFINE_BRACKET = 0.01


@dataclass(frozen=True)
class TerrainPolicy:
    """The targets and gains of the terrain policy (SI units).

    Attributes
    ----------
    apex_height : float
        [m] the apex height above the ground the robot stands on (the gait's).
    speed : float
        [m/s] the horizontal apex speed (the gait's).
    nominal_angle : float
        [rad] the gait's touchdown angle (the deadbeat search starts there).
    energy_gain : float
        the share of the energy gap a stance corrects, in [0, 1] (0: no energy regulation).
    max_hysteresis : float
        the largest abs(epsilon) a stance may use, in [0, 1) (0.3: the stiffness changes by 30 %
        about k between compression and decompression, the peak force by about as much).
    deadbeat : bool
        choose the touchdown angle at each take-off (False: the gait's angle always).
    angular_momentum : float or None
        [kg m^2/s] the robot gait's H_G (about the CoM, at touchdown): a stance that starts with
        another (an impact changed it) gets the SLIP hip torque that brings it back
        (:class:`~biped_slip.template.slip.SlipParams`' ``hip_torque``); None: no H_G regulation.
    max_hip_torque : float
        [N m] the largest hip torque amplitude a stance may use.
    rest_decay_time : float
        [s] how fast the rest length of a leg that arrived longer than l0 returns to l0.
    rest_decay_margin : float
        >= 0: that rest length decays no faster than the leg shortens over this margin (its time
        constant at least margin * excess / abs(l_dot)), so the leg stays loaded from contact
        (0: ``rest_decay_time`` alone; a leg shortening slower than excess / rest_decay_time then
        unloads at once, the robot flies on).
    adapt_stiffness : bool
        a stance whose SLIP would not take off to the gait's apex (an early or late contact) gets
        the stiffness that does, within :data:`STIFFNESS_RANGE` of k (deadbeat only).
    """

    apex_height: float
    speed: float
    nominal_angle: float
    energy_gain: float = 1.0
    max_hysteresis: float = 0.3
    deadbeat: bool = True
    angular_momentum: float | None = None
    max_hip_torque: float = 5000.0
    adapt_stiffness: bool = True
    rest_decay_time: float = 0.01
    rest_decay_margin: float = 0.0

    def __post_init__(self):
        for name in ("apex_height", "speed", "nominal_angle"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f"policy {name} = {getattr(self, name)!r}: it must be finite")
        if not 0 <= self.energy_gain <= 1:
            raise ParameterError(f"energy_gain = {self.energy_gain!r}: a share of the energy gap in [0, 1]")
        if not 0 <= self.max_hysteresis < 1:
            raise ParameterError(f"max_hysteresis = {self.max_hysteresis!r}: it must be in [0, 1)")
        if not (math.isfinite(self.rest_decay_margin) and self.rest_decay_margin >= 0):
            raise ParameterError(f"rest_decay_margin = {self.rest_decay_margin!r}: it must be finite and >= 0")
        if not (math.isfinite(self.max_hip_torque) and self.max_hip_torque >= 0):
            raise ParameterError(f"max_hip_torque = {self.max_hip_torque!r} N m: it must be finite and >= 0")

    @classmethod
    def for_gait(cls, gait, **kwargs) -> "TerrainPolicy":
        """The policy that holds ``gait`` (a :class:`~biped_slip.template.gait.PeriodicGait`); ``kwargs``:
        the other fields (``angular_momentum``: the robot gait's H_G)."""
        return cls(float(gait.apex_height), float(gait.vx), float(gait.touchdown_angle), **kwargs)

    def target_energy(self, slip: SlipParams) -> float:
        """[J/kg] the gait's energy per unit mass above the ground (at its apex)."""
        return slip.gravity * self.apex_height + 0.5 * self.speed**2

    def stance_slip(
        self, slip: SlipParams, x0, angular_momentum: float | None = None, adapt: bool = True
    ) -> SlipParams:
        """The SLIP a stance from the touchdown state ``x0`` = [l, alpha, l_dot, alpha_dot] (about
        the stance foot) synchronizes with: a rest length that starts at max(l0, l) (a leg arriving
        long would pull on the ground otherwise) and decays back to l0 in ``rest_decay_time``
        (else a long leg takes off long and vaults: a blind 5 mm step up met 15 ms early, the leg
        4 cm long, took the next apex 2.5 cm or more too high at any stiffness), the hip torque
        that brings the robot's H_G (``angular_momentum`` [kg m^2/s] at touchdown) back to the
        gait's, the hysteresis that
        corrects the energy gap (the hip torque's work included) and, with ``adapt`` and
        :attr:`adapt_stiffness`, the stiffness whose take-off reaches the gait's apex (a contact
        that came early or late starts a stance the touchdown angle was not chosen for)."""
        x0 = np.asarray(x0, float)
        excess = float(x0[0]) - slip.leg_length
        base = slip
        if excess > REST_TOLERANCE:  # a long leg: unloaded at contact, its rest length back to l0
            tau = self.rest_decay_time
            if x0[2] < 0 and self.rest_decay_margin:  # no faster than the leg shortens: loaded
                tau = max(tau, self.rest_decay_margin * excess / -float(x0[2]))
            base = replace(slip, rest_excess=excess, rest_decay_time=tau)
        try:
            base = self._hip_torque(base, x0, angular_momentum)
            tuned = self._hysteresis(slip, base, x0)
            if adapt and self.adapt_stiffness and self.deadbeat:
                tuned = self._stiffness(slip, base, tuned, x0)
            return tuned
        except SlipFallError:
            return base

    def apex_miss(self, stance: SlipParams, x0) -> float:
        """[m] the apex after the stance of ``stance`` from ``x0`` less the gait's (NaN: no take-off)."""
        try:
            to = polar_to_cartesian(*_stance(stance, x0).takeoff)
        except SlipFallError:
            return math.nan
        return float(to[1] + max(to[3], 0.0) ** 2 / (2 * stance.gravity)) - self.apex_height

    def _stiffness(self, slip: SlipParams, base: SlipParams, tuned: SlipParams, x0) -> SlipParams:
        """``tuned`` with the stiffness (within :data:`STIFFNESS_RANGE` of k, its energy correction
        redone) whose take-off reaches the gait's apex, the nearest k that does; unchanged when it
        already does, or when none does."""
        if not abs(self.apex_miss(tuned, x0)) > APEX_DEADBAND:
            return tuned

        def at(log_k: float) -> SlipParams:
            return self._hysteresis(slip, replace(base, stiffness=base.stiffness * math.exp(log_k)), x0)

        grid = np.linspace(-math.log(STIFFNESS_RANGE), math.log(STIFFNESS_RANGE), 9)
        log_k, _ = _nearest_root(lambda v: self.apex_miss(at(v), x0), grid, 0.0, 1e-9)
        return tuned if log_k is None else at(log_k)

    def _hip_torque(self, base: SlipParams, x0, angular_momentum) -> SlipParams:
        """``base`` with the hip torque that returns H_G to the gait's within the stance (90 % of the
        plain SLIP's stance time), or unchanged."""
        if self.angular_momentum is None or angular_momentum is None or self.max_hip_torque == 0:
            return base
        gap = self.angular_momentum - float(angular_momentum)
        if abs(gap) < H_DEADBAND:
            return base
        duration = HIP_TORQUE_SHARE * _stance(base, x0).duration
        if duration <= 0:  # a leg that arrives extending at its rest length: no stance to act in
            return base
        amplitude = _clip(-2.0 * gap / duration, self.max_hip_torque)  # H_G changes by -A T / 2
        return replace(base, hip_torque=amplitude, hip_torque_time=duration)

    def _hysteresis(self, slip: SlipParams, base: SlipParams, x0) -> SlipParams:
        """``base`` with the hysteresis that corrects ``energy_gain`` of the energy gap."""
        if self.energy_gain == 0 or self.max_hysteresis == 0:
            return base
        wanted = self.energy_gain * (self.target_energy(slip) - specific_energy(base, x0))
        if abs(wanted) < ENERGY_DEADBAND:
            return base
        plain = _stance(base, x0)
        done = specific_energy(base, plain.takeoff, plain.duration) - specific_energy(base, x0)  # hip torque, rest
        wanted -= done
        squeeze = base.stiffness / base.mass * (base.leg_length - plain.min_length) ** 2
        epsilon = _clip(wanted / max(squeeze, 1e-9), self.max_hysteresis)
        e0, g0 = 0.0, 0.0  # secant on the energy the hysteresis adds (0 at epsilon = 0)
        for _ in range(SECANT_STEPS):
            gained = stance_energy_change(replace(base, hysteresis=epsilon), x0) - done
            if abs(gained - wanted) < ENERGY_TOLERANCE or gained == g0:
                break
            e0, g0, epsilon = epsilon, gained, epsilon + (wanted - gained) * (epsilon - e0) / (gained - g0)
            epsilon = _clip(epsilon, self.max_hysteresis)
            if epsilon == e0:  # at the bound
                break
        return replace(base, hysteresis=epsilon)

    def touchdown_angle(self, slip: SlipParams, com) -> float:
        """The touchdown angle [rad] for the flight from the CoM state ``com`` = [x, y, vx, vy] (y
        above the ground the robot stands on): the one whose next stance returns the apex to
        :attr:`apex_height` (the gait's angle when not :attr:`deadbeat`; where no angle in
        +-:data:`ANGLE_SEARCH` of it does, the one of those that comes nearest: a ground too high
        to regain the apex in one step)."""
        if not self.deadbeat:
            return self.nominal_angle
        y, vx, vy = float(com[1]), float(com[2]), float(com[3])
        g, l0 = slip.gravity, slip.leg_length
        apex = y + max(vy, 0.0) ** 2 / (2 * g)

        def touchdown(alpha: float):
            h = l0 * math.cos(alpha)
            if apex < h:
                return None  # the leg cannot reach the ground: far too high a ground for this angle
            return touchdown_state(slip, alpha, vx, -math.sqrt(max(vy * vy + 2 * g * (y - h), 0.0)))

        def miss(alpha: float, stance: SlipParams | None = None) -> float:  # NaN: no stance at this angle
            x0 = touchdown(alpha)
            if x0 is None:
                return math.nan
            # None: the stance with this angle's own energy correction
            return self.apex_miss(self.stance_slip(slip, x0, adapt=False) if stance is None else stance, x0)

        # the energy correction depends on the angle only through the compression: search with the
        # nominal angle's, then, near the angle found, with each angle's own (a fixed point: each
        # pass of "search with the last angle's correction" only gains a factor of about 10)
        a0 = self.nominal_angle
        x_nominal = touchdown(a0)
        stance = self.stance_slip(slip, x_nominal, adapt=False) if x_nominal is not None else slip
        grid = a0 + ANGLE_SEARCH * np.linspace(-1.0, 1.0, 9)
        alpha, values = _nearest_root(lambda a: miss(a, stance), grid, a0, 1e-10)
        if alpha is None:  # no angle in reach returns the apex: the one that comes nearest (the gait's if none)
            finite = [(abs(v), a) for v, a in zip(values, grid) if v is not None and math.isfinite(v)]
            return float(min(finite)[1]) if finite else a0
        refined, _ = _nearest_root(miss, [alpha - REFINE_BRACKET, alpha + REFINE_BRACKET], alpha, 1e-10)
        return alpha if refined is None else refined


def _nearest_root(f, grid, centre: float, xtol: float):
    """The root of ``f`` in the bracket of consecutive ``grid`` points, f changing sign, nearest
    ``centre`` (brentq), with the values on the grid; (None, values) where f changes sign nowhere (a
    NaN, where f has no value, brackets nothing). The brackets are tried nearest first and ``f``
    evaluated only where one is tried (a value not needed is None)."""
    from scipy.optimize import brentq

    values: list[float | None] = [None] * len(grid)

    def value(i: int) -> float:
        if values[i] is None:
            values[i] = f(float(grid[i]))
        return values[i]  # type: ignore[return-value]

    for _, i in sorted((abs(grid[i] + grid[i + 1] - 2 * centre), i) for i in range(len(grid) - 1)):
        if value(i) * value(i + 1) < 0:
            return float(brentq(f, grid[i], grid[i + 1], xtol=xtol)), values
    return None, values


def specific_energy(slip: SlipParams, x, t: float = 0.0) -> float:
    """[J/kg] a stance state's energy per unit mass above the stance foot, the leg's included (its
    rest length the one at ``t`` [s] from touchdown)."""
    l, alpha, l_dot, alpha_dot = (float(v) for v in x)
    return (
        0.5 * (l_dot**2 + (l * alpha_dot) ** 2)
        + slip.gravity * l * math.cos(alpha)
        + 0.5 * slip.stiffness / slip.mass * (l - rest_length_at(slip, t)) ** 2
    )


def stance_energy_change(slip: SlipParams, x0) -> float:
    """[J/kg] what the SLIP's stance from ``x0`` gains between touchdown and take-off."""
    st = _stance(slip, x0)
    return specific_energy(slip, st.takeoff, st.duration) - specific_energy(slip, x0)


def _stance(slip: SlipParams, x0) -> FixedStepStance:
    """The stance of ``slip`` from ``x0`` by :func:`~biped_slip.template.fixed_step.fixed_step_stance`,
    remembered: the searches ask for the same stance more than once (the energy correction's last
    secant step is the stance whose apex is asked next)."""
    return _remembered_stance(slip, tuple(float(v) for v in np.asarray(x0, float).ravel()))


@lru_cache(maxsize=256)
def _remembered_stance(slip: SlipParams, x0: tuple) -> FixedStepStance:
    return fixed_step_stance(slip, x0)


def _clip(value: float, bound: float) -> float:
    return max(-bound, min(bound, float(value)))
