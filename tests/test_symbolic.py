"""Pinocchio against the independent sympy derivation of the paper's equations (eq. 1-7, 11-14)."""

import numpy as np
import pytest

from biped_slip.robot.com_polar import com_polar
from biped_slip.robot.model import build_biped
from biped_slip.verification.symbolic import SymbolicBiped, SymbolicParams

N_STATES = 50


def close(a, b, tol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(a - b)) <= tol * scale, (np.max(np.abs(a - b)), scale)


@pytest.mark.parametrize("variant", ["parallel", "nospring", "series"])
@pytest.mark.parametrize("rotor_inertia", [1.5e-3, 0.0])
def test_pinocchio_matches_symbolic(variant, rotor_inertia, rng):
    if variant == "series" and rotor_inertia == 0.0:
        rotor_inertia = 4e-4  # the series robot needs rotors (massless motor shafts); another value
    b = build_biped(variant, rotor_inertia=rotor_inertia)
    free = dict(stance_knee_free=0.0, swing_knee_free=0.0) if variant == "series" else {}  # series: relaxed at 0
    sym = SymbolicBiped(variant, SymbolicParams(rotor_inertia=rotor_inertia, **free))
    for _ in range(N_STATES):
        q = rng.uniform(-1.5, 1.5, b.n)
        q[0] = rng.uniform(-0.6, 0.6)
        qd = rng.uniform(-8, 8, b.n)
        s = sym.evaluate(q, qd)
        D, C, B = b.paper_dynamics(q, qd)
        close(D, s["D"])
        close(C, s["C"])
        close(B, s["B"])
        qp, vp = b.to_pinocchio(q, qd)
        p = com_polar(b.model, b.data, qp, vp)
        close(p.com, s["com"])
        close(p.rho, s["rho"])
        close(p.gamma, s["gamma"])
        close(p.jacobian_rho @ b.T, s["grad_rho"])  # d rho / d q_paper
        close(p.jacobian_gamma @ b.T, s["grad_gamma"])
        close(p.drift_rho, s["drift_rho"])
        close(p.drift_gamma, s["drift_gamma"])
        close(p.drift_rho, qd @ s["hess_rho"] @ qd)
        close(b.energy(qp, vp), s["energy"])


def test_symbolic_model_is_cached_and_validates():
    import time

    SymbolicBiped("parallel")
    t = time.perf_counter()
    SymbolicBiped("parallel", SymbolicParams(k_hip=10.0))
    assert time.perf_counter() - t < 0.5  # derived once, reused for other parameter values
    with pytest.raises(ValueError, match="m1"):
        SymbolicParams(m1=0.0)
    with pytest.raises(ValueError, match="rotor_inertia"):
        SymbolicParams(rotor_inertia=-1.0)
