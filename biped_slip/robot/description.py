"""Read and validate a kneed-biped description: URDF (yourdfpy) plus SRDF.

The URDF carries the bodies, joints, transmissions (gear ratio; one motor each, in the file's
order) and, as an extension that other URDF parsers ignore, the ``<spring>`` elements. The SRDF
carries the rotor parameters (``rotor_params``, read by Pinocchio), the named postures
(``group_state``) and, optionally, the paper coordinates (``paper_coordinates``: each movable
joint's angle as a combination of them; without it, the kneed biped's table
:data:`KNEED_BIPED_COORDINATES`).

This is the one place robot knowledge comes from: which joints carry motors and in what order,
which springs act where, which coordinates the paper's equations use. Everything is validated
here, so that Pinocchio only ever sees files known to be good and no raw parser traceback reaches
the user.
"""

from __future__ import annotations

import math
import os
import types
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import DescriptionError
from .parsing import (
    bodies_and_origins,
    joint_limits,
    parse_coordinates,
    parse_motor_limits,
    parse_springs,
    parse_srdf,
    parse_transmissions,
    parse_urdf,
    parse_xml,
)
from .records import ActuatorLimits, Body, MotorSpec, Rotor, Spring, Transmission

#: Each URDF joint's angle as a combination of the paper coordinates, for a description whose SRDF
#: has no ``paper_coordinates`` (the shipped kneed bipeds, ``CONVENTIONS.md``):
#: stance_ankle = q1 + q2, stance_knee = -q2, hip = q3 - q1, swing_knee = q4, and the series
#: motor outputs hip_motor = q5, stance_knee_motor = -q6, swing_knee_motor = q7.
KNEED_BIPED_COORDINATES: dict[str, dict[str, int]] = {
    "stance_ankle": {"q1": 1, "q2": 1},
    "stance_knee": {"q2": -1},
    "hip": {"q3": 1, "q1": -1},
    "swing_knee": {"q4": 1},
    "hip_motor": {"q5": 1},
    "stance_knee_motor": {"q6": -1},
    "swing_knee_motor": {"q7": 1},
}
#: The order of the kneed biped's paper coordinates.
KNEED_BIPED_ORDER = ("q1", "q2", "q3", "q4", "q5", "q6", "q7")
#: Frames (links) that mark the point feet.
REQUIRED_FRAMES = ("stance_foot", "swing_foot")
#: The paper's legs swap at touchdown: the swing thigh and knee become the stance ones (Table I).
LEG_SWAP = {"q1": "q3", "q2": "q4", "q3": "q1", "q4": "q2"}


def coordinate_expression(terms: dict, names) -> tuple[str, int]:
    """(the paper coordinate a joint measures, the joint angle's sense against it), from the joint's
    {coordinate index: coefficient}: ("q2", -1) for the stance knee's -q2, ("q3 - q1", +1) for the hip."""
    if len(terms) == 1:
        ((i, c),) = terms.items()
        return names[i], (1 if c > 0 else -1)
    out = ""
    for i, c in sorted(terms.items(), key=lambda kv: -kv[1]):
        name = names[i]
        out += (name if not out else f" + {name}") if c > 0 else (f"-{name}" if not out else f" - {name}")
    return out, 1


@dataclass(frozen=True)
class Description:
    """A validated kneed-biped description (URDF + SRDF).

    ``bodies`` are the links with mass and ``joint_origins`` the position [m] of every joint
    (and of the ``swing_foot`` frame) in the root frame, both at the zero posture: what an
    independent model (:mod:`biped_slip.verification.symbolic`) needs to know of the geometry. ``postures``
    maps each SRDF posture name to {URDF joint: angle [rad]}, read-only. ``coordinates`` names the
    paper coordinates in order and ``coordinate_map`` gives each movable joint's angle as
    {coordinate index: coefficient}; ``root_joint`` is the joint at the stance foot; ``limits``
    maps each movable joint to its URDF (effort [N m], velocity [rad/s]) limits.
    """

    name: str
    urdf_path: Path
    srdf_path: Path
    joints: tuple[str, ...]
    links: tuple[str, ...]
    bodies: tuple[Body, ...]
    joint_origins: types.MappingProxyType = field(hash=False)
    springs: tuple[Spring, ...]
    transmissions: tuple[Transmission, ...]
    rotors: tuple[Rotor, ...]
    postures: types.MappingProxyType = field(hash=False)
    coordinates: tuple[str, ...] = KNEED_BIPED_ORDER[:4]
    coordinate_map: types.MappingProxyType = field(default_factory=lambda: types.MappingProxyType({}), hash=False)
    root_joint: str = "stance_ankle"
    limits: types.MappingProxyType = field(default_factory=lambda: types.MappingProxyType({}), hash=False)
    urdf_limits: str = "joint_side"
    motor_limits: types.MappingProxyType = field(default_factory=lambda: types.MappingProxyType({}), hash=False)

    @property
    def is_series(self) -> bool:
        return any(s.motor_joint for s in self.springs)

    @property
    def gear_ratio(self) -> float:
        """The common gear ratio of all transmissions."""
        return self.transmissions[0].reduction

    def joint_sense(self, joint: str) -> int:
        """+1 or -1: a joint angle's sense against the relative paper coordinate it measures."""
        return coordinate_expression(self.coordinate_map[joint], self.coordinates)[1]

    @property
    def motors(self) -> tuple[MotorSpec, ...]:
        """The motors, one per transmission, in the URDF's order (the order of u), with their limits
        (rotor side): the URDF's effort / Kg and velocity x Kg unless the SRDF calls them
        placeholders, and the SRDF's ``<motor_limits>``, the tighter where both give one."""
        rotors = {r.joint: r for r in self.rotors}
        out = []
        for t in self.transmissions:
            rotor = rotors.get(t.joint)
            effort, velocity = self.limits.get(t.joint, (math.inf, math.inf))
            if self.urdf_limits == "placeholders":
                effort = velocity = math.inf
            srdf = self.motor_limits.get(t.joint, ActuatorLimits())
            limits = ActuatorLimits(
                peak_torque=min(effort / t.reduction, srdf.peak_torque),
                stall_torque=srdf.stall_torque,
                no_load_speed=srdf.no_load_speed,
                peak_power=srdf.peak_power,
                max_speed=min(velocity * t.reduction, srdf.max_speed),
            )
            name = t.joint[: -len("_motor")] if t.joint.endswith("_motor") else t.joint
            out.append(MotorSpec(name, t.joint, t.reduction, rotor.inertia if rotor else 0.0, effort, velocity, limits))
        return tuple(out)

    @property
    def motor_joints(self) -> frozenset:
        """The series springs' motor output joints (empty for parallel springs)."""
        return frozenset(s.motor_joint for s in self.springs if s.motor_joint)

    @property
    def leg_swap(self) -> tuple[int, ...]:
        """The permutation of the paper coordinates at touchdown: (q1, q2, q3, q4) -> (q3, q4, q1,
        q2), any other coordinate (a torso pitch) unchanged; new[i] = old[leg_swap[i]] (up to the
        signs of :attr:`leg_swap_matrix`: a series motor output may change its sense)."""
        S = self.leg_swap_matrix
        return tuple(int(np.flatnonzero(row)[0]) for row in S)

    @property
    def leg_swap_matrix(self) -> np.ndarray:
        """(n, n) the leg swap at touchdown as a signed permutation: new = S @ old. The link
        coordinates swap legs; a series motor output follows the link joint it drives through its
        spring: the motor of the stance knee (q2) becomes the swing knee's (q4) and back, and the
        hip motor's angle, in the sense of q3 - q1, changes sign (q1 - q3 after the swap)."""
        names = self.coordinates
        index = {c: i for i, c in enumerate(names)}
        n = len(names)
        S = np.zeros((n, n))
        for i, c in enumerate(names):
            S[i, index.get(LEG_SWAP.get(c, c), i)] = 1.0
        drives = {s.motor_joint: s.joint for s in self.springs if s.motor_joint}
        if not drives:
            return S

        def tracked(motor):
            """(the motor output's coordinate, the paper expression it is measured in the sense of:
            its link joint's, over the motor joint's own sense)."""
            ((m, c),) = self.coordinate_map[motor].items()
            link = self.coordinate_map[drives[motor]]
            return m, np.array([link.get(k, 0.0) for k in range(n)]) * c

        for motor in drives:
            m, expression = tracked(motor)
            swapped = expression @ S  # what the expression measures after the swap, in the old coordinates
            for other in drives:
                k, other_expression = tracked(other)
                for sign in (1.0, -1.0):
                    if np.allclose(other_expression, sign * swapped):
                        S[m] = 0.0
                        S[m, k] = sign
        return S


def _file_state(path: Path):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size, st.st_ino


def load_description(urdf_path: Path, srdf_path: Path) -> Description:
    """Parse and validate a URDF/SRDF pair; cached per pair of paths and their files' state
    (modification time, size, inode), so an edited file is read again.

    Raises
    ------
    DescriptionError
        Missing file, malformed XML, missing joint or foot frame, non-positive mass or
        length, negative stiffness or rotor inertia, or transmissions and SRDF that disagree
        on the gear ratio. The message names the file and the problem.
    """
    urdf_path, srdf_path = Path(urdf_path), Path(srdf_path)
    return _load_description(urdf_path, srdf_path, _file_state(urdf_path), _file_state(srdf_path))


@lru_cache(maxsize=32)
def _load_description(urdf_path: Path, srdf_path: Path, urdf_state, srdf_state) -> Description:
    root, urdf = parse_urdf(urdf_path)
    movable = {j.name for j in urdf.robot.joints if j.type in ("revolute", "continuous", "prismatic")}
    links = tuple(link.name for link in urdf.robot.links)
    dangling = [
        f"joint {j.name!r} names {role} link {name!r}"
        for j in urdf.robot.joints
        for role, name in (("parent", j.parent), ("child", j.child))
        if name not in links
    ]
    if dangling:
        raise DescriptionError(
            f"{urdf_path}: {'; '.join(dangling)}, which the file does not have (links: {', '.join(links)})"
        )
    srdf_root = parse_xml(srdf_path, "SRDF")
    declared = parse_coordinates(srdf_root, srdf_path, movable | set(KNEED_BIPED_COORDINATES), check=False)
    order, table = declared or (KNEED_BIPED_ORDER, KNEED_BIPED_COORDINATES)
    if declared is None:  # the kneed biped's table: its joints are required, the motor outputs if series
        series = any(el.get("motor_joint") for el in root.findall("spring"))
        required = [j for j in table if series or not j.endswith("_motor")]
    else:
        required = list(table)
    missing = [j for j in required if j not in movable]
    if missing:
        raise DescriptionError(
            f"{urdf_path}: missing joint(s) {', '.join(missing)}; the description has "
            f"{', '.join(sorted(movable)) or 'no movable joints'}"
        )
    rotors, postures, _ = parse_srdf(srdf_path, movable)
    urdf_limits, motor_limits = parse_motor_limits(srdf_path, movable)
    unmapped = sorted(j for j in movable if j not in table)
    if unmapped:
        raise DescriptionError(
            f"{urdf_path}: joint(s) {', '.join(unmapped)} have no paper coordinate; declare them in the SRDF's "
            "<paper_coordinates> (see urdf/kneed_biped_torso.srdf)"
        )
    used = {c for j in movable for c in table[j]}
    coordinates = tuple(c for c in order if c in used)
    index = {c: i for i, c in enumerate(coordinates)}
    coordinate_map = {j: types.MappingProxyType({index[c]: v for c, v in table[j].items()}) for j in movable}
    children = {j.child for j in urdf.robot.joints}
    root_links = [link for link in links if link not in children]
    roots = [j.name for j in urdf.robot.joints if j.name in movable and j.parent in root_links]
    if len(roots) != 1:
        raise DescriptionError(f"{urdf_path}: expected one movable joint at the root link, found {roots}")
    missing = [f for f in REQUIRED_FRAMES if f not in links]
    if missing:
        raise DescriptionError(f"{urdf_path}: missing foot frame(s) {', '.join(missing)} (links: {', '.join(links)})")
    bodies, origins = bodies_and_origins(urdf, urdf_path)
    springs = parse_springs(root, movable, urdf_path)
    transmissions = parse_transmissions(root, movable, urdf_path)
    if len(transmissions) < 2:
        raise DescriptionError(
            f"{urdf_path}: {len(transmissions)} transmission(s); the CoM's two polar accelerations need at least 2 motors"
        )
    by_joint = {t.joint: t for t in transmissions}
    for rotor in rotors:
        tr = by_joint.get(rotor.joint)
        if tr is None:
            raise DescriptionError(
                f"{srdf_path}: rotor on {rotor.joint!r}, but {urdf_path.name} has no transmission on it"
            )
        if not math.isclose(tr.reduction, rotor.gear_ratio, rel_tol=1e-12):
            raise DescriptionError(
                f"gear ratio mismatch on joint {rotor.joint!r}: {urdf_path.name} transmission says "
                f"{tr.reduction:g}, {srdf_path.name} rotor_params says {rotor.gear_ratio:g}"
            )
    ratios = {t.reduction for t in transmissions}
    if len(ratios) != 1:
        raise DescriptionError(f"{urdf_path}: transmissions use different gear ratios {sorted(ratios)}")
    return Description(
        name=root.get("name"),
        urdf_path=urdf_path,
        srdf_path=srdf_path,
        joints=tuple(j.name for j in urdf.robot.joints if j.name in movable),
        links=links,
        bodies=bodies,
        joint_origins=origins,
        springs=springs,
        transmissions=transmissions,
        rotors=rotors,
        postures=postures,
        coordinates=coordinates,
        coordinate_map=types.MappingProxyType(coordinate_map),
        root_joint=roots[0],
        limits=types.MappingProxyType(joint_limits(urdf, movable)),
        urdf_limits=urdf_limits,
        motor_limits=motor_limits,
    )
