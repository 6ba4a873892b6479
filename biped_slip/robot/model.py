"""Pinocchio models of a planar biped, built from one URDF/SRDF description.

Two models come from each description:

* the **stance model**, rooted at the stance foot A by a revolute joint about z (fixed base);
* the **flight model**, floating in the plane at A: a composite root joint (x, y, then a
  rotation about z) replaces the root joint, so its q = (x_A, y_A, the root joint's angle, the
  other joints) and v = dq/dt (no unit-complex rotation to integrate, unlike Pinocchio's Planar
  joint).

Pinocchio's joint angles differ from the paper's coordinates (``CONVENTIONS.md``); the description
says how (:attr:`~biped_slip.robot.description.Description.coordinate_map`) and this module keeps the one
linear map between them, ``q_pin = T @ q_paper`` (and the same for rates). Everything public speaks
paper coordinates: q1..q4 for the kneed biped's links and q5..q7 for the series variant's motor
output angles. The motors, their order, gear ratios and rotors come from the description too
(:class:`Motor`), so a robot with another number of motors needs no edit here.

Rotor inertia is Pinocchio's ``armature`` = Ir Kg^2 on each actuated coordinate, loaded from the
SRDF with :func:`pinocchio.loadRotorParameters` and overridable. Gravity is (0, -9.81, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin

from .. import defaults
from ..defaults import GRAVITY
from ..errors import DescriptionError, ParameterError
from .actuators import Motor, actuation_matrix, set_pinocchio_limits
from .assets import VARIANTS, variant_files
from .description import Description, coordinate_expression, load_description
from .dynamics import pitch_row
from .springs import SpringSet
from .summary import robot_summary
from .variations import ModelOptions

#: The paper's points (Table I) and the frames that mark them.
POINT_FRAMES = {"A": "stance_foot", "B": "stance_knee", "H": "hip_mass", "C": "swing_knee", "D": "swing_foot"}


def _apply_rotors(model: pin.Model, description: Description, options: ModelOptions) -> None:
    pin.loadRotorParameters(model, str(description.srdf_path), False)
    for rotor in description.rotors:
        jid = model.getJointId(rotor.joint)
        iv = model.joints[jid].idx_v
        model.rotorInertia[iv] = rotor.inertia if options.rotor_inertia is None else options.rotor_inertia
        model.rotorGearRatio[iv] = rotor.gear_ratio if options.gear_ratio is None else options.gear_ratio
    # Pinocchio's reflected rotor inertia, Ir Kg^2, on each actuated coordinate
    model.armature = model.rotorInertia * model.rotorGearRatio**2


@dataclass(eq=False)
class Biped:
    """A planar biped: its description, Pinocchio models, motors, springs and coordinate maps.

    Build it with :func:`build_biped`. All angles in [rad], lengths [m], masses [kg].

    Attributes
    ----------
    variant : str
    description : Description
    options : ModelOptions
    model, data : the stance model (nq = nv = n), rooted at the stance foot A.
    flight_model, flight_data : the flight model, floating at A; q = (x_A, y_A, root angle, ...),
        v = dq/dt.
    n : number of paper coordinates (4, 7 for the series variant).
    coordinate_names : the paper coordinates' names ("q1", ...).
    T : (n, n) array, ``q_pin = T @ q_paper`` for the stance model (also for rates).
    motors : the motors in the order of u (:class:`Motor`).
    B : (n, nu) generalized motor forces on the stance model's coordinates per unit motor
        (rotor-side) torque u, gear ratio included.  flight_B : the same on the flight model.
    B_paper : (n, nu) the paper's B_s (eq. 3 or 7), ``B_paper = T.T @ B``.
    springs, flight_springs : :class:`~biped_slip.robot.springs.SpringSet` of each model.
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
    coordinate_names: tuple
    T: np.ndarray
    T_inv: np.ndarray
    motors: tuple
    B: np.ndarray
    flight_B: np.ndarray
    B_paper: np.ndarray
    gear_ratio: float
    rotor_inertia: float
    total_mass: float
    springs: SpringSet = field(repr=False)
    flight_springs: SpringSet = field(repr=False)
    _flight_joint_q: np.ndarray = field(repr=False)
    _flight_joint_v: np.ndarray = field(repr=False)
    _stance_joint_of_flight: np.ndarray = field(repr=False)
    _root_index: int = field(repr=False)

    # ------------------------------------------------------------------ what the robot is
    @property
    def is_series(self) -> bool:
        return self.springs.series

    @property
    def n_motors(self) -> int:
        return len(self.motors)

    @property
    def motor_limits(self) -> tuple:
        """Each motor's :class:`~biped_slip.robot.records.ActuatorLimits` (rotor side), in the motors' order."""
        return tuple(m.limits for m in self.motors)

    @property
    def limited(self) -> bool:
        """Whether any motor has a finite limit."""
        return any(lim.limited for lim in self.motor_limits)

    @property
    def motor_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.motors)

    @property
    def motor_joints(self) -> tuple[str, ...]:
        return tuple(m.joint for m in self.motors)

    @property
    def spring_names(self) -> tuple[str, ...]:
        return tuple(self.springs.names)

    @property
    def link_coordinates(self) -> np.ndarray:
        """Indices of the paper coordinates of the links (all but the series motor outputs)."""
        motors = self.description.motor_joints
        cmap = self.description.coordinate_map
        out = {i for joint, terms in cmap.items() if joint not in motors for i in terms}
        return np.array(sorted(out), int)

    @cached_property
    def torso_row(self) -> np.ndarray | None:
        """(n,) r with the torso pitch theta_T = r . q on the stance model's coordinates (the link
        ``torso``'s absolute angle), or None for a robot without a torso (derived from the stance
        model's joint chain once: the law, the touchdown rates and every step's record ask for it)."""
        return pitch_row(self.model)

    @property
    def has_torso(self) -> bool:
        return self.torso_row is not None

    def torso_pitch(self, q_paper) -> float:
        """The torso pitch theta_T [rad] at ``q_paper`` (paper coordinates)."""
        if self.torso_row is None:
            raise ParameterError(f"the {self.variant} robot has no torso")
        return float(self.torso_row @ self.to_pinocchio(q_paper))

    @property
    def swap(self) -> np.ndarray:
        """The leg swap at touchdown on the paper coordinates: new = old[swap]."""
        return np.array(self.description.leg_swap, int)

    @cached_property
    def swap_matrix(self) -> np.ndarray:
        """(n, n) the leg swap on the paper coordinates as a signed permutation: new = S @ old
        (:attr:`~biped_slip.robot.description.Description.leg_swap_matrix`)."""
        return self.description.leg_swap_matrix

    def relabel(self, x) -> np.ndarray:
        """Paper coordinates (or rates) of the other leg's stance: (q1, q2, q3, q4) -> (q3, q4, q1, q2),
        a series robot's motor outputs with them (the hip motor's sense flips)."""
        x = np.asarray(x, float)
        if x.shape[-1] != self.n:
            raise ParameterError(f"relabel: {x.shape[-1]} entries; the {self.variant} robot has {self.n} coordinates")
        if not self.is_series:
            return x[..., self.swap]
        return x @ self.swap_matrix.T

    def joint_sense(self, joint: str) -> int:
        """+1 or -1: a URDF joint angle's sense against the relative paper coordinate it measures
        (stance_knee = -q2: -1; the hip's q3 - q1: +1)."""
        return self.description.joint_sense(joint)

    def frame_id(self, name: str, flight: bool = False) -> int:
        model = self.flight_model if flight else self.model
        fid = model.getFrameId(name)
        if fid >= model.nframes:
            names = ", ".join(f.name for f in model.frames)
            raise ParameterError(f"no frame {name!r} in the {self.variant} model; frames: {names}")
        return fid

    @property
    def orientation_motor(self) -> str:
        """The motor whose flight bump closes the orientation by default ("auto"): the hip between
        the thighs ("hip"), or on a robot with a torso the landing thigh's against it ("swing_hip")."""
        for name in ("hip", "swing_hip"):
            if name in self.motor_names:
                return name
        return self.motor_names[0]

    def motor_index(self, name: str) -> int:
        """The position of motor ``name`` in u ("auto": :attr:`orientation_motor`)."""
        if name == "auto":
            name = self.orientation_motor
        try:
            return self.motor_names.index(name)
        except ValueError:
            raise ParameterError(
                f"no motor {name!r}; the {self.variant} robot's motors: {', '.join(self.motor_names)}"
            ) from None

    # ------------------------------------------------------------------ coordinate maps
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

    @property
    def shape_joints(self) -> np.ndarray:
        """Indices of the flight model's velocity coordinates that carry a motor (the shape), in
        the flight model's joint order (the kneed biped's: stance knee, hip, swing knee)."""
        return np.flatnonzero(np.any(self.flight_B != 0, axis=1))

    def shape_index(self, motor: str) -> int:
        """The position of motor ``motor``'s joint in the shape (:attr:`shape_joints`)."""
        row = int(np.flatnonzero(self.flight_B[:, self.motor_index(motor)])[0])
        return int(np.flatnonzero(self.shape_joints == row)[0])

    # ------------------------------------------------------------------ forces and energy
    def generalized_forces(self, q, u) -> np.ndarray:
        """Spring torques plus B u on the stance model's coordinates [N m] (eq. 3, 7)."""
        return self.springs.torque(q) + self.B @ np.asarray(u, float)

    def energy(self, q, v) -> float:
        """Total energy of the stance model [J]: kinetic (with rotors) + gravity + springs."""
        M = pin.crba(self.model, self.data, q)
        pin.computePotentialEnergy(self.model, self.data, q)
        return 0.5 * float(v @ M @ v) + float(self.data.potential_energy) + self.springs.energy(q)

    def flight_energy(self, q, v) -> float:
        """Total energy of the flight model [J]."""
        M = pin.crba(self.flight_model, self.flight_data, q)
        pin.computePotentialEnergy(self.flight_model, self.flight_data, q)
        return 0.5 * float(v @ M @ v) + float(self.flight_data.potential_energy) + self.flight_springs.energy(q)

    def paper_dynamics(self, q_paper, qd_paper):
        """D_s, C_s, B_s of eq. 2/6 in paper coordinates, from Pinocchio.

        C_s holds Coriolis, centrifugal, gravity and spring terms: D_s qdd + C_s = B_s u.
        """
        q, v = self.to_pinocchio(q_paper, qd_paper)
        M = pin.crba(self.model, self.data, q)
        nle = pin.nonLinearEffects(self.model, self.data, q, v)
        D = self.T.T @ M @ self.T
        C = self.T.T @ (nle - self.springs.torque(q))
        return D, C, self.B_paper

    def joint_positions(self, q_paper, foot_xy=(0.0, 0.0)) -> dict:
        """Positions [m] of the points A (stance foot), B, H, C, D (swing foot) at ``q_paper``, and
        T (the torso's top) on a robot with a torso, with the stance foot at ``foot_xy``, from the
        URDF's kinematics."""
        q = self.to_pinocchio(q_paper)
        pin.framesForwardKinematics(self.model, self.data, q)
        frames = {**POINT_FRAMES, "T": "torso_top"} if self.model.existFrame("torso_top") else POINT_FRAMES
        return {
            point: self.data.oMf[self.model.getFrameId(frame)].translation[:2] + np.asarray(foot_xy, float)
            for point, frame in frames.items()
        }

    def summary(self) -> dict:
        """A JSON-ready description of the robot (paper coordinates)."""
        return robot_summary(self)


def floating_root_joint() -> pin.JointModelComposite:
    """The flight model's root: translations along x and y, then a rotation about z (so that
    v = dq/dt, unlike Pinocchio's Planar joint with its unit complex number)."""
    root = pin.JointModelComposite(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def _resolve_files(variant, urdf_path, srdf_path):
    if urdf_path is None:
        files = variant_files(variant)
        return files.urdf_path, srdf_path or files.srdf_path
    if srdf_path is None:
        srdf_path = Path(urdf_path).with_suffix(".srdf")
        if Path(urdf_path).is_file() and not srdf_path.is_file():
            raise DescriptionError(
                f"no SRDF beside {urdf_path}: expected {srdf_path} (rotor parameters and postures); give one"
            )
    return urdf_path, srdf_path


def _coordinate_map(model: pin.Model, description: Description) -> np.ndarray:
    n = model.nv
    if n != len(description.coordinates) or model.nq != n:
        raise DescriptionError(
            f"{description.urdf_path}: the stance model has nq={model.nq}, nv={n}, but the description has "
            f"{len(description.coordinates)} paper coordinates ({', '.join(description.coordinates)})"
        )
    T = np.zeros((n, n))
    for jid in range(1, model.njoints):
        for i, c in description.coordinate_map[model.names[jid]].items():
            T[model.joints[jid].idx_v, i] = c
    if abs(np.linalg.det(T)) < 1e-12:
        raise DescriptionError(f"{description.urdf_path}: the paper coordinates do not determine the joint angles")
    return T


def _motors(model: pin.Model, description: Description, options: ModelOptions) -> tuple:
    """The description's motors on the built stance model (its rotor inertias; the gear ratio and
    the limits overridden by ``options``)."""
    out, gear_ratio = [], options.gear_ratio
    for spec in description.motors:
        acts_on, sense = coordinate_expression(description.coordinate_map[spec.joint], description.coordinates)
        iv = model.joints[model.getJointId(spec.joint)].idx_v
        kg = float(spec.gear_ratio if gear_ratio is None else gear_ratio)
        out.append(
            Motor(
                name=spec.name,
                joint=spec.joint,
                gear_ratio=kg,
                rotor_inertia=float(model.rotorInertia[iv]),
                effort_limit=spec.effort_limit,
                velocity_limit=spec.velocity_limit,
                limits=options.limits_of(spec.name, spec.limits),
                sense=sense,
                acts_on=acts_on,
            )
        )
    return tuple(out)


def _pinocchio_models(urdf: str, description: Description, options: ModelOptions):
    """(the stance model rooted at the stance foot, the flight model on a planar floating root), with
    gravity along -y and the rotors' armature."""
    try:
        model = pin.buildModelFromUrdf(urdf)
        full = pin.buildModelFromUrdf(urdf, floating_root_joint())
    except (ValueError, RuntimeError) as exc:
        raise DescriptionError(f"{urdf}: Pinocchio cannot build a model from it ({exc})") from None
    model.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    _apply_rotors(model, description, options)
    flight = pin.buildReducedModel(full, [full.getJointId(description.root_joint)], pin.neutral(full))
    flight.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    _apply_rotors(flight, description, options)
    return model, flight


def build_biped(
    variant: str = defaults.VARIANT,
    rotor_inertia: float | None = None,
    gear_ratio: float | None = None,
    stiffness: Mapping[str, float] | None = None,
    urdf_path=None,
    srdf_path=None,
    limits=None,
    torso=None,
) -> Biped:
    """Build the stance and flight models of a variant.

    Parameters
    ----------
    variant : "parallel", "nospring" or "series" (ignored when ``urdf_path`` is given).
    rotor_inertia : rotor inertia Ir in [kg m^2] (None: the SRDF's 1.5e-3; 0: no rotors).
    gear_ratio : Kg (None: the description's 50).
    stiffness : {spring name: [N m/rad]} overrides for the stance phase.
    limits : the motors' limits instead of the description's (rotor side): one
        :class:`~biped_slip.robot.actuators.ActuatorLimits` for every motor, or {motor name: ActuatorLimits}.
    torso : a robot with a torso: its pitch's reference and PD (a
        :class:`~biped_slip.robot.records.TorsoTask`; None: upright, 40 rad/s, critically damped).
    urdf_path, srdf_path : a user's description instead of an installed variant (the same frame
        names; see ``urdf/``); the SRDF defaults to the URDF's path with the suffix ``.srdf``. The
        Biped's ``variant`` is then the URDF's robot name.

    Raises
    ------
    UnknownVariantError, DescriptionError, ParameterError
    """
    urdf_path, srdf_path = _resolve_files(variant, urdf_path, srdf_path)
    options = ModelOptions(rotor_inertia, gear_ratio, tuple(sorted((stiffness or {}).items())), limits or (), torso)
    description = load_description(urdf_path, srdf_path)
    if description.urdf_path not in {f.urdf_path for f in VARIANTS.values()}:
        variant = description.name
    known = {s.name for s in description.springs}
    unknown = [name for name, _ in options.stiffness if name not in known]
    if unknown:
        raise ParameterError(f"unknown spring(s) {', '.join(unknown)}; springs are {', '.join(sorted(known))}")
    urdf = str(description.urdf_path)

    model, flight = _pinocchio_models(urdf, description, options)
    T = _coordinate_map(model, description)
    names = description.coordinates

    known_motors = {m.name for m in description.motors} | {"*"}
    unknown = [name for name, _ in options.limits if name not in known_motors]
    if unknown:
        raise ParameterError(
            f"limits for unknown motor(s) {', '.join(unknown)}; motors are {', '.join(m.name for m in description.motors)}"
        )
    motors = _motors(model, description, options)
    set_pinocchio_limits(model, motors)
    args = ([m.joint for m in motors], [m.gear_ratio for m in motors], [m.sense for m in motors])
    B = actuation_matrix(model, *args)
    if description.is_series and not all(m.rotor_inertia > 0 for m in motors):
        raise ParameterError(
            "the series variant needs rotor_inertia > 0 kg m^2: its motor output shafts are "
            "massless, so without rotor inertia the mass matrix is singular"
        )
    if options.torso is not None and not model.existFrame("torso"):
        raise ParameterError(f"a torso task for the {variant} robot, which has no torso (no link 'torso')")
    stiff = dict(options.stiffness)
    root = model.joints[model.getJointId(description.root_joint)].idx_v
    fj = list(range(2, flight.njoints))
    stance_of_flight = np.array([model.joints[model.getJointId(flight.names[j])].idx_v for j in fj], int)
    return Biped(
        variant=variant,
        description=description,
        options=options,
        model=model,
        data=model.createData(),
        flight_model=flight,
        flight_data=flight.createData(),
        n=model.nv,
        coordinate_names=tuple(names),
        T=T,
        T_inv=np.linalg.inv(T),
        motors=motors,
        B=B,
        flight_B=actuation_matrix(flight, *args),
        B_paper=T.T @ B,
        gear_ratio=float(motors[0].gear_ratio),
        rotor_inertia=float(max(m.rotor_inertia for m in motors)),
        total_mass=float(sum(i.mass for i in model.inertias)),
        springs=SpringSet(model, description.springs, stiff),
        flight_springs=SpringSet(flight, description.springs, stiff),
        _flight_joint_q=np.array([flight.joints[j].idx_q for j in fj], int),
        _flight_joint_v=np.array([flight.joints[j].idx_v for j in fj], int),
        _stance_joint_of_flight=stance_of_flight,
        _root_index=root,
    )
