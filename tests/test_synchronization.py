"""The synchronization law: exactness, any Pinocchio model, and the series robot's B' = 0."""

import numpy as np
import pinocchio as pin
import pytest

from biped_slip.control.laws import biped_control
from biped_slip.control.pinv import b_prime, synchronizing_control
from biped_slip.errors import SynchronizationImpossible
from biped_slip.robot.com_polar import com_polar
from biped_slip.robot.model import build_biped
from biped_slip.template.slip import SlipParams, stance_accelerations

P = SlipParams()


def random_stance_state(b, rng):
    q = np.array([rng.uniform(0.4, 1.0), rng.uniform(-1.3, -0.4), rng.uniform(-0.6, 0.3), rng.uniform(-1.6, -0.5)])
    if b.is_series:
        q = np.concatenate([q, [q[2] - q[0], q[1], q[3]] + rng.uniform(-0.1, 0.1, 3)])
    return b.to_pinocchio(q, rng.uniform(-5, 5, b.n))


@pytest.mark.parametrize("variant,ir", [("parallel", None), ("parallel", 0.0), ("nospring", None), ("nospring", 0.0)])
def test_law_reproduces_slip_accelerations_through_aba(variant, ir, rng):
    b = build_biped(variant, rotor_inertia=ir)
    for _ in range(30):
        q, v = random_stance_state(b, rng)
        terms = biped_control(b, q, v, P)
        a = pin.aba(b.model, b.data, q, v, b.generalized_forces(q, terms.u))  # forward dynamics, independent of the law
        p = com_polar(b.model, b.data, q, v)
        got = p.drift + p.jacobian @ a
        want = stance_accelerations(P, p.rho, p.gamma, p.rho_dot, p.gamma_dot)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * max(1, np.max(np.abs(want))))
        # minimum norm: u is orthogonal to the null space of B'
        null = np.linalg.svd(terms.B_prime)[2][-1]
        assert abs(null @ terms.u) <= 1e-9 * np.linalg.norm(terms.u)


def test_series_b_prime_is_zero_and_law_raises(rng):
    b = build_biped("series")
    for _ in range(20):
        q, v = random_stance_state(b, rng)
        assert np.linalg.norm(b_prime(b.model, b.data, q, b.B)) <= 1e-12
    with pytest.raises(SynchronizationImpossible, match=r"B' = J M\^-1 B vanishes.*motor output angles") as info:
        biped_control(b, q, v, P)
    assert info.value.b_prime_norm <= 1e-12
    # the parallel robot's B' has full rank at the same link posture
    bp = build_biped("parallel")
    assert np.linalg.matrix_rank(b_prime(bp.model, bp.data, bp.to_pinocchio(b.to_paper(q)[:4]), bp.B)) == 2


def _fd_check(model, data, q, v, origin, plane, rng, eps=1e-6):
    p = com_polar(model, data, q, v, origin, plane)
    for _ in range(3):
        dq = rng.normal(size=model.nv)
        qp = pin.integrate(model, q, dq * eps)
        qm = pin.integrate(model, q, -dq * eps)
        pp, pm = com_polar(model, data, qp, v, origin, plane), com_polar(model, data, qm, v, origin, plane)
        assert (pp.rho - pm.rho) / (2 * eps) == pytest.approx(p.jacobian_rho @ dq, abs=1e-6)
        assert (pp.gamma - pm.gamma) / (2 * eps) == pytest.approx(p.jacobian_gamma @ dq, abs=1e-6)
    # drift: second derivative along the path q(t) = integrate(q, v t) with zero acceleration
    h = 1e-4
    f = [com_polar(model, data, pin.integrate(model, q, v * t), v, origin, plane) for t in (-h, 0.0, h)]
    assert (f[2].rho - 2 * f[1].rho + f[0].rho) / h**2 == pytest.approx(
        p.drift_rho, abs=1e-4 * max(1, abs(p.drift_rho))
    )
    assert (f[2].gamma - 2 * f[1].gamma + f[0].gamma) / h**2 == pytest.approx(
        p.drift_gamma, abs=1e-4 * max(1, abs(p.drift_gamma))
    )
    assert p.rho_dot == pytest.approx(p.jacobian_rho @ v, abs=1e-12)


def test_com_polar_on_the_biped_against_finite_differences(rng):
    b = build_biped("parallel")
    for _ in range(5):
        q, v = random_stance_state(b, rng)
        _fd_check(b.model, b.data, q, v, None, (0, 1), rng)


def test_com_polar_and_law_on_a_third_party_model(rng):
    import example_robot_data as erd  # a declared dependency (example-robot-data-loaders)

    robot = erd.load("double_pendulum")
    model, data = robot.model, robot.data
    # the double pendulum swings in the y-z plane (RX joints); gravity along -z
    for _ in range(5):
        q = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
        v = rng.normal(size=model.nv)
        _fd_check(model, data, q, v, np.array([0.0, 0.0, 0.0]), (1, 2), rng)
    # the law on it: two motors, two polar coordinates, exact through ABA
    q = np.array([2.5, 0.7])
    v = np.array([0.3, -0.2])
    B = np.eye(2)
    slip = SlipParams(mass=float(sum(i.mass for i in model.inertias)), leg_length=0.2, stiffness=50.0)
    terms = synchronizing_control(model, data, q, v, B, np.zeros(2), slip, plane=(1, 2))
    a = pin.aba(model, data, q, v, B @ terms.u)
    p = com_polar(model, data, q, v, plane=(1, 2))
    np.testing.assert_allclose(p.drift + p.jacobian @ a, terms.slip_acceleration, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("variant,ir", [("parallel", 1.5e-3), ("nospring", 0.0)])
def test_pinocchio_law_matches_symbolic_law(variant, ir, rng):
    from biped_slip.verification.symbolic import SymbolicBiped, SymbolicParams

    b = build_biped(variant, rotor_inertia=ir)
    sym = SymbolicBiped(variant, SymbolicParams(rotor_inertia=ir))
    for _ in range(20):
        q, v = random_stance_state(b, rng)
        qp, qdp = b.to_paper(q, v)
        u_sym, qdd_sym = sym.sync_law(qp, qdp, P)
        terms = biped_control(b, q, v, P)
        np.testing.assert_allclose(terms.u, u_sym, rtol=1e-8, atol=1e-8 * np.max(np.abs(u_sym)))
        np.testing.assert_allclose(b.T_inv @ terms.qdd, qdd_sym, rtol=1e-8, atol=1e-8 * np.max(np.abs(qdd_sym)))


def test_rank_test_still_fires_after_the_first_call(rng):
    from biped_slip.control.laws import biped_law

    b = build_biped("parallel")
    law = biped_law(b, P)
    q, v = random_stance_state(b, rng)
    law(q, v)  # full rank: passes, and sets the cheap threshold
    law._Bh[:, :-1] = 0.0  # the actuation vanishes after the first call
    with pytest.raises(SynchronizationImpossible):
        law(q, v)
