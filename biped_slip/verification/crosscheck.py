"""Pinocchio checked against two independent references, on any kneed-biped description.

* the sympy derivation of the paper's equations (:mod:`biped_slip.verification.symbolic`), with its
  parameters read from the description (not Table I): D, C, B, the CoM, rho, gamma, their
  gradients and drift terms, and the energy;
* MuJoCo, a second engine reading the same URDF: mass matrix, bias forces (Coriolis, centrifugal,
  gravity) and CoM.

Every comparison runs at random states and reports, per quantity, the largest relative error
max abs(a - b) / max(1, max abs(b)) over the states (b: the reference). ``biped-slip check`` prints it.

MuJoCo reads the ``<mujoco><compiler .../></mujoco>`` element inside the shipped URDFs (other
URDF parsers ignore it). It bounds every body's mass and principal inertias from below by 1e-12
(``boundmass``, ``boundinertia``), because MuJoCo refuses the idealized bodies (thin rods with no
inertia about their own axis, the series variant's massless motor shafts). In the plane only the
inertia about z acts, and the 1e-12 kg m^2 a shaft gains is 3e-13 of its reflected rotor inertia
(3.75 kg m^2): the planar dynamics are unchanged at the 1e-9 level the check asserts. A user's URDF
without that element gets it added in memory (:func:`~biped_slip.plant.mjcf.mujoco_urdf_text`).
"""

from __future__ import annotations

import numpy as np

from ..defaults import CHECK_SEED, CHECK_STATES, CHECK_TOLERANCE
from ..errors import ParameterError
from ..plant.mjcf import mujoco_model
from ..robot.com_polar import com_polar
from .symbolic import SymbolicBiped


def _relative(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def random_states(biped, n: int, seed: int = CHECK_SEED):
    """``n`` random (q, qd) in paper coordinates: stance thigh within +-0.6 rad of vertical,
    the other angles within +-1.5 rad, rates within +-8 rad/s (seeded)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.uniform(-1.5, 1.5, biped.n)
        q[0] = rng.uniform(-0.6, 0.6)
        out.append((q, rng.uniform(-8, 8, biped.n)))
    return out


def compare_symbolic(biped, states: int = CHECK_STATES, seed: int = CHECK_SEED) -> dict[str, float]:
    """Largest relative error of each Pinocchio quantity against the sympy model of the same
    description (:meth:`~biped_slip.verification.symbolic.SymbolicBiped.from_biped`)."""
    sym = SymbolicBiped.from_biped(biped)
    data = biped.model.createData()
    err: dict[str, float] = {}

    def keep(name, a, b):
        err[name] = max(err.get(name, 0.0), _relative(a, b))

    for q, qd in random_states(biped, states, seed):
        s = sym.evaluate(q, qd)
        D, C, B = biped.paper_dynamics(q, qd)
        keep("mass matrix D", D, s["D"])
        keep("bias C (Coriolis, gravity, springs)", C, s["C"])
        keep("actuation B", B, s["B"])
        qp, vp = biped.to_pinocchio(q, qd)
        p = com_polar(biped.model, data, qp, vp)
        keep("CoM", p.com, s["com"])
        keep("rho", p.rho, s["rho"])
        keep("gamma", p.gamma, s["gamma"])
        keep("d rho / dq", p.jacobian_rho @ biped.T, s["grad_rho"])
        keep("d gamma / dq", p.jacobian_gamma @ biped.T, s["grad_gamma"])
        keep("drift of rho", p.drift_rho, s["drift_rho"])
        keep("drift of gamma", p.drift_gamma, s["drift_gamma"])
        keep("energy", biped.energy(qp, vp), s["energy"])
    return err


def compare_mujoco(biped, states: int = CHECK_STATES, seed: int = CHECK_SEED) -> dict[str, float]:
    """Largest relative error of Pinocchio's mass matrix (armature included), bias forces
    (nonLinearEffects: Coriolis, centrifugal, gravity; springs excluded) and CoM against MuJoCo's."""
    import mujoco
    import pinocchio as pin

    model, qadr, dof = mujoco_model(biped)
    data = mujoco.MjData(model)
    pdata = biped.model.createData()
    err = {"mass matrix": 0.0, "bias forces": 0.0, "CoM": 0.0}
    M = np.zeros((model.nv, model.nv))
    for q_paper, qd_paper in random_states(biped, states, seed):
        q, v = biped.to_pinocchio(q_paper, qd_paper)
        data.qpos[qadr] = q
        data.qvel[dof] = v
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        err["mass matrix"] = max(err["mass matrix"], _relative(pin.crba(biped.model, pdata, q), M[np.ix_(dof, dof)]))
        err["bias forces"] = max(
            err["bias forces"], _relative(pin.nonLinearEffects(biped.model, pdata, q, v), data.qfrc_bias[dof])
        )
        err["CoM"] = max(err["CoM"], _relative(pin.centerOfMass(biped.model, pdata, q), data.subtree_com[0]))
    return err


def check_description(
    biped, states: int = CHECK_STATES, seed: int = CHECK_SEED, tolerance: float = CHECK_TOLERANCE, mujoco: bool = True
) -> dict:
    """Both comparisons as one JSON-ready report: rows (quantity, reference, max_relative_error,
    ok), ``ok`` overall, and notes."""
    if states < 1:
        raise ParameterError(f"states = {states}: it must be >= 1")
    if not tolerance > 0:
        raise ParameterError(f"tolerance = {tolerance}: it must be > 0")
    rows = [
        {"quantity": k, "reference": "sympy", "max_relative_error": v}
        for k, v in compare_symbolic(biped, states, seed).items()
    ]
    notes = []
    if mujoco:
        rows += [
            {"quantity": k, "reference": "mujoco", "max_relative_error": v}
            for k, v in compare_mujoco(biped, states, seed).items()
        ]
    else:
        notes.append("MuJoCo comparison skipped (--no-mujoco)")
    for row in rows:
        row["ok"] = bool(row["max_relative_error"] <= tolerance)
    return {
        "robot": biped.variant,
        "urdf": str(biped.description.urdf_path),
        "states": states,
        "seed": seed,
        "tolerance": tolerance,
        "rows": rows,
        "ok": all(r["ok"] for r in rows),
        "notes": notes,
    }
