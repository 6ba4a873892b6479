"""Independent symbolic model of the kneed biped (sympy), derived as the paper does (eq. 1-7, 11-14).

Nothing here reads the URDF or calls Pinocchio: the joint positions are written as functions of
the paper coordinates (``CONVENTIONS.md``), the Lagrangian is formed from the rods, the hip mass,
the rotors and the springs, and Lagrange's equation gives

    D_s(q) qdd + C_s(q, qd) = B_s u.

The CoM polar coordinates rho, gamma (gamma from the vertical, ``atan2(-x_c, y_c)``), their
gradients, Hessians and drift terms qd^T (d^2/dq^2) qd are derived too. The expressions are
derived once per kinematic structure (parallel/no-spring share one, series has 7 coordinates)
with every physical parameter left symbolic, lambdified with common-subexpression elimination,
and cached.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from ..control.torso import TorsoTask
from ..errors import DescriptionError, ParameterError, UnknownVariantError
from ..template.slip import stance_accelerations


@dataclass(frozen=True)
class SymbolicParams:
    """Numeric parameters of the symbolic model (SI units; defaults: paper Table I, ATRIAS rotor).

    Segments: thigh mass m1 [kg], length l1 [m], inertia I1 about its CoM [kg m^2], CoM at c1 [m]
    from the hip; shank m2, l2, I2, CoM at c2 [m] from the knee (None: mid-length, the paper's
    uniform rods); hip point mass mh [kg].
    Stiffness in [N m/rad]: k_hip on q3 - q1, k_stance_knee on q2, k_swing_knee on q4 (parallel),
    or on the deflections q5 - (q3 - q1), q6 - q2, q7 - q4 (series).
    Free angles [rad]: the spring is relaxed at q3 - q1 = hip_free, q2 = stance_knee_free,
    q4 = swing_knee_free (parallel), or where the deflection equals them (series).
    The robot with a torso (q5 = theta_T, the torso pitch from the upward vertical) also has the
    torso's mass torso_mass [kg], its CoM torso_com [m] above the hip along the torso and its
    inertia torso_inertia [kg m^2] about that CoM; its hips are two joints, each thigh against the
    torso, with springs k_stance_hip on q5 - q1 and k_swing_hip on q3 - q5 (free at
    stance_hip_free, swing_hip_free); k_hip is unused there. The other robots ignore these fields.
    """

    m1: float = 8.0
    l1: float = 0.45
    I1: float = 0.135
    m2: float = 7.0
    l2: float = 0.5
    I2: float = 0.146
    mh: float = 50.0
    c1: float | None = None
    c2: float | None = None
    g: float = 9.81
    rotor_inertia: float = 1.5e-3
    gear_ratio: float = 50.0
    k_hip: float = 200.0
    k_stance_knee: float = 1000.0
    k_swing_knee: float = 500.0
    hip_free: float = 0.0
    stance_knee_free: float = -np.pi / 4
    swing_knee_free: float = -np.pi / 4
    torso_mass: float = 40.0
    torso_com: float = 0.25
    torso_inertia: float = 1.2
    k_stance_hip: float = 200.0
    k_swing_hip: float = 200.0
    stance_hip_free: float = 0.0
    swing_hip_free: float = 0.0

    def __post_init__(self):
        if self.c1 is None:
            object.__setattr__(self, "c1", self.l1 / 2)
        if self.c2 is None:
            object.__setattr__(self, "c2", self.l2 / 2)
        for name in ("m1", "l1", "m2", "l2", "mh", "gear_ratio"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} = {getattr(self, name)}: it must be > 0")
        for name in (
            "I1",
            "I2",
            "rotor_inertia",
            "k_hip",
            "k_stance_knee",
            "k_swing_knee",
            "torso_mass",
            "torso_inertia",
            "k_stance_hip",
            "k_swing_hip",
        ):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name} = {getattr(self, name)}: it must be >= 0")

    def without_springs(self) -> "SymbolicParams":
        zero = dict.fromkeys(("k_hip", "k_stance_knee", "k_swing_knee", "k_stance_hip", "k_swing_hip"), 0.0)
        return SymbolicParams(**{**asdict(self), **zero})

    @classmethod
    def from_biped(cls, biped) -> "SymbolicParams":
        """The parameters of a built :class:`~biped_slip.robot.model.Biped`, read from its description
        (bodies and joint positions at the zero posture, springs) and its rotor options; no
        Pinocchio quantity is used.

        Raises
        ------
        DescriptionError : the description does not have the structure the symbolic model
            derives (straight legs along y at the zero posture, identical legs, CoMs on the
            segments, a point mass at the hip and no other body).
        """
        return _params_from_description(
            biped.description, biped.rotor_inertia, biped.gear_ratio, dict(zip(biped.springs.names, biped.springs.k))
        )


_PARAM_NAMES = tuple(SymbolicParams.__dataclass_fields__)

#: Link names the symbolic model gives a place to (the hip mass is a point at H).
_SEGMENTS = {
    "stance_shank": ("B", "A", "shank"),
    "stance_thigh": ("H", "B", "thigh"),
    "swing_thigh": ("H", "C", "thigh"),
    "swing_shank": ("C", "D", "shank"),
}


def _params_from_description(desc, rotor_inertia: float, gear_ratio: float, stiffness: dict) -> SymbolicParams:
    """SymbolicParams from a :class:`~biped_slip.robot.description.Description` (see ``from_biped``)."""
    where = f"{desc.urdf_path.name}: the symbolic reference"
    o = desc.joint_origins
    points = {
        "A": np.zeros(3),
        "B": np.asarray(o["stance_knee"]),
        "H": np.asarray(o["hip"] if "hip" in o else o["stance_hip"]),  # a torso robot: two hip joints at H
        "C": np.asarray(o["swing_knee"]),
        "D": np.asarray(o["swing_ankle"]),
    }
    for name, p in points.items():
        if abs(p[0]) > 1e-9 or abs(p[2]) > 1e-9:
            raise DescriptionError(
                f"{where} needs the points A, B, H, C, D on the y axis at the zero posture; {name} is at {p.tolist()} m"
            )
    lengths = {"shank": [], "thigh": []}
    for proximal, distal, kind in _SEGMENTS.values():
        lengths[kind].append(float(np.linalg.norm(points[proximal] - points[distal])))
    seg = {}
    for body in desc.bodies:
        com = np.asarray(body.com)
        if body.link == "hip_mass":
            if np.linalg.norm(com - points["H"]) > 1e-9 or body.izz > 1e-12:
                raise DescriptionError(
                    f"{where} needs the hip mass as a point (izz = 0) at the hip H; it is "
                    f"at {com.tolist()} m with izz = {body.izz} kg m^2"
                )
            seg["mh"] = body.mass
            continue
        if body.link == "torso":
            offset = np.asarray(body.com) - points["H"]
            if abs(offset[0]) > 1e-9 or abs(offset[2]) > 1e-9:
                raise DescriptionError(
                    f"{where} needs the torso's CoM on the torso's axis above the hip; it is {offset.tolist()} m from H"
                )
            seg["torso"] = (body.mass, float(offset[1]), body.izz)
            continue
        if body.link not in _SEGMENTS:
            raise DescriptionError(
                f"{where} has no place for link {body.link!r} with mass {body.mass} kg "
                f"(bodies: {', '.join(_SEGMENTS)}, hip_mass, torso)"
            )
        near, _, kind = _SEGMENTS[body.link]
        if abs(com[0]) > 1e-9 or abs(com[2]) > 1e-9:
            raise DescriptionError(
                f"{where} needs each segment's CoM on the segment; {body.link} has it at {com.tolist()} m"
            )
        seg.setdefault(kind, []).append((body.mass, body.izz, float(np.linalg.norm(com - points[near]))))
    for kind, values in (("thigh", seg.get("thigh", [])), ("shank", seg.get("shank", []))):
        rows = [tuple(v) for v in values] + [(None, None, None)] * (2 - len(values))
        a, b = rows[0], rows[1]
        if (
            None in a
            or None in b
            or not np.allclose(a, b, rtol=1e-12, atol=1e-12)
            or not math.isclose(*lengths[kind], rel_tol=1e-12)
        ):
            raise DescriptionError(
                f"{where} needs two identical legs (they swap roles); the {kind}s differ: "
                f"(mass, izz, CoM offset) {a} and {b}, lengths {lengths[kind]} m"
            )
    if "mh" not in seg:
        raise DescriptionError(f"{where} needs a point mass at the hip (link 'hip_mass')")
    (m1, i1, c1), (m2, i2, c2) = seg["thigh"][0], seg["shank"][0]
    free = {}
    for spring in desc.springs:  # paper free angle = sense x URDF free angle (CONVENTIONS.md)
        free[spring.name] = desc.joint_sense(spring.joint) * spring.free_angle
    torso = {}
    if "torso" in seg:
        mt, ct, it = seg["torso"]
        torso = {
            "torso_mass": mt,
            "torso_com": ct,
            "torso_inertia": it,
            "k_stance_hip": stiffness.get("stance_hip_spring", 0.0),
            "k_swing_hip": stiffness.get("swing_hip_spring", 0.0),
            "stance_hip_free": free.get("stance_hip_spring", 0.0),
            "swing_hip_free": free.get("swing_hip_spring", 0.0),
        }
    return SymbolicParams(
        **torso,
        m1=m1,
        l1=lengths["thigh"][0],
        I1=i1,
        m2=m2,
        l2=lengths["shank"][0],
        I2=i2,
        mh=seg["mh"],
        c1=c1,
        c2=c2,
        rotor_inertia=rotor_inertia,
        gear_ratio=gear_ratio,
        k_hip=stiffness.get("hip_spring", 0.0),
        k_stance_knee=stiffness.get("stance_knee_spring", 0.0),
        k_swing_knee=stiffness.get("swing_knee_spring", 0.0),
        hip_free=free.get("hip_spring", 0.0),
        stance_knee_free=free.get("stance_knee_spring", 0.0),
        swing_knee_free=free.get("swing_knee_spring", 0.0),
    )


_OUTPUTS = (
    "D",
    "C",
    "B",
    "com",
    "rho",
    "gamma",
    "grad_rho",
    "grad_gamma",
    "hess_rho",
    "hess_gamma",
    "drift_rho",
    "drift_gamma",
    "energy",
)


def _d(theta):
    """The unit vector 'down, rotated by theta': (sin theta, -cos theta)."""
    return sp.Matrix([sp.sin(theta), -sp.cos(theta)])


#: The kinematic structures the symbolic model derives: the paper's robot (parallel and no springs),
#: the series-elastic one (7 coordinates) and the robot with a torso (5 coordinates, 4 motors).
STRUCTURES = ("legs", "series", "torso")


@lru_cache(maxsize=3)
def _derive(structure: str):
    series, torso = structure == "series", structure == "torso"
    n = {"legs": 4, "series": 7, "torso": 5}[structure]
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}"))
    qd = sp.Matrix(sp.symbols(f"qd1:{n + 1}"))
    u = sp.Matrix(sp.symbols("u1:5" if torso else "u1:4"))
    P = sp.symbols(" ".join(_PARAM_NAMES))
    p = dict(zip(_PARAM_NAMES, P))
    m1, l1, I1, m2, l2, I2, mh, g = (p[k] for k in ("m1", "l1", "I1", "m2", "l2", "I2", "mh", "g"))
    c1, c2 = p["c1"], p["c2"]
    Ir, Kg = p["rotor_inertia"], p["gear_ratio"]
    q1, q2, q3, q4 = q[0], q[1], q[2], q[3]

    # joint positions (CONVENTIONS.md): A at the origin
    A = sp.Matrix([0, 0])
    B = A - l2 * _d(q1 + q2)
    H = B - l1 * _d(q1)
    C = H + l1 * _d(q3)  # (the swing foot D = C + l2 d(q3 + q4) carries no mass)
    # segment CoMs: c1 from the hip along each thigh, c2 from the knee along each shank
    bodies = [  # (mass, inertia about own CoM, CoM position, absolute angle)
        (m2, I2, B + c2 * _d(q1 + q2), q1 + q2),
        (m1, I1, H + c1 * _d(q1), q1),
        (m1, I1, H + c1 * _d(q3), q3),
        (m2, I2, C + c2 * _d(q3 + q4), q3 + q4),
    ]
    if torso:  # the torso's CoM torso_com above H along the torso, pitched by q5 from the vertical
        q5 = q[4]
        bodies.append((p["torso_mass"], p["torso_inertia"], H - p["torso_com"] * _d(q5), q5))

    def rate(expr):
        return (sp.Matrix([expr]).jacobian(q) * qd)[0]

    def vel(point):
        return point.jacobian(q) * qd

    T = sp.Rational(1, 2) * mh * (vel(H).T * vel(H))[0]
    V = mh * g * H[1]
    for mass, inertia, pos, angle in bodies:
        v = vel(pos)
        T += sp.Rational(1, 2) * mass * (v.T * v)[0] + sp.Rational(1, 2) * inertia * rate(angle) ** 2
        V += mass * g * pos[1]
    if series:
        q5, q6, q7 = q[4], q[5], q[6]
        T += sp.Rational(1, 2) * Ir * Kg**2 * (qd[4] ** 2 + qd[5] ** 2 + qd[6] ** 2)
        V += sp.Rational(1, 2) * (
            p["k_hip"] * (q5 - (q3 - q1) - p["hip_free"]) ** 2
            + p["k_stance_knee"] * (q6 - q2 - p["stance_knee_free"]) ** 2
            + p["k_swing_knee"] * (q7 - q4 - p["swing_knee_free"]) ** 2
        )
        work = Kg * (u[0] * q5 + u[1] * q6 + u[2] * q7)  # virtual work of the motors
    elif torso:  # motors: stance hip on q5 - q1, swing hip on q3 - q5, the knees on q2 and q4
        q5 = q[4]
        T += sp.Rational(1, 2) * Ir * Kg**2 * ((qd[4] - qd[0]) ** 2 + (qd[2] - qd[4]) ** 2 + qd[1] ** 2 + qd[3] ** 2)
        V += sp.Rational(1, 2) * (
            p["k_stance_hip"] * (q5 - q1 - p["stance_hip_free"]) ** 2
            + p["k_swing_hip"] * (q3 - q5 - p["swing_hip_free"]) ** 2
            + p["k_stance_knee"] * (q2 - p["stance_knee_free"]) ** 2
            + p["k_swing_knee"] * (q4 - p["swing_knee_free"]) ** 2
        )
        work = Kg * (u[0] * (q5 - q1) + u[1] * (q3 - q5) + u[2] * q2 + u[3] * q4)
    else:
        T += sp.Rational(1, 2) * Ir * Kg**2 * ((qd[2] - qd[0]) ** 2 + qd[1] ** 2 + qd[3] ** 2)
        V += sp.Rational(1, 2) * (
            p["k_hip"] * (q3 - q1 - p["hip_free"]) ** 2
            + p["k_stance_knee"] * (q2 - p["stance_knee_free"]) ** 2
            + p["k_swing_knee"] * (q4 - p["swing_knee_free"]) ** 2
        )
        work = Kg * (u[0] * (q3 - q1) + u[1] * q2 + u[2] * q4)

    # Lagrange (eq. 1): d/dt dL/dqd - dL/dq = Q  ->  D qdd + C = B u
    Dm = sp.hessian(T, qd)
    momentum = Dm * qd
    Cv = momentum.jacobian(q) * qd - sp.Matrix([T]).jacobian(q).T + sp.Matrix([V]).jacobian(q).T
    Bm = sp.Matrix([work]).jacobian(q).T.jacobian(u)

    mass = mh + sum(b[0] for b in bodies)
    com = (mh * H + sum((b[0] * b[2] for b in bodies), sp.zeros(2, 1))) / mass
    rho = sp.sqrt(com[0] ** 2 + com[1] ** 2)
    gamma = sp.atan2(-com[0], com[1])  # from the vertical, counter-clockwise positive
    grad_rho = sp.Matrix([rho]).jacobian(q)
    grad_gamma = sp.Matrix([gamma]).jacobian(q)
    hess_rho = sp.hessian(rho, q)
    hess_gamma = sp.hessian(gamma, q)
    drift_rho = (qd.T * hess_rho * qd)[0]
    drift_gamma = (qd.T * hess_gamma * qd)[0]
    exprs = [Dm, Cv, Bm, com, rho, gamma, grad_rho, grad_gamma, hess_rho, hess_gamma, drift_rho, drift_gamma, T + V]
    fn = sp.lambdify((list(q), list(qd), list(P)), exprs, modules="numpy", cse=True)
    return n, fn


class SymbolicBiped:
    """Numeric evaluation of the symbolic model of one variant.

    >>> sym = SymbolicBiped("parallel")
    >>> out = sym.evaluate(q, qd)          # dict: D, C, B, com, rho, gamma, ...
    """

    @classmethod
    def from_biped(cls, biped) -> "SymbolicBiped":
        """The symbolic model of a built Biped, parameters from its description (any URDF)."""
        variant = "torso" if biped.has_torso else ("series" if biped.is_series else "parallel")
        return cls(variant, SymbolicParams.from_biped(biped))

    def __init__(self, variant: str = "parallel", params: SymbolicParams | None = None):
        structures = {
            "parallel": "legs",
            "nospring": "legs",
            "series": "series",
            "torso": "torso",
            "torso_nospring": "torso",
        }
        if variant not in structures:
            raise UnknownVariantError(f"unknown variant {variant!r}: valid variants are {', '.join(structures)}")
        params = params or SymbolicParams()
        if variant.endswith("nospring"):
            params = params.without_springs()
        self.variant = variant
        self.params = params
        self.n, self._fn = _derive(structures[variant])
        self._p = [float(getattr(params, k)) for k in _PARAM_NAMES]

    def evaluate(self, q, qd) -> dict:
        """All symbolic quantities at (q, qd), paper coordinates; arrays of floats."""
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        if q.shape != (self.n,) or qd.shape != (self.n,):
            raise ParameterError(f"q and qd need {self.n} entries for the {self.variant} variant")
        values = self._fn(q, qd, self._p)
        out = {}
        for name, val in zip(_OUTPUTS, values):
            arr = np.array(val, dtype=float)
            if name in ("grad_rho", "grad_gamma", "com"):
                arr = arr.reshape(-1)
            out[name] = arr if arr.ndim else float(arr)
        out["C"] = out["C"].reshape(-1)
        return out

    def sync_law(self, q, qd, slip, torso_task=None):
        """The paper's law from the symbolic terms alone (paper coordinates): (u, qdd).

        An independent implementation of eq. 15-21 (``numpy.linalg.pinv`` of B', D_s solved
        directly), to check :class:`biped_slip.control.SynchronizationLaw` against. With a torso
        (q5 = theta_T) the torso's PD (``torso_task``, a
        :class:`~biped_slip.control.torso.TorsoTask`; default upright, 40 rad/s, critical) is a
        third row of one stacked least-norm solve, u = pinv([B'; b_T]) [C' - D^-1 C; theta_T_ddot* -
        f_T]: where both tasks can be met this is the task-priority law's u, found another way.
        """
        o = self.evaluate(q, qd)
        J = np.vstack([o["grad_rho"], o["grad_gamma"]])
        DinvB = np.linalg.solve(o["D"], o["B"])
        DinvC = np.linalg.solve(o["D"], o["C"])
        Bp = J @ DinvB
        f = np.array([o["drift_rho"], o["drift_gamma"]]) - J @ DinvC
        rho_dot, gamma_dot = J @ np.asarray(qd, float)
        desired = np.array(stance_accelerations(slip, o["rho"], o["gamma"], rho_dot, gamma_dot))
        if self.n == 5:  # the torso robot: q5 is the torso pitch
            task = torso_task or TorsoTask()
            w, z = task.frequency, task.damping
            torso_desired = -(w**2) * (q[4] - task.pitch) - 2 * z * w * qd[4]
            Bp = np.vstack([Bp, DinvB[4]])
            f = np.append(f, -DinvC[4])
            desired = np.append(desired, torso_desired)
        u = np.linalg.pinv(Bp) @ (desired - f)
        return u, DinvB @ u - DinvC

    def synchronized_rhs(self, slip):
        """f(t, x) of the synchronized stance, x = [q (n), qd (n), l, alpha, l_dot, alpha_dot]."""
        n = self.n

        def rhs(t, x):
            q, qd, s = x[:n], x[n : 2 * n], x[2 * n :]
            _, qdd = self.sync_law(q, qd, slip)
            return np.concatenate([qd, qdd, [s[2], s[3]], stance_accelerations(slip, *s)])

        return rhs
