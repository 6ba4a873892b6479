"""Parsing and validating the files of a description: URDF (yourdfpy, lxml) and SRDF.

Every check names the file and what is wrong, so that no raw parser traceback reaches the user;
:func:`~biped_slip.robot.description.load_description` puts the pieces together into a
:class:`~biped_slip.robot.description.Description`.
"""

from __future__ import annotations

import math
import types
import warnings
from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import DescriptionError, ParameterError
from .records import ActuatorLimits, Body, Rotor, Spring, Transmission


def parse_xml(path: Path, kind: str) -> etree._Element:
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(f"{kind} file not found: {path}")
    try:
        return etree.parse(str(path)).getroot()
    except etree.XMLSyntaxError as exc:
        raise DescriptionError(f"{path}: malformed XML ({exc})") from None


def number(el: etree._Element, attr: str, path: Path, default: float | None = None) -> float:
    raw = el.get(attr)
    if raw is None:
        if default is not None:
            return default
        raise DescriptionError(f"{path}: <{el.tag} name={el.get('name')!r}> misses attribute {attr!r}")
    try:
        value = float(raw)
    except ValueError:
        raise DescriptionError(f"{path}: <{el.tag} name={el.get('name')!r}> {attr}={raw!r} is not a number") from None
    if not math.isfinite(value):
        raise DescriptionError(f"{path}: <{el.tag} name={el.get('name')!r}> {attr}={raw!r} is not finite")
    return value


def parse_urdf(path: Path):
    import yourdfpy

    root = parse_xml(path, "URDF")
    if root.tag != "robot":
        raise DescriptionError(f"{path}: root element is <{root.tag}>, expected <robot>")
    try:
        urdf = yourdfpy.URDF(
            robot=yourdfpy.URDF._parse_robot(root),
            build_scene_graph=False,
            load_meshes=False,
            filename_handler=lambda fname: fname,
        )
        valid = urdf.validate()
    except Exception as exc:  # yourdfpy raises bare exceptions on structural problems
        raise DescriptionError(f"{path}: invalid URDF ({type(exc).__name__}: {exc})") from None
    if not valid:
        raise DescriptionError(f"{path}: yourdfpy rejects the URDF (missing required attributes)")
    return root, urdf


def bodies_and_origins(urdf, path: Path):
    """Links with mass and joint positions at the zero posture, in the root frame (validated)."""
    parent_joint = {j.child: j for j in urdf.robot.joints}
    cache = {}

    def link_pose(link):  # 4x4 pose of a link frame at the zero posture
        if link not in cache:
            j = parent_joint.get(link)
            origin = np.eye(4) if j is None or j.origin is None else np.asarray(j.origin, float)
            cache[link] = origin if j is None else link_pose(j.parent) @ origin
        return cache[link]

    bodies = []
    for link in urdf.robot.links:
        inertial = link.inertial
        if inertial is None:
            continue
        mass = inertial.mass
        if mass is None or not mass > 0:
            raise DescriptionError(f"{path}: link {link.name!r} has mass {mass!r}; masses must be > 0 kg")
        inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
        pose = link_pose(link.name) @ (np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float))
        world_inertia = pose[:3, :3] @ inertia @ pose[:3, :3].T
        izz = float(world_inertia[2, 2])
        if izz < 0:
            raise DescriptionError(f"{path}: link {link.name!r} has izz = {izz} < 0")
        bodies.append(Body(link.name, float(mass), tuple(float(x) for x in pose[:3, 3]), izz))
    origins = {j.name: tuple(float(x) for x in link_pose(j.child)[:3, 3]) for j in urdf.robot.joints}
    by_name = {j.name: j for j in urdf.robot.joints}
    for name in ("stance_knee", "hip", "hip_mass_joint", "swing_knee", "swing_ankle"):
        j = by_name.get(name)
        length = None if j is None else float(np.linalg.norm(np.subtract(origins[name], link_pose(j.parent)[:3, 3])))
        if length is not None and not length > 0:
            raise DescriptionError(
                f"{path}: joint {name!r} sits at a segment length of {length} m; segment lengths must be > 0 m"
            )
    return tuple(bodies), types.MappingProxyType(origins)


def parse_springs(root, joints: set, path: Path) -> tuple[Spring, ...]:
    springs = []
    for el in root.findall("spring"):
        name = el.get("name") or "?"
        joint = el.get("joint")
        if joint not in joints:
            raise DescriptionError(
                f"{path}: spring {name!r} names joint {joint!r}, which is not a movable joint "
                f"(joints: {', '.join(sorted(joints))})"
            )
        motor = el.get("motor_joint")
        if motor is not None and motor not in joints:
            raise DescriptionError(f"{path}: spring {name!r} names motor_joint {motor!r}, not a joint")
        if el.get("stiffness") is not None:
            k_st = k_sw = number(el, "stiffness", path)
        else:
            k_st = number(el, "stiffness_stance", path)
            k_sw = number(el, "stiffness_swing", path)
        for value, what in ((k_st, "stiffness_stance"), (k_sw, "stiffness_swing")):
            if value < 0:
                raise DescriptionError(f"{path}: spring {name!r} has {what} = {value} N m/rad; stiffness must be >= 0")
        role = el.get("role", "both")
        if role not in ("stance", "swing", "both"):
            raise DescriptionError(f"{path}: spring {name!r} role={role!r}; valid roles: stance, swing, both")
        springs.append(Spring(name, joint, motor, k_st, k_sw, role, number(el, "free_angle", path, 0.0)))
    kinds = {s.motor_joint is not None for s in springs}
    if len(kinds) > 1:
        series = ", ".join(s.name for s in springs if s.motor_joint)
        parallel = ", ".join(s.name for s in springs if not s.motor_joint)
        raise DescriptionError(
            f"{path}: springs mix series ({series}: with motor_joint) and parallel ({parallel}: without); "
            "a description has either all springs in series with the motors or none"
        )
    return tuple(springs)


def parse_transmissions(root, joints: set, path: Path) -> tuple[Transmission, ...]:
    import yourdfpy

    out = []
    for el in root.findall("transmission"):
        # yourdfpy 0.0.60 parses transmissions only through this helper (its robot parser skips
        # them) and drops mechanicalReduction (it tests an lxml element's truth value, which is
        # False for an element without children): read the reduction ourselves.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            tr = yourdfpy.URDF._parse_transmission(el)
        if len(tr.joints) != 1 or len(tr.actuators) != 1:
            raise DescriptionError(f"{path}: transmission {tr.name!r} must have one joint and one actuator")
        joint = tr.joints[0].name
        if joint not in joints:
            raise DescriptionError(f"{path}: transmission {tr.name!r} drives unknown joint {joint!r}")
        red_el = el.find("actuator/mechanicalReduction")
        if red_el is None:
            raise DescriptionError(f"{path}: transmission {tr.name!r} has no mechanicalReduction")
        try:
            reduction = float(red_el.text)
        except (TypeError, ValueError):
            raise DescriptionError(
                f"{path}: transmission {tr.name!r} mechanicalReduction {red_el.text!r} is not a number"
            ) from None
        if not reduction > 0:
            raise DescriptionError(f"{path}: transmission {tr.name!r} reduction {reduction}; must be > 0")
        out.append(Transmission(tr.name, joint, tr.actuators[0].name, reduction))
    return tuple(out)


def parse_srdf(path: Path, joints: set):
    root = parse_xml(path, "SRDF")
    rotors = []
    for el in root.findall("rotor_params/joint"):
        joint = el.get("name")
        if joint not in joints:
            raise DescriptionError(f"{path}: rotor_params names unknown joint {joint!r}")
        inertia = number(el, "mass", path)
        ratio = number(el, "gear_ratio", path)
        if inertia < 0:
            raise DescriptionError(f"{path}: rotor inertia of {joint!r} is {inertia} kg m^2; it must be >= 0")
        if not ratio > 0:
            raise DescriptionError(f"{path}: gear_ratio of {joint!r} is {ratio}; it must be > 0")
        rotors.append(Rotor(joint, inertia, ratio))
    postures = {}
    for gs in root.findall("group_state"):
        values = {}
        for el in gs.findall("joint"):
            if el.get("name") not in joints:
                raise DescriptionError(f"{path}: posture {gs.get('name')!r} names unknown joint {el.get('name')!r}")
            values[el.get("name")] = number(el, "value", path)
        postures[gs.get("name")] = types.MappingProxyType(values)
    return tuple(rotors), types.MappingProxyType(postures), parse_coordinates(root, path, joints)


#: The SRDF's ``<motor_limits urdf_limits="...">``: the URDF's effort/velocity are the joints' real
#: limits ("joint_side", the default) or placeholders the URDF format requires ("placeholders").
URDF_LIMITS = ("joint_side", "placeholders")


def parse_motor_limits(path: Path, joints: set):
    """(how to read the URDF's limits, {joint: ActuatorLimits}) from the SRDF's ``<motor_limits>``
    element (rotor side; attributes peak_torque [N m], stall_torque [N m], no_load_speed [rad/s],
    peak_power [W], max_speed [rad/s]; a missing one: no limit)."""
    root = parse_xml(path, "SRDF")
    el = root.find("motor_limits")
    if el is None:
        return "joint_side", types.MappingProxyType({})
    urdf = el.get("urdf_limits", "joint_side")
    if urdf not in URDF_LIMITS:
        raise DescriptionError(f"{path}: motor_limits urdf_limits={urdf!r}; one of {', '.join(URDF_LIMITS)}")
    out = {}
    for j in el.findall("joint"):
        name = j.get("name")
        if name not in joints:
            raise DescriptionError(f"{path}: motor_limits names unknown joint {name!r}")
        known = ("name", "peak_torque", "stall_torque", "no_load_speed", "peak_power", "max_speed")
        unknown = [k for k in j.keys() if k not in known]
        if unknown:
            raise DescriptionError(f"{path}: motor_limits of {name!r}: unknown attribute(s) {', '.join(unknown)}")
        try:
            out[name] = ActuatorLimits(**{k: number(j, k, path) for k in j.keys() if k != "name"})
        except ParameterError as exc:
            raise DescriptionError(f"{path}: motor_limits of {name!r}: {exc}") from None
    return urdf, types.MappingProxyType(out)


def parse_coordinates(root, path: Path, joints: set, check: bool = True):
    """(order, {joint: {coordinate: coefficient}}) from the SRDF's ``paper_coordinates`` element,
    or None when it has none (the kneed biped's table then applies). ``check``: every joint it
    names must be in ``joints``."""
    el = root.find("paper_coordinates")
    if el is None:
        return None
    order = tuple((el.get("order") or "").split())
    if not order or len(set(order)) != len(order):
        raise DescriptionError(f'{path}: paper_coordinates needs order="q1 q2 ..." with distinct names')
    table = {}
    for j in el.findall("joint"):
        name = j.get("name")
        if check and name not in joints:
            raise DescriptionError(f"{path}: paper_coordinates names unknown joint {name!r}")
        terms = {k: number(j, k, path) for k in j.keys() if k != "name"}
        unknown = [k for k in terms if k not in order]
        if unknown or not terms:
            raise DescriptionError(
                f"{path}: paper_coordinates joint {name!r} uses {', '.join(unknown) or 'no coordinate'}; "
                f"coordinates: {', '.join(order)}"
            )
        table[name] = terms
    return order, table


def joint_limits(urdf, movable) -> dict:
    """{joint: (effort [N m], velocity [rad/s])} from the URDF's ``<limit>`` (inf where absent)."""
    out = {}
    for j in urdf.robot.joints:
        if j.name in movable:
            lim = j.limit
            effort = math.inf if lim is None or lim.effort is None else float(lim.effort)
            velocity = math.inf if lim is None or lim.velocity is None else float(lim.velocity)
            out[j.name] = (effort, velocity)
    return out
