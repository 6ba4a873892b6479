"""The fixed-step SLIP stance (the terrain policy's and the sampled controller's fast path) against the
RK45 reference (:func:`biped_slip.template.slip.simulate_slip_stance`, rtol 1e-10)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from biped_slip.errors import ParameterError, SlipFallError
from biped_slip.template.coordinates import polar_to_cartesian
from biped_slip.template.fixed_step import _accelerations, fixed_step_reference, fixed_step_stance
from biped_slip.template.slip import (
    SlipParams,
    simulate_slip_stance,
    slip_stance_reference,
    stance_accelerations,
    touchdown_state,
)

P = SlipParams()
KINDS = {
    "plain": P,
    "hysteresis": replace(P, hysteresis=0.2),
    "hysteresis and hip torque": replace(P, hysteresis=-0.3, hip_torque=300.0, hip_torque_time=0.04),
    "decaying rest length": replace(P, rest_excess=0.03, rest_decay_time=0.01),
    "stiff": replace(P, stiffness=3e5),
}


def _cases():
    for alpha in (0.25, 0.4):
        for vy in (-0.3, -1.5):
            x0 = touchdown_state(P, alpha, 10.0, vy)
            for name, slip in KINDS.items():
                x = x0.copy()
                if slip.rest_excess:
                    x[0] += slip.rest_excess  # a leg that arrives long
                yield name, slip, x


def _apex(state) -> float:
    x = polar_to_cartesian(*state)
    return float(x[1] + max(x[3], 0.0) ** 2 / (2 * P.gravity))


def test_accelerations_are_the_reference_equations():
    rng = np.random.default_rng(3)
    for slip in KINDS.values():
        f = _accelerations(slip)
        for _ in range(50):
            l, a, ld, ad = 0.5 + 0.2 * rng.random(), rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-20, 0)
            t = rng.uniform(0, 0.06)
            np.testing.assert_allclose(f(t, l, a, ld, ad), stance_accelerations(slip, l, a, ld, ad, t), rtol=1e-13)


def test_fixed_step_stance_matches_rk45():
    # measured: the apex to 1.2e-8 m and the stance time to 5e-10 s at 400 steps a period (the
    # hysteresis's turn-over and the hip torque's end are the largest); the bounds leave 4 times that
    for name, slip, x0 in _cases():
        ref, fast = simulate_slip_stance(slip, x0), fixed_step_stance(slip, x0)
        assert abs(_apex(fast.takeoff) - _apex(ref.takeoff)) < 5e-8, name
        assert abs(fast.duration - ref.duration) < 2e-9, name
        assert fast.min_length == pytest.approx(float(np.min(ref.x[0])), abs=2e-5), name
        assert not fast.takeoff.flags.writeable  # the policy remembers stances: shared, so read-only


def test_fixed_step_stance_is_fourth_order_on_the_plain_slip():
    x0 = touchdown_state(P, 0.33, 10.0, -0.63)
    ref = _apex(simulate_slip_stance(P, x0).takeoff)
    coarse, fine = (abs(_apex(fixed_step_stance(P, x0, n).takeoff) - ref) for n in (100, 200))
    assert 10 < coarse / fine < 24  # 2^4 = 16 for RK4


def test_fixed_step_reference_matches_rk45_in_stance():
    # measured: 1.1e-8 worst over the stance (any state component, SI units)
    for name, slip, x0 in _cases():
        duration = simulate_slip_stance(slip, x0).duration
        ref, fast = slip_stance_reference(slip, x0, 0.3), fixed_step_reference(slip, x0, 0.3)
        for t in np.linspace(0.0, duration, 97):
            np.testing.assert_allclose(fast(t), ref(t), rtol=0, atol=5e-8, err_msg=name)


def test_fixed_step_stance_falls_and_unloads_as_the_reference():
    soft, drop = replace(P, stiffness=2000.0), touchdown_state(P, 0.1, 1.0, -3.0)  # a leg too soft to stop it
    for f in (simulate_slip_stance, fixed_step_stance):
        with pytest.raises(SlipFallError, match="fell in stance"):
            f(soft, drop)
    long_leg = replace(P, rest_excess=0.02, rest_decay_time=0.001)
    x0 = np.array([P.leg_length + 0.02, 0.3, -0.1, -14.0])  # the rest length shrinks faster than the leg
    fast = fixed_step_stance(long_leg, x0)
    assert fast.duration == 0.0 and np.array_equal(fast.takeoff, x0)
    assert simulate_slip_stance(long_leg, x0).duration == 0.0


@pytest.mark.parametrize(
    "x0, steps, pattern",
    [([0.69, 0.3, math.nan, 0.0], 400, "4 finite"), ([0.69, 0.3], 400, "4 finite"), ([0.69, 0.3, -1, -14], 8, ">= 16")],
)
def test_fixed_step_stance_bad_input(x0, steps, pattern):
    with pytest.raises(ParameterError, match=pattern):
        fixed_step_stance(P, x0, steps)
