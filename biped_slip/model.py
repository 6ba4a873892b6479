"""Pinocchio models of the kneed biped, built from one URDF/SRDF description.

Two models come from each description:

* the **stance model**, rooted at the stance foot A by a revolute joint about z (fixed base);
* the **flight model**, floating in the plane at A: a composite root joint (x, y, then a
  rotation about z) replaces the ankle, so its q = (x_A, y_A, stance-shank angle, the other
  joints) and v = dq/dt (no unit-complex rotation to integrate, unlike Pinocchio's Planar joint).

Pinocchio's joint angles differ from the paper's coordinates (``CONVENTIONS.md``); this module
keeps the one linear map between them, ``q_pin = T @ q_paper`` (and the same for rates), and
everything public speaks paper coordinates: q1..q4 for the link angles and q5..q7 for the motor
output angles of the series variant.

Rotor inertia is Pinocchio's ``armature`` = Ir Kg^2 on each actuated coordinate, loaded from the
SRDF with :func:`pinocchio.loadRotorParameters` and overridable. Gravity is (0, -9.81, 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin

from .assets import VARIANTS, variant_files
from .defaults import GRAVITY
from .description import Description, load_description
from .errors import DescriptionError, ParameterError


def symmetric_from_upper(M: np.ndarray) -> np.ndarray:
    """The full symmetric matrix from its upper triangle (Pinocchio < 3 filled only that one of
    ``crba`` and ``computeMinverse``; from 3 on both come full and this changes nothing)."""
    return np.triu(M) + np.triu(M, 1).T


def ground_force(total_mass: float, com_acceleration) -> np.ndarray:
    """Ground reaction force [N] on a robot in single support: m (a_c + g), g = (0, 9.81)."""
    return total_mass * (np.asarray(com_acceleration, float) + np.array([0.0, GRAVITY]))


#: Each URDF joint's angle as a combination of the paper coordinates (0-based indices):
#: stance_ankle = q1 + q2, stance_knee = -q2, hip = q3 - q1, swing_knee = q4,
#: hip_motor = q5, stance_knee_motor = -q6, swing_knee_motor = q7.
PAPER_COORDINATES: dict[str, dict[int, int]] = {
    "stance_ankle": {0: 1, 1: 1},
    "stance_knee": {1: -1},
    "hip": {2: 1, 0: -1},
    "swing_knee": {3: 1},
    "hip_motor": {4: 1},
    "stance_knee_motor": {5: -1},
    "swing_knee_motor": {6: 1},
}
#: Names of the paper coordinates.
PAPER_COORDINATE_NAMES = ("q1", "q2", "q3", "q4", "q5", "q6", "q7")
#: The three motors, in the order of u = (u1, u2, u3).
MOTOR_NAMES = ("hip", "stance knee", "swing knee")
#: Which relative paper coordinate each motor acts on (the sense of u_i).
MOTOR_COORDINATES = ("q3 - q1", "q2", "q4")
_ROOT = "stance_ankle"
#: The paper's points (Table I) and the frames that mark them.
POINT_FRAMES = {"A": "stance_foot", "B": "stance_knee", "H": "hip", "C": "swing_knee", "D": "swing_foot"}


@dataclass(frozen=True)
class ModelOptions:
    """Parameters that rebuild a variant's models without editing its files.

    Attributes
    ----------
    rotor_inertia : float | None
        Rotor inertia Ir in [kg m^2] of every motor; None keeps the SRDF value (1.5e-3).
        0 removes the rotors ("without rotor inertia").
    gear_ratio : float | None
        Gear ratio Kg (dimensionless, > 0); None keeps the description's value (50).
    stiffness : tuple of (spring name, [N m/rad]) pairs
        Stiffness overrides for the stance phase, by spring name (hip_spring,
        stance_knee_spring, swing_knee_spring).
    """

    rotor_inertia: float | None = None
    gear_ratio: float | None = None
    stiffness: tuple = ()

    def __post_init__(self):
        if self.rotor_inertia is not None and not (math.isfinite(self.rotor_inertia) and self.rotor_inertia >= 0):
            raise ParameterError(f"rotor_inertia = {self.rotor_inertia} kg m^2: it must be finite and >= 0")
        if self.gear_ratio is not None and not (math.isfinite(self.gear_ratio) and self.gear_ratio > 0):
            raise ParameterError(f"gear_ratio = {self.gear_ratio}: it must be finite and > 0")
        if isinstance(self.stiffness, Mapping):
            object.__setattr__(self, "stiffness", tuple(sorted(self.stiffness.items())))
        for name, value in self.stiffness:
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"stiffness of {name} = {value} N m/rad: it must be finite and >= 0")


class _SpringSet:
    """The springs of one Pinocchio model, as index arrays (vectorized torque and energy)."""

    def __init__(self, model: pin.Model, springs, stiffness: Mapping[str, float]):
        def idx(joint):
            jid = model.getJointId(joint)
            return model.joints[jid].idx_q, model.joints[jid].idx_v

        self.link_q, self.link_v, self.motor_q, self.motor_v = [], [], [], []
        self.k, self.free, self.names = [], [], []
        for s in springs:
            lq, lv = idx(s.joint)
            mq, mv = idx(s.motor_joint) if s.motor_joint else (-1, -1)
            self.link_q.append(lq)
            self.link_v.append(lv)
            self.motor_q.append(mq)
            self.motor_v.append(mv)
            self.k.append(stiffness.get(s.name, s.stiffness))
            self.free.append(s.free_angle)
            self.names.append(s.name)
        kinds = {mq >= 0 for mq in self.motor_q}
        if len(kinds) > 1:  # load_description rejects such files; a hand-built set as well
            raise DescriptionError(f"springs {', '.join(self.names)} mix series and parallel springs")
        self.series = kinds == {True}
        self.link_q, self.link_v = np.array(self.link_q, int), np.array(self.link_v, int)
        self.motor_q, self.motor_v = np.array(self.motor_q, int), np.array(self.motor_v, int)
        self.k, self.free = np.array(self.k, float), np.array(self.free, float)
        self.nv = model.nv
        # the springs are linear: tau = A q + b (one small matrix product in the hot loop)
        self._A = np.zeros((model.nv, model.nq))
        self._b = np.zeros(model.nv)
        for k, free, lq, lv, mq, mv in zip(self.k, self.free, self.link_q, self.link_v, self.motor_q, self.motor_v):
            if self.series:  # deflection = q_m - q_l - free; +K d on the link, -K d on the motor
                for row, sign in ((lv, 1.0), (mv, -1.0)):
                    self._A[row, mq] += sign * k
                    self._A[row, lq] -= sign * k
                    self._b[row] -= sign * k * free
            else:  # -K (q_l - free) on the link
                self._A[lv, lq] -= k
                self._b[lv] += k * free

    def deflection(self, q: np.ndarray) -> np.ndarray:
        """Spring deflections [rad]: link angle - free angle (parallel), motor - link - free (series)."""
        if self.series:
            return q[self.motor_q] - q[self.link_q] - self.free
        return q[self.link_q] - self.free

    def torque(self, q: np.ndarray) -> np.ndarray:
        """Generalized spring forces [N m] on the model's velocity coordinates."""
        return self._A @ q + self._b

    def torque_from_deflection(self, q: np.ndarray) -> np.ndarray:
        """The same torques, assembled spring by spring (a check on :meth:`torque`)."""
        tau = np.zeros(self.nv)
        f = self.k * self.deflection(q)
        if self.series:
            np.add.at(tau, self.link_v, f)
            np.add.at(tau, self.motor_v, -f)
        else:
            np.add.at(tau, self.link_v, -f)
        return tau

    def energy(self, q: np.ndarray) -> float:
        """Elastic potential energy [J]."""
        d = self.deflection(q)
        return 0.5 * float(self.k @ (d * d))


def _apply_rotors(model: pin.Model, description: Description, options: ModelOptions) -> None:
    pin.loadRotorParameters(model, str(description.srdf_path), False)
    for rotor in description.rotors:
        jid = model.getJointId(rotor.joint)
        iv = model.joints[jid].idx_v
        ir = rotor.inertia if options.rotor_inertia is None else options.rotor_inertia
        kg = rotor.gear_ratio if options.gear_ratio is None else options.gear_ratio
        model.rotorInertia[iv] = ir
        model.rotorGearRatio[iv] = kg
    # Pinocchio's reflected rotor inertia, Ir Kg^2, on each actuated coordinate
    model.armature = model.rotorInertia * model.rotorGearRatio**2


@dataclass(eq=False)
class Biped:
    """A kneed-biped variant: its description, Pinocchio models and coordinate maps.

    Build it with :func:`build_biped`. All angles in [rad], lengths [m], masses [kg].

    Attributes
    ----------
    variant : str
    description : Description
    options : ModelOptions
    model, data : the stance model (nq = nv = n), rooted at the stance foot A.
    flight_model, flight_data : the flight model, floating at A; q = (x_A, y_A, shank angle, ...),
        v = dq/dt.
    n : number of paper coordinates (4, or 7 for the series variant).
    T : (n, n) array, ``q_pin = T @ q_paper`` for the stance model (also for rates).
    B : (n, 3) array, generalized motor forces on Pinocchio's coordinates per unit motor
        (rotor-side) torque u, including the gear ratio.
    B_paper : (n, 3) array, the paper's B_s (eq. 3 or 7), ``B_paper = T.T @ B``.
    gear_ratio : Kg.  rotor_inertia : Ir [kg m^2].  total_mass : [kg].
    """

    variant: str
    description: Description
    options: ModelOptions
    model: pin.Model
    data: pin.Data
    flight_model: pin.Model
    flight_data: pin.Data
    n: int
    T: np.ndarray
    T_inv: np.ndarray
    B: np.ndarray
    B_paper: np.ndarray
    gear_ratio: float
    rotor_inertia: float
    total_mass: float
    springs: _SpringSet = field(repr=False)
    flight_springs: _SpringSet = field(repr=False)
    motor_joints: tuple = field(repr=False)
    _flight_joint_q: np.ndarray = field(repr=False)
    _flight_joint_v: np.ndarray = field(repr=False)
    _stance_joint_of_flight: np.ndarray = field(repr=False)
    _root_index: int = field(repr=False)

    # ------------------------------------------------------------------ coordinate maps
    @property
    def is_series(self) -> bool:
        return self.n == 7

    def frame_id(self, name: str, flight: bool = False) -> int:
        model = self.flight_model if flight else self.model
        fid = model.getFrameId(name)
        if fid >= model.nframes:
            names = ", ".join(f.name for f in model.frames)
            raise ParameterError(f"no frame {name!r} in the {self.variant} model; frames: {names}")
        return fid

    def to_pinocchio(self, q_paper, qd_paper=None):
        """Paper coordinates (and rates) -> the stance model's q (and v)."""
        q = self.T @ self._check(q_paper, "q")
        if qd_paper is None:
            return q
        return q, self.T @ self._check(qd_paper, "qd")

    def to_paper(self, q, v=None):
        """The stance model's q (and v) -> paper coordinates (and rates)."""
        qp = self.T_inv @ np.asarray(q, float)
        if v is None:
            return qp
        return qp, self.T_inv @ np.asarray(v, float)

    def _check(self, x, what):
        x = np.asarray(x, float)
        if x.shape[-1] != self.n:
            raise ParameterError(
                f"{what} has {x.shape[-1]} entries; the {self.variant} variant has {self.n} paper coordinates"
            )
        return x

    def stance_to_flight(self, q, v, foot_xy=(0.0, 0.0), foot_xy_dot=(0.0, 0.0)):
        """The stance model's (q, v) with foot A at ``foot_xy`` [m] moving at ``foot_xy_dot``
        [m/s] -> the flight model's (q, v)."""
        qf = np.empty(self.flight_model.nq)
        vf = np.empty(self.flight_model.nv)
        qf[:2], vf[:2] = foot_xy, foot_xy_dot
        qf[2], vf[2] = q[self._root_index], v[self._root_index]
        qf[self._flight_joint_q] = q[self._stance_joint_of_flight]
        vf[self._flight_joint_v] = v[self._stance_joint_of_flight]
        return qf, vf

    def flight_to_stance(self, qf, vf):
        """The flight model's (q, v) -> (foot_xy, foot_xy_dot, q, v of the stance model)."""
        q = np.empty(self.n)
        v = np.empty(self.n)
        q[self._root_index], v[self._root_index] = qf[2], vf[2]
        q[self._stance_joint_of_flight] = qf[self._flight_joint_q]
        v[self._stance_joint_of_flight] = vf[self._flight_joint_v]
        return np.array(qf[:2], float), np.array(vf[:2], float), q, v

    def flight_to_pinocchio(self, foot_xy, foot_xy_dot, q_paper, qd_paper):
        """Flight state in paper terms -> the flight model's (q, v).

        The flight state is the position [m] and velocity [m/s] of foot A in the world and the
        paper coordinates and rates.
        """
        return self.stance_to_flight(*self.to_pinocchio(q_paper, qd_paper), foot_xy, foot_xy_dot)

    def flight_to_paper(self, q, v):
        """The flight model's (q, v) -> (foot_xy, foot_xy_dot, q_paper, qd_paper)."""
        foot, foot_dot, qs, vs = self.flight_to_stance(q, v)
        return (foot, foot_dot, *self.to_paper(qs, vs))

    # ------------------------------------------------------------------ forces and energy
    def generalized_forces(self, q, u) -> np.ndarray:
        """Spring torques plus B u on the stance model's coordinates [N m] (eq. 3, 7)."""
        return self.springs.torque(q) + self.B @ np.asarray(u, float)

    def energy(self, q, v) -> float:
        """Total energy of the stance model [J]: kinetic (with rotors) + gravity + springs."""
        M = symmetric_from_upper(pin.crba(self.model, self.data, q))
        pin.computePotentialEnergy(self.model, self.data, q)
        return 0.5 * float(v @ M @ v) + float(self.data.potential_energy) + self.springs.energy(q)

    def flight_energy(self, q, v) -> float:
        """Total energy of the flight model [J]."""
        M = symmetric_from_upper(pin.crba(self.flight_model, self.flight_data, q))
        pin.computePotentialEnergy(self.flight_model, self.flight_data, q)
        return 0.5 * float(v @ M @ v) + float(self.flight_data.potential_energy) + self.flight_springs.energy(q)

    def paper_dynamics(self, q_paper, qd_paper):
        """D_s, C_s, B_s of eq. 2/6 in paper coordinates, from Pinocchio.

        C_s holds Coriolis, centrifugal, gravity and spring terms: D_s qdd + C_s = B_s u.
        """
        q, v = self.to_pinocchio(q_paper, qd_paper)
        M = symmetric_from_upper(pin.crba(self.model, self.data, q))
        nle = pin.nonLinearEffects(self.model, self.data, q, v)
        D = self.T.T @ M @ self.T
        C = self.T.T @ (nle - self.springs.torque(q))
        return D, C, self.B_paper

    def joint_positions(self, q_paper, foot_xy=(0.0, 0.0)) -> dict:
        """Positions [m] of the points A (stance foot), B, H, C, D (swing foot) at ``q_paper``,
        with the stance foot at ``foot_xy``, from the URDF's kinematics."""
        q = self.to_pinocchio(q_paper)
        pin.framesForwardKinematics(self.model, self.data, q)
        out = {}
        for point, frame in POINT_FRAMES.items():
            out[point] = self.data.oMf[self.model.getFrameId(frame)].translation[:2] + np.asarray(foot_xy, float)
        return out

    def summary(self) -> dict:
        """A JSON-ready description of the variant (paper coordinates)."""
        arm = {}
        for j in self.description.joints:
            jid = self.model.getJointId(j)
            arm[j] = float(self.model.armature[self.model.joints[jid].idx_v])
        springs = []
        for s, k in zip(self.description.springs, self.springs.k):
            link = _paper_name(s.joint)
            coord = (
                f"{_paper_name(s.motor_joint)} - ({link})"
                if s.motor_joint and " " in link
                else (f"{_paper_name(s.motor_joint)} - {link}" if s.motor_joint else link)
            )
            sign = joint_sense(s.joint)
            springs.append(
                {
                    "name": s.name,
                    "joint": s.joint,
                    "motor_joint": s.motor_joint,
                    "coordinate": coord,
                    "stiffness": float(k),
                    "stiffness_stance": s.stiffness_stance,
                    "stiffness_swing": s.stiffness_swing,
                    "free_angle": float(sign * s.free_angle) if not s.motor_joint else float(s.free_angle),
                    "free_angle_urdf": s.free_angle,
                }
            )
        return {
            "variant": self.variant,
            "n_stance_coordinates": self.n,
            "coordinates": list(PAPER_COORDINATE_NAMES[: self.n]),
            "total_mass": self.total_mass,
            "gear_ratio": self.gear_ratio,
            "rotor_inertia": self.rotor_inertia,
            "armature": arm,
            "motors": [{"name": n, "acts_on": c} for n, c in zip(MOTOR_NAMES, MOTOR_COORDINATES)],
            "springs": springs,
            "postures": sorted(self.description.postures),
            "urdf": str(self.description.urdf_path),
            "srdf": str(self.description.srdf_path),
        }


def joint_sense(joint: str) -> int:
    """+1 or -1: the sense of a URDF joint's angle against the relative paper coordinate it
    measures (stance_knee = -q2, stance_knee_motor = -q6; the hip's q3 - q1 is +1)."""
    terms = PAPER_COORDINATES[joint]
    return next(iter(terms.values())) if len(terms) == 1 else 1


def _paper_name(joint: str) -> str:
    """The paper coordinate a joint measures, sense-free for a single coordinate ('q2', 'q3 - q1')."""
    terms = PAPER_COORDINATES[joint]
    if len(terms) == 1:
        return PAPER_COORDINATE_NAMES[next(iter(terms))]
    out = ""
    for i, c in sorted(terms.items(), key=lambda kv: -kv[1]):
        name = PAPER_COORDINATE_NAMES[i]
        out += (name if not out else f" + {name}") if c > 0 else (f"-{name}" if not out else f" - {name}")
    return out


def floating_root_joint() -> pin.JointModelComposite:
    """The flight model's root: translations along x and y, then a rotation about z (so that
    v = dq/dt, unlike Pinocchio's Planar joint with its unit complex number)."""
    root = pin.JointModelComposite(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def actuation_matrix(model: pin.Model, motor_joints, gear_ratio: float) -> np.ndarray:
    """(nv, 3): generalized forces on ``model``'s coordinates per unit motor torque u1..u3 [N m],
    gear ratio and joint sense included (the hip, stance knee and swing knee motors, in order)."""
    B = np.zeros((model.nv, len(motor_joints)))
    for i, j in enumerate(motor_joints):
        B[model.joints[model.getJointId(j)].idx_v, i] = gear_ratio * joint_sense(j)
    return B


def build_biped(
    variant: str = "parallel",
    rotor_inertia: float | None = None,
    gear_ratio: float | None = None,
    stiffness: Mapping[str, float] | None = None,
    urdf_path=None,
    srdf_path=None,
) -> Biped:
    """Build the stance and flight models of a variant.

    Parameters
    ----------
    variant : "parallel", "nospring" or "series" (ignored when ``urdf_path`` is given).
    rotor_inertia : rotor inertia Ir in [kg m^2] (None: the SRDF's 1.5e-3; 0: no rotors).
    gear_ratio : Kg (None: the description's 50).
    stiffness : {spring name: [N m/rad]} overrides for the stance phase.
    urdf_path, srdf_path : a user's kneed-biped description instead of an installed variant (the
        same joint and frame names; see ``urdf/``); the SRDF defaults to the URDF's path with the
        suffix ``.srdf``. The Biped's ``variant`` is then the URDF's robot name.

    Raises
    ------
    UnknownVariantError, DescriptionError, ParameterError
    """
    if urdf_path is None:
        files = variant_files(variant)
        urdf_path, srdf_path = files.urdf_path, srdf_path or files.srdf_path
    elif srdf_path is None:
        srdf_path = Path(urdf_path).with_suffix(".srdf")
        if Path(urdf_path).is_file() and not srdf_path.is_file():
            raise DescriptionError(
                f"no SRDF beside {urdf_path}: expected {srdf_path} (rotor parameters and postures); give one"
            )
    options = ModelOptions(rotor_inertia, gear_ratio, tuple(sorted((stiffness or {}).items())))
    description = load_description(urdf_path, srdf_path)
    if urdf_path is not None and description.urdf_path not in {f.urdf_path for f in VARIANTS.values()}:
        variant = description.name
    known = {s.name for s in description.springs}
    unknown = [name for name, _ in options.stiffness if name not in known]
    if unknown:
        raise ParameterError(f"unknown spring(s) {', '.join(unknown)}; springs are {', '.join(sorted(known))}")
    urdf = str(description.urdf_path)

    model = pin.buildModelFromUrdf(urdf)
    model.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    _apply_rotors(model, description, options)
    full = pin.buildModelFromUrdf(urdf, floating_root_joint())
    flight = pin.buildReducedModel(full, [full.getJointId(_ROOT)], pin.neutral(full))
    flight.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    _apply_rotors(flight, description, options)

    n = model.nv
    expected = 7 if description.is_series else 4
    if n != expected or model.nq != n:
        raise ParameterError(f"{urdf}: the stance model has nq={model.nq}, nv={n}; expected {expected}")
    T = np.zeros((n, n))
    for jid in range(1, model.njoints):
        name = model.names[jid]
        for i, c in PAPER_COORDINATES[name].items():
            T[model.joints[jid].idx_v, i] = c
    T_inv = np.linalg.inv(T)

    motor_joints = [t.joint for t in description.transmissions]
    order = ("hip", "stance_knee", "swing_knee")
    motor_joints = sorted(motor_joints, key=lambda j: order.index(j.replace("_motor", "")))
    kg = description.gear_ratio if gear_ratio is None else gear_ratio

    B = actuation_matrix(model, motor_joints, kg)
    ir = float(max(model.rotorInertia)) if rotor_inertia is None else float(rotor_inertia)
    if description.is_series and not np.all(
        model.armature[[model.joints[model.getJointId(j)].idx_v for j in motor_joints]] > 0
    ):
        raise ParameterError(
            "the series variant needs rotor_inertia > 0 kg m^2: its motor output shafts are "
            "massless, so without rotor inertia the mass matrix is singular"
        )
    stiff = dict(options.stiffness)
    root = model.joints[model.getJointId(_ROOT)].idx_v
    fj = [jid for jid in range(2, flight.njoints)]
    flight_q = np.array([flight.joints[j].idx_q for j in fj], int)
    flight_v = np.array([flight.joints[j].idx_v for j in fj], int)
    stance_of_flight = np.array([model.joints[model.getJointId(flight.names[j])].idx_v for j in fj], int)
    total_mass = float(sum(i.mass for i in model.inertias))
    return Biped(
        variant=variant,
        description=description,
        options=options,
        model=model,
        data=model.createData(),
        flight_model=flight,
        flight_data=flight.createData(),
        n=n,
        T=T,
        T_inv=T_inv,
        B=B,
        B_paper=T.T @ B,
        gear_ratio=float(kg),
        rotor_inertia=ir,
        total_mass=total_mass,
        springs=_SpringSet(model, description.springs, stiff),
        flight_springs=_SpringSet(flight, description.springs, stiff),
        motor_joints=tuple(motor_joints),
        _flight_joint_q=flight_q,
        _flight_joint_v=flight_v,
        _stance_joint_of_flight=stance_of_flight,
        _root_index=root,
    )
