"""The SLIP template: energy, symmetry, fixed points, stability and bad input."""

import math

import numpy as np
import pytest

from biped_slip.errors import NoPeriodicGaitError, ParameterError, SlipFallError
from biped_slip.template.coordinates import polar_to_cartesian
from biped_slip.template.gait import find_periodic_gait, map_jacobian, stability_map
from biped_slip.template.slip import (
    IntegrationOptions,
    SlipParams,
    apex_return_map,
    energy_flight,
    energy_stance,
    simulate_slip_flight,
    simulate_slip_stance,
    simulate_slip_steps,
    slip_matrices,
    stance_accelerations,
    touchdown_state,
)

P = SlipParams()


def test_energy_is_conserved_in_stance_and_flight():
    x0 = touchdown_state(P, 0.3, 8.0, -1.0)
    st = simulate_slip_stance(P, x0, IntegrationOptions(1e-12, 1e-12))
    e = np.array([energy_stance(P, x) for x in st.x.T])
    assert np.max(np.abs(e - e[0])) / e[0] <= 1e-8
    c = polar_to_cartesian(*st.takeoff)
    alpha_next = -st.takeoff[1]  # the mirror policy: always reachable from above
    t, X, td = simulate_slip_flight(P, c, alpha_next, IntegrationOptions(1e-12, 1e-12))
    ef = np.array([energy_flight(P, x) for x in X.T])
    assert np.max(np.abs(ef - e[0])) / e[0] <= 1e-8
    assert td[1] == pytest.approx(P.leg_length * math.cos(alpha_next), abs=1e-10)
    from biped_slip.errors import SlipFallError

    with pytest.raises(SlipFallError, match="apex .* below the touchdown height"):
        simulate_slip_flight(P, [0.0, 0.5, 1.0, 0.1], 0.3)


def test_matrices_match_accelerations():
    D, C = slip_matrices(P, 0.6, 0.2, -1.0, -5.0)
    np.testing.assert_allclose(-np.linalg.solve(D, C), stance_accelerations(P, 0.6, 0.2, -1.0, -5.0), rtol=1e-14)


def test_periodic_stance_is_time_symmetric(default_gait):
    g = default_gait
    st = simulate_slip_stance(P, [P.leg_length, *g.section_state], IntegrationOptions(1e-12, 1e-12))
    assert st.takeoff[1] == pytest.approx(-g.touchdown_angle, abs=1e-9)
    assert st.takeoff[2] == pytest.approx(-g.section_state[1], abs=1e-8)
    assert st.takeoff[3] == pytest.approx(g.section_state[2], abs=1e-8)


def test_fixed_point_residual_and_default_gait(default_gait):
    g = default_gait
    assert g.residual <= 1e-9
    assert g.vx == 10.0 and g.vy < 0
    assert g.touchdown["alpha"] == pytest.approx(0.33)
    assert g.stance_time > 0 and g.flight_time > 0 and g.peak_force > P.mass * P.gravity
    # apex height from the flight's ballistics
    assert g.apex_height == pytest.approx(P.leg_length * math.cos(0.33) + g.vy**2 / (2 * P.gravity), rel=1e-12)


def test_eigenvalues_energy_mode_and_apex_map(default_gait):
    g = default_gait
    # one eigenvalue is 1: energy is conserved
    assert abs(g.energy_eigenvalue - 1.0) < 1e-7
    # the Jacobian from the variational equations (with saltation at take-off) agrees with
    # central finite differences of the map, at two step sizes
    for step in (1e-5, 1e-4):
        J_fd = map_jacobian(P, g.section_state, g.touchdown_angle, "fixed", step=step)
        np.testing.assert_allclose(g.jacobian, J_fd, atol=1e-6 * np.max(np.abs(J_fd)) * (step / 1e-5) ** 2 + 1e-6)
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(J_fd))), np.sort(np.abs(g.eigenvalues)), atol=1e-5)
    m = find_periodic_gait(10.0, 0.33, policy="mirror")
    np.testing.assert_allclose(m.jacobian, map_jacobian(P, m.section_state, 0.33, "mirror"), atol=1e-6)
    # independent check: the apex-height return map at fixed energy has the same multiplier
    h, h_ = g.apex_height, 1e-5
    energy = P.mass * (P.gravity * h + 0.5 * g.speed**2)
    assert apex_return_map(P, h, energy, 0.33, IntegrationOptions(1e-12, 1e-12)) == pytest.approx(h, abs=1e-9)
    lam = (
        apex_return_map(P, h + h_, energy, 0.33, IntegrationOptions(1e-12, 1e-12))
        - apex_return_map(P, h - h_, energy, 0.33, IntegrationOptions(1e-12, 1e-12))
    ) / (2 * h_)
    rest = sorted(g.eigenvalues, key=lambda z: abs(z - 1))[1:]
    nontrivial = max(rest, key=abs)
    assert nontrivial.real == pytest.approx(lam, abs=1e-4)


def test_stable_gait_converges_and_unstable_diverges():
    stable = find_periodic_gait(10.0, 0.33)
    assert stable.verdict == "stable" and stable.stable
    x = stable.section_state + np.array([0.0, 0.02, 0.0])  # same alpha: perturb the touchdown velocity
    steps = simulate_slip_steps(P, x, 6, 0.33, "fixed", IntegrationOptions(1e-12, 1e-12))
    apex = [s.apex_height for s in steps]
    # the apex height converges to the fixed point of the perturbed energy level
    d = np.abs(np.diff(apex))
    assert d[-1] < 0.1 * d[0]
    unstable = find_periodic_gait(10.0, 0.25)
    assert unstable.verdict == "unstable" and unstable.max_abs_eigenvalue > 1.0
    x = unstable.section_state + np.array([0.0, 1e-4, 0.0])
    steps = simulate_slip_steps(P, x, 3, 0.25, "fixed", IntegrationOptions(1e-12, 1e-12))
    dev = [np.max(np.abs(s.next_touchdown[1:] - unstable.section_state)) for s in steps]
    assert dev[-1] > 3 * dev[0]


def test_mirror_policy_and_apex_height_mode(default_gait):
    m = find_periodic_gait(10.0, 0.33, policy="mirror")
    np.testing.assert_allclose(m.section_state, default_gait.section_state, atol=1e-10)
    assert m.verdict in ("stable", "unstable", "neutral")
    g = find_periodic_gait(10.0, apex_height=default_gait.apex_height)
    assert g.residual <= 1e-9
    assert g.apex_height == pytest.approx(default_gait.apex_height, abs=1e-9)


@pytest.mark.parametrize(
    "kwargs,pattern",
    [
        (dict(speed=-1.0), r"speed = -1.0 m/s: it must be a finite number > 0"),
        (dict(speed=0.0), r"speed = 0.0"),
        (dict(speed=10.0, touchdown_angle=0.0), r"touchdown_angle = 0.0 rad: it must be in \(0, pi/2\)"),
        (dict(speed=10.0, touchdown_angle=1.7), r"touchdown_angle = 1.7"),
        (dict(speed=10.0, policy="random"), r"unknown policy 'random'"),
    ],
)
def test_bad_gait_input(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern):
        find_periodic_gait(**kwargs)


def test_bad_slip_parameters():
    for name in ("stiffness", "mass", "leg_length"):
        with pytest.raises(ParameterError, match=name):
            SlipParams(**{name: -1.0})
        with pytest.raises(ParameterError, match=name):
            SlipParams(**{name: 0.0})


def test_no_fixed_point_is_a_clear_error():
    with pytest.raises(
        NoPeriodicGaitError, match=r"no periodic SLIP gait at speed 5.0 m/s, touchdown angle 0.45 rad.*searched"
    ):
        find_periodic_gait(5.0, 0.45)
    with pytest.raises(NoPeriodicGaitError):
        find_periodic_gait(10.0, 0.33, params=SlipParams(stiffness=500.0))


def test_small_stability_map_agrees_with_single_gaits():
    angles = np.array([0.25, 0.33, 0.45])
    smap = stability_map(angles, speeds=[5.0, 10.0])
    assert smap.max_abs_eigenvalue.shape == (2, 3)
    assert not smap.exists[0, 2]  # 5 m/s, 0.45 rad: no fixed point
    assert smap.max_abs_eigenvalue[1, 1] == pytest.approx(find_periodic_gait(10.0, 0.33).max_abs_eigenvalue, abs=1e-4)
    assert smap.stable[1, 1] and not smap.stable[1, 0]


def test_batch_map_agrees_with_solve_ivp_map(default_gait):
    from biped_slip.template.batch import batch_poincare_map
    from biped_slip.template.slip import poincare_map

    rng = np.random.default_rng(3)
    X = default_gait.section_state + rng.normal(scale=[0.02, 0.2, 0.3], size=(8, 3))
    for policy in ("fixed", "mirror"):
        nxt, _, t_st, t_fl, _ = batch_poincare_map(P, X[:, 0], X[:, 1], X[:, 2], 0.33, policy)
        checked = 0
        for i, x in enumerate(X):
            try:
                ref = poincare_map(P, x, 0.33, policy, IntegrationOptions(1e-12, 1e-12))
            except SlipFallError:  # no next touchdown: the batch says so with NaN
                assert np.all(np.isnan(nxt[:, i]))
                continue
            np.testing.assert_allclose(nxt[:, i], ref, atol=1e-7)
            checked += 1
            st = simulate_slip_stance(P, [P.leg_length, *x], IntegrationOptions(1e-12, 1e-12))
            assert t_st[i] == pytest.approx(st.duration, abs=1e-9)
        assert checked >= 5


def test_batch_gaits_agree_with_single_searches():
    from biped_slip.template.batch import batch_periodic_gaits

    cells = [(10.0, 0.33, 1e5), (10.0, 0.25, 1e5), (6.0, 0.3, 1e5), (10.0, 0.3, 60e3), (5.0, 0.45, 1e5)]
    vy, rho, status = batch_periodic_gaits(
        [c[0] for c in cells], [c[1] for c in cells], P, stiffnesses=[c[2] for c in cells]
    )
    for (v, a, k), y, r in zip(cells, vy, rho):
        try:
            g = find_periodic_gait(v, a, params=SlipParams(stiffness=k))
        except NoPeriodicGaitError:
            assert np.isnan(y) and np.isnan(r)
            continue
        assert y == pytest.approx(g.vy, abs=1e-7)
        assert r == pytest.approx(g.max_abs_eigenvalue, abs=1e-5)


def test_stability_map_on_two_processes_equals_one():
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    angles = np.linspace(0.2, 0.4, 4)
    done = []
    a = stability_map(angles, stiffnesses=[60e3, 100e3, 140e3], progress=done.append)
    assert sum(done) == 12
    with ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as pool:
        b = stability_map(angles, stiffnesses=[60e3, 100e3, 140e3], executor=pool)
    np.testing.assert_array_equal(a.max_abs_eigenvalue, b.max_abs_eigenvalue)
    np.testing.assert_array_equal(a.status, b.status)
    assert a.axis == "stiffness" and a.speed == 10.0


def test_one_stability_criterion_for_gaits_maps_and_cli():
    from biped_slip.template.gait import classify_stability

    # |lambda| = 0.9995 is inside the neutral band: "neutral" everywhere (the map used to say stable)
    assert classify_stability(0.9995) == "neutral"
    assert classify_stability(0.5) == "stable" and classify_stability(1.5) == "unstable"
    assert classify_stability(float("nan")) == "unknown"
    from biped_slip.template.batch import CONVERGED, NO_GAIT, NOT_CONVERGED
    from biped_slip.template.gait import StabilityMap

    smap = StabilityMap(
        "speed",
        np.array([10.0]),
        np.array([0.2, 0.3, 0.4, 0.5]),
        np.array([[0.9995, 0.5, np.nan, np.nan]]),
        np.array([[CONVERGED, CONVERGED, NO_GAIT, NOT_CONVERGED]]),
        "fixed",
        P,
    )
    assert list(smap.verdict[0]) == ["neutral", "stable", "no_gait", "not_converged"]
    assert not smap.stable[0, 0] and smap.stable[0, 1]
    assert smap.counts() == {"stable": 1, "neutral": 1, "unstable": 0, "no_gait": 1, "not_converged": 1}


def test_unconverged_cells_are_their_own_class():
    from biped_slip.template.batch import CONVERGED, NOT_CONVERGED, batch_periodic_gaits

    # one Illinois iteration cannot converge: the cells have a bracket but no fixed point yet
    vy, rho, status = batch_periodic_gaits([10.0, 10.0], [0.33, 0.3], P, iterations=1)
    assert np.all(status == NOT_CONVERGED) and np.all(np.isnan(rho))
    vy, rho, status = batch_periodic_gaits([10.0, 10.0], [0.33, 0.3], P)
    assert np.all(status == CONVERGED) and np.all(np.isfinite(rho))


def test_gait_without_stability_is_unknown():
    g = find_periodic_gait(10.0, 0.33, with_stability=False)
    assert g.verdict == "unknown" and not g.stable
    assert g.to_dict()["verdict"] == "unknown"


def test_slip_params_accept_any_real_number():
    p = SlipParams(mass=np.int64(80), leg_length=np.float32(0.69), stiffness=np.float64(1e5))
    assert p.mass == 80.0 and type(p.mass) is float and p.leg_length == pytest.approx(0.69)
    for bad in (True, "80", float("nan"), -1):
        with pytest.raises(ParameterError, match="mass"):
            SlipParams(mass=bad)


def test_flight_time_to_a_height_already_passed_is_a_fall():
    """Below the height and falling, both roots are in the past: no flight reaches it (it used to
    return a negative time, which surfaced as a bad plan duration)."""
    from biped_slip.template.slip import flight_time_to_height

    assert flight_time_to_height(0.70, 0.0, 0.65, 9.81) == pytest.approx(math.sqrt(2 * 0.05 / 9.81))
    with pytest.raises(SlipFallError, match="already below"):
        flight_time_to_height(0.60, -2.0, 0.65, 9.81)  # its apex (0.80 m) is in the past
