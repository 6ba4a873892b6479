"""The Pinocchio models: coordinate map, kinematics, masses, actuation, passive energy and momentum."""

import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from biped_slip.robot.assets import URDF_DIR, VARIANTS
from biped_slip.robot.model import build_biped

L1, L2 = 0.45, 0.5


def d(theta):
    return np.array([math.sin(theta), -math.cos(theta)])


def paper_points(q):
    q1, q2, q3, q4 = q[:4]
    A = np.zeros(2)
    B = A - L2 * d(q1 + q2)
    H = B - L1 * d(q1)
    C = H + L1 * d(q3)
    D = C + L2 * d(q3 + q4)
    return A, B, H, C, D


def test_every_variant_file_exists():
    for files in VARIANTS.values():
        assert files.urdf_path.is_file() and files.srdf_path.is_file()
        assert files.urdf_path.parent == URDF_DIR


def test_models_found_from_another_folder(tmp_path):
    code = (
        "from biped_slip.robot.model import build_biped; b = build_biped('series'); "
        "print(b.n, b.description.urdf_path.is_file())"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["7", "True"]


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_total_mass_and_segment_inertias(variant):
    b = build_biped(variant)
    assert b.total_mass == pytest.approx(80.0, abs=1e-12)
    assert b.model.gravity.linear.tolist() == [0.0, -9.81, 0.0]
    table = {
        "stance_shank": (7.0, 0.5, 0.146),
        "stance_thigh": (8.0, 0.45, 0.135),
        "swing_thigh": (8.0, 0.45, 0.135),
        "swing_shank": (7.0, 0.5, 0.146),
    }
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(b.description.urdf_path), build_scene_graph=False, load_meshes=False)
    for link in urdf.robot.links:
        if link.name in table:
            m, l, izz = table[link.name]
            assert link.inertial.mass == m
            assert link.inertial.inertia[2, 2] == izz  # Table I value
            # Table I rounds m l^2 / 12 to three digits: 0.135 exactly, 0.1458 -> 0.146
            assert abs(izz - m * l * l / 12) / izz < 1.5e-3
            assert abs(link.inertial.origin[1, 3]) == pytest.approx(l / 2)  # CoM at mid-length


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_paper_map_round_trip(variant, rng):
    b = build_biped(variant)
    for _ in range(20):
        q, qd = rng.uniform(-2, 2, b.n), rng.uniform(-5, 5, b.n)
        qp, vp = b.to_pinocchio(q, qd)
        q2, qd2 = b.to_paper(qp, vp)
        np.testing.assert_allclose(q2, q, atol=1e-14)
        np.testing.assert_allclose(qd2, qd, atol=1e-14)
        foot, foot_dot = rng.normal(size=2), rng.normal(size=2)
        r = b.flight_to_paper(*b.flight_to_pinocchio(foot, foot_dot, q, qd))
        for got, want in zip(r, (foot, foot_dot, q, qd)):
            np.testing.assert_allclose(got, want, atol=1e-13)


@pytest.mark.parametrize("variant", ["parallel", "series"])
def test_forward_kinematics_matches_conventions(variant, rng):
    b = build_biped(variant)
    names = ["stance_foot", "stance_knee", "hip", "swing_knee", "swing_foot"]
    for _ in range(20):
        q = rng.uniform(-2, 2, b.n)
        pin.framesForwardKinematics(b.model, b.data, b.to_pinocchio(q))
        for name, want in zip(names, paper_points(q)):
            got = b.data.oMf[b.model.getFrameId(name)].translation
            np.testing.assert_allclose(got[:2], want, atol=1e-14)
            assert got[2] == 0.0
        # the flight model, foot A moved to a random place, gives the same points shifted
        foot = rng.normal(size=2)
        qf, _ = b.flight_to_pinocchio(foot, np.zeros(2), q, np.zeros(b.n))
        pin.framesForwardKinematics(b.flight_model, b.flight_data, qf)
        for name, want in zip(names, paper_points(q)):
            got = b.flight_data.oMf[b.flight_model.getFrameId(name)].translation
            np.testing.assert_allclose(got[:2], want + foot, atol=1e-13)


def test_actuation_matrices_are_the_papers():
    kg = 50.0
    b = build_biped("parallel")
    np.testing.assert_array_equal(b.B_paper, kg * np.array([[-1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1]]))
    s = build_biped("series")
    np.testing.assert_array_equal(s.B_paper, kg * np.vstack([np.zeros((4, 3)), np.eye(3)]))  # eq. 7
    b2 = build_biped("parallel", gear_ratio=20.0)
    np.testing.assert_array_equal(b2.B_paper, b.B_paper * 20 / 50)


@pytest.mark.parametrize("ir", [None, 0.0, 2e-3])
def test_armature_is_reflected_rotor_inertia(ir):
    b = build_biped("parallel", rotor_inertia=ir)
    want = (1.5e-3 if ir is None else ir) * 50**2
    np.testing.assert_allclose(b.model.armature, [0, want, want, want])
    M0 = pin.crba(build_biped("parallel", rotor_inertia=0.0).model, pin.Data(b.model), np.zeros(4)).copy()
    M = pin.crba(b.model, b.data, np.zeros(4))
    np.testing.assert_allclose(np.diag(M - M0), [0, want, want, want], atol=1e-12)
    s = build_biped("series", rotor_inertia=ir if ir else 1.5e-3)
    assert np.all(s.model.armature[:4] == 0) and np.all(s.model.armature[4:] > 0)


def test_series_spring_torque_and_parallel_springs():
    s = build_biped("series")
    q = np.array([0.1, -0.3, 0.2, -0.5, 0.3, -0.1, -0.2])  # paper coordinates
    tau_paper = s.T.T @ s.springs.torque(s.to_pinocchio(q))
    dq = np.array([q[4] - (q[2] - q[0]), q[5] - q[1], q[6] - q[3]])
    k = np.array([200.0, 1000.0, 500.0])
    # torque on each motor = -K (motor - link); on the links, K (motor - link) along each relative coordinate
    np.testing.assert_allclose(tau_paper[4:], -k * dq, atol=1e-12)
    np.testing.assert_allclose(tau_paper[:4], [-k[0] * dq[0], k[1] * dq[1], k[0] * dq[0], k[2] * dq[2]], atol=1e-12)
    p = build_biped("parallel")
    qp = np.array([0.1, -0.3, 0.2, -0.5])
    tau = p.T.T @ p.springs.torque(p.to_pinocchio(qp))
    fk = [200 * (qp[2] - qp[0]), 1000 * (qp[1] + math.pi / 4), 500 * (qp[3] + math.pi / 4)]
    np.testing.assert_allclose(tau, [fk[0], -fk[1], -fk[0], -fk[2]], atol=1e-12)
    assert np.all(build_biped("nospring").springs.k == 0)
    # the affine form A q + b used in the hot loop equals the spring-by-spring assembly
    for b in (p, s):
        for qq in (np.zeros(b.n), np.linspace(-1, 1, b.n)):
            np.testing.assert_allclose(b.springs.torque(qq), b.springs.torque_from_deflection(qq), atol=1e-12)
            np.testing.assert_allclose(
                b.flight_springs.torque(b.flight_to_pinocchio([0, 0], [0, 0], qq, qq)[0]),
                b.flight_springs.torque_from_deflection(b.flight_to_pinocchio([0, 0], [0, 0], qq, qq)[0]),
                atol=1e-12,
            )


@pytest.mark.parametrize("variant,ir", [("parallel", None), ("parallel", 0.0), ("nospring", None), ("series", None)])
def test_passive_stance_conserves_energy(variant, ir, rng):
    b = build_biped(variant, rotor_inertia=ir)
    q0 = b.to_pinocchio(np.array([0.3, -0.6, -0.2, -1.0, -0.4, -0.5, -1.1][: b.n]))
    v0 = rng.uniform(-1, 1, b.n)

    def rhs(t, y):
        q, v = y[: b.n], y[b.n :]
        return np.concatenate([v, pin.aba(b.model, b.data, q, v, b.springs.torque(q))])

    sol = solve_ivp(rhs, (0, 0.5), np.concatenate([q0, v0]), method="DOP853", rtol=1e-12, atol=1e-12)
    e = [b.energy(y[: b.n], y[b.n :]) for y in sol.y.T]
    scale = max(abs(e[0]), 1.0)
    assert np.max(np.abs(np.array(e) - e[0])) / scale < 1e-9
    assert np.ptp(sol.y[1]) > 0.05  # it really moved


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_passive_flight_energy_parabola_and_angular_momentum(variant, rng):
    b = build_biped(variant)
    m = b.flight_model
    dd = b.flight_data
    q0, v0 = b.flight_to_pinocchio([0.2, 0.1], [3.0, 1.0], np.array([0.5, -0.8, -0.3, -1.0]), rng.uniform(-2, 2, 4))

    assert m.nq == m.nv  # the composite root (x, y, rotation): v = dq/dt

    def state(y):
        return y[: m.nq], y[m.nq :]

    def rhs(t, y):
        q, v = state(y)
        return np.concatenate([v, pin.aba(m, dd, q, v, b.flight_springs.torque(q))])

    T = 0.4
    sol = solve_ivp(rhs, (0, T), np.concatenate([q0, v0]), method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    e0 = b.flight_energy(q0, v0)
    pin.ccrba(m, dd, q0, v0)
    c0 = dd.com[0][:2].copy()
    vc0 = dd.vcom[0][:2].copy() if hasattr(dd, "vcom") else None
    pin.centerOfMass(m, dd, q0, v0)
    vc0 = dd.vcom[0][:2].copy()
    L0 = pin.computeCentroidalMomentum(m, dd, q0, v0).angular[2]
    for t in np.linspace(0, T, 9):
        y = sol.sol(t)
        q, v = state(y)
        assert abs(b.flight_energy(q, v) - e0) / abs(e0) < 1e-9
        pin.centerOfMass(m, dd, q, v)
        np.testing.assert_allclose(dd.com[0][:2], c0 + vc0 * t + 0.5 * np.array([0, -9.81]) * t * t, atol=1e-9)
        L = pin.computeCentroidalMomentum(m, dd, q, v).angular[2]
        assert abs(L - L0) < 1e-8 * max(1.0, abs(L0))
    assert abs(L0) > 1e-3  # a non-trivial momentum was conserved
