"""MuJoCo as the plant: the robot from its description, a ground plane, soft frictional contact.

The MJCF is built from the same URDF (MuJoCo's own URDF import, through ``MjSpec``), changed so that
the robot is free in the sagittal plane: the root body (the stance shank of foot 1) gets two slide
joints, x and y, before its hinge, so that MuJoCo's coordinates are the flight model's rooted at
foot 1 (x, y of the foot, the shank's angle, then the joints). Each foot is a small sphere at the end
of its shank, the ground a plane with its normal along +y (gravity along -y). Only the feet and the
ground collide. The motors are MuJoCo joint motors with gear Kg x sense (the torque u is the
control), the rotors' inertia is the joints' ``armature`` (both from the description, as the
project's model has them), the parallel springs are joint springs (stiffness, ``springref`` the
free angle), and the knees' stiffness follows the leg roles: the knee of the leg that last touched
down carries the stance stiffness (the paper's convention).

A trap of the import: the URDF's placeholder joint ``effort`` (1000 N m) becomes MuJoCo's joint
``actuatorfrcrange`` and clamps the motor torque at the joint (Kg x 20 N m); it is switched off here.
Two traps the issue's probe met, and how this avoids them: MuJoCo mixes the two geoms' ``solref``
(a stiff foot on a default ground stays soft), so both get the same; and a sphere fixed to a shank
rolls on the ground as the shank turns (a 1 cm sphere moves 8 to 14 mm over a stance). Here the
sphere is small (:attr:`MujocoOptions.foot_radius`, 0.5 mm: it rolls at most r x 0.7 rad = 0.35 mm
per stance), so the foot's travel stays below the 1 mm the run must show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import BipedSlipError, ParameterError
from ..robot.model import Biped
from .frames import LegFrames, Measurement, PlantEvent
from .mjcf import mujoco_urdf_text

#: [s] a landing's impact window: the normal force in this time after a foot's touchdown is its
#: impact (a soft contact spreads the landing's impulse over a few of its time constants, 1 ms by
#: default), reported apart from the stance's force (``landing_impact_peak``, ``stance_force_peak``).
IMPACT_WINDOW = 5e-3


@dataclass(frozen=True)
class MujocoOptions:
    """MuJoCo's world (SI units).

    Attributes
    ----------
    timestep : float
        [s] MuJoCo's step.
    contact_time_constant, contact_damping_ratio : float
        The contact's ``solref`` (stiffer: a smaller time constant; MuJoCo wants it above twice
        the timestep), on both the feet and the ground.
    friction : float
        The sliding friction coefficient of feet and ground.
    foot_radius : float
        [m] the foot spheres' radius.
    cone : str
        "elliptic" or "pyramidal" friction cone.
    integrator : str
        "RK4" (default), "Euler" or "implicitfast". At 0.1 ms, semi-implicit Euler leaves the
        first stance 2.7e-4 m off the SLIP (RK4: 8.5e-5 m) and a landing foot 0.05 mm low.
    """

    timestep: float = 1e-4
    contact_time_constant: float = 1e-3
    contact_damping_ratio: float = 1.0
    friction: float = 1.0
    foot_radius: float = 5e-4
    cone: str = "elliptic"
    integrator: str = "RK4"

    def __post_init__(self):
        for name in ("timestep", "contact_time_constant", "contact_damping_ratio", "friction", "foot_radius"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"MuJoCo option {name} = {value!r}: it must be finite and > 0")
        if self.contact_time_constant < 2 * self.timestep:
            raise ParameterError(
                f"contact_time_constant {self.contact_time_constant} s: MuJoCo needs at least twice the timestep "
                f"({2 * self.timestep} s)"
            )
        if self.cone not in ("elliptic", "pyramidal"):
            raise ParameterError(f"cone = {self.cone!r}: elliptic or pyramidal")
        if self.integrator not in ("Euler", "RK4", "implicitfast"):
            raise ParameterError(f"integrator = {self.integrator!r}: Euler, RK4 or implicitfast")


#: [m] how far a ground box reaches below its top, and beyond the last edge.
GROUND_DEPTH, GROUND_REACH = 2.0, 200.0


def _ground_geoms(spec, mujoco, ground, contact: dict) -> None:
    """The ground: a plane along world +y when flat, else one box per flat piece of
    :class:`~biped_slip.terrain.ground.Ground` (its top at the piece's height, vertical faces at the
    edges, :data:`GROUND_DEPTH` deep, the outer pieces :data:`GROUND_REACH` long)."""
    half = math.sqrt(0.5)
    if ground is None or ground.flat:
        spec.worldbody.add_geom(
            name="ground",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            quat=[half, -half, 0.0, 0.0],  # its normal (local z) along world +y
            **contact,
        )
        return
    xs = [ground.edges[0] - GROUND_REACH, *ground.edges, ground.edges[-1] + GROUND_REACH]
    tops = [0.0, *ground.heights]
    for i, (a, b, top) in enumerate(zip(xs, xs[1:], tops)):
        spec.worldbody.add_geom(
            name=f"ground_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * (b - a), 0.5 * GROUND_DEPTH, 1.0],
            pos=[0.5 * (a + b), top - 0.5 * GROUND_DEPTH, 0.0],
            **contact,
        )


def build_mujoco_robot(biped: Biped, options: MujocoOptions = MujocoOptions(), ground=None):
    """(MjModel, foot geom ids (2,), qpos/dof addresses of the flight model's coordinates rooted at
    foot 1 (nv,), knee joints' stiffness for a stance on foot 1 and on foot 2); ``ground`` a
    :class:`~biped_slip.terrain.ground.Ground` (None: flat)."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is an extra
        raise BipedSlipError(f"--plant mujoco needs the mujoco package ({exc}): pip install mujoco") from None
    if biped.is_series:
        raise ParameterError("the MuJoCo plant runs the parallel and no-spring robots (the series one cannot run)")
    d = biped.description
    spec = mujoco.MjSpec.from_string(mujoco_urdf_text(d))
    spec.option.gravity = [0.0, -float(-biped.model.gravity.linear[1]), 0.0]
    spec.option.timestep = options.timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if options.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.integrator = {
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[options.integrator]
    root = spec.joint(d.root_joint)
    body = root.parent
    # the root hinge becomes the x slide; then the y slide and the hinge again, in that order
    root.name, root.type, root.axis = "root_x", mujoco.mjtJoint.mjJNT_SLIDE, [1.0, 0.0, 0.0]
    root.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    body.add_joint(name="root_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 1.0, 0.0])
    body.add_joint(name=d.root_joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    contact = dict(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[options.foot_radius, 0.0, 0.0],
        solref=[options.contact_time_constant, options.contact_damping_ratio],
        friction=[options.friction, 0.0, 0.0],
        condim=3,
        contype=1,
        conaffinity=2,
        density=0.0,  # contact only: the masses are the description's
    )
    body.add_geom(name="foot_1", pos=[0.0, 0.0, 0.0], **contact)
    fm = biped.flight_model
    swing = fm.frames[biped.frame_id("swing_foot", flight=True)]
    spec.body(swing.name).add_geom(name="foot_2", pos=[0.0, 0.0, 0.0], **contact)
    ground_contact = dict(
        solref=[options.contact_time_constant, options.contact_damping_ratio],
        friction=[options.friction, 0.0, 0.0],
        contype=2,
        conaffinity=1,
    )
    _ground_geoms(spec, mujoco, ground, ground_contact)
    # rotors and motors, as the project's flight model has them
    for jid in range(2, fm.njoints):
        j = spec.joint(fm.names[jid])
        j.armature = float(fm.armature[fm.joints[jid].idx_v])
        # the URDF's placeholder <limit effort="1000"> would clamp the joint's actuator force at
        # 1000 N m (MuJoCo's actuatorfrcrange), and its +-2 pi range is no limit the robot has
        j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    for m in biped.motors:
        act = spec.add_actuator(name=m.name, target=m.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gear = [float(m.gear_ratio * m.sense), 0, 0, 0, 0, 0]
        act.gaintype, act.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_NONE
        act.gainprm = [1.0] + [0.0] * 9
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    # parallel springs: stiffness for a stance on foot 1, then with the knees' roles swapped
    k1 = {s.joint: (float(k), float(s.free_angle)) for s, k in zip(d.springs, biped.springs.k)}
    roles = {s.role: s.joint for s in d.springs if getattr(s, "role", None) in ("stance", "swing")}
    k2 = dict(k1)
    if len(roles) == 2:
        a, b = roles["stance"], roles["swing"]
        k2[a], k2[b] = (k1[b][0], k1[a][1]), (k1[a][0], k1[b][1])
    for joint, (k, free) in k1.items():
        j = spec.joint(joint)
        j.stiffness, j.springref = [k, 0.0, 0.0], free  # MuJoCo 4: polynomial stiffness, linear term first
    model = spec.compile()
    geoms = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("foot_1", "foot_2")])
    names = ["root_x", "root_y", d.root_joint] + [fm.names[j] for j in range(2, fm.njoints)]
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    qadr = np.array([model.jnt_qposadr[j] for j in jids])
    dadr = np.array([model.jnt_dofadr[j] for j in jids])
    stiffness = {}
    for foot, table in ((1, k1), (2, k2)):
        stiffness[foot] = [
            (model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)], k) for j, (k, _) in table.items()
        ]
    return model, geoms, qadr, dadr, stiffness


class MujocoPlant:
    """The robot in MuJoCo (see the module's docstring), started from a stance on foot 1.

    Parameters
    ----------
    biped : the robot (its description, rotors, gear ratios, springs).
    q, qd : paper coordinates of the stance on foot 1 at ``t0`` [s], foot 1 at ``foot`` [m].
    options : the MuJoCo world.
    ground : a :class:`~biped_slip.terrain.ground.Ground` (boxes; None: a flat plane).
    pushes : :class:`~biped_slip.terrain.pushes.Push` impulses on the hip.
    """

    def __init__(
        self,
        biped: Biped,
        q,
        qd,
        foot=(0.0, 0.0),
        t0: float = 0.0,
        options: MujocoOptions = MujocoOptions(),
        ground=None,
        pushes=(),
    ):
        import mujoco

        self._mj = mujoco
        self.biped, self.options = biped, options
        self.frames = LegFrames(biped)
        self.model, self.geoms, self.qadr, self.dadr, self._stiffness = build_mujoco_robot(biped, options, ground)
        #: the horizontal pushes on the hip (:class:`~biped_slip.terrain.pushes.Push`), each an
        #: impulse spread over the one MuJoCo step that holds its time
        self.pushes = tuple(sorted(pushes, key=lambda p: p.time))
        self._pushed: set = set()
        # a push acts at the hip mass, on the link that carries it (MuJoCo fuses the mass into it)
        fm = biped.flight_model
        self._hip_frame = biped.frame_id("hip_mass", flight=True)
        link = fm.frames[fm.frames[self._hip_frame].parentFrame].parentFrame
        self._hip_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, fm.frames[link].name)
        self._fdata = fm.createData()
        self.data = mujoco.MjData(self.model)
        qs, vs = biped.to_pinocchio(q, qd)
        # the foot sphere's centre sits its radius above the ground
        qf, vf = biped.stance_to_flight(qs, vs, (foot[0], foot[1] + options.foot_radius), (0.0, 0.0))
        self.data.qpos[self.qadr] = qf
        self.data.qvel[self.dadr] = vf
        self.data.time = float(t0)
        mujoco.mj_forward(self.model, self.data)
        #: the physical foot MuJoCo's tree is rooted at (its geom "foot_1"): the stance foot, re-rooted
        #: at each touchdown (see :meth:`_reroot`)
        self.root_foot = 1
        self._set_springs(1)
        self.events: list[PlantEvent] = []
        self.fallen: str | None = None
        self.nfev = 0  # right-hand sides evaluated outside MuJoCo (none: the plant interface's count)
        self._contact = [True, False]
        self._peak_force = np.zeros(2)  # per physical foot, outside its landings' impact windows
        self._peak_impact = np.zeros(2)  # per physical foot, in its last landing's impact window
        self._peak_penetration = np.zeros(2)
        self._landed_at = np.array([-np.inf, -np.inf])  # [s] each foot's last touchdown
        self._f6 = np.zeros(6)

    @property
    def t(self) -> float:
        return float(self.data.time)

    def _set_springs(self, foot: int) -> None:
        """The knees' stiffness for a stance on MuJoCo's foot ``foot`` (1: the root's)."""
        stiff = self.model.jnt_stiffness
        for dof, k in self._stiffness[foot]:
            jid = self.model.dof_jntid[dof]
            if stiff.ndim == 2:
                stiff[jid, 0] = k
            else:
                stiff[jid] = k

    def _reroot(self) -> None:
        """Root MuJoCo's tree at the other foot (the one that just landed), the same physical state
        in the other coordinates (the legs are identical, so one model serves both).

        MuJoCo's constraint acceleration is J qacc: it leaves out Jdot qvel. For a foot at the end
        of the chain that term is the centripetal acceleration of a leg turning at 10 to 20 rad/s
        (about 150 m/s^2 in stance), so a stance on that foot sees a contact that pushes three times
        too hard and chatters (the foot leaves the ground every other step, at any timestep, solver
        or solref). A foot at the root, on the two slides, has no such term: the stance foot is
        always the root here."""
        mj, d, r = self._mj, self.data, self.options.foot_radius
        q = np.array(d.qpos[self.qadr], float)
        v = np.array(d.qvel[self.dadr], float)
        q[1] -= r
        q, v = self.frames.swap_root(q, v)
        q[1] += r
        d.qpos[self.qadr] = q
        d.qvel[self.dadr] = v
        d.qacc_warmstart[:] = 0.0
        self.root_foot = 3 - self.root_foot
        self._set_springs(1)
        mj.mj_forward(self.model, d)

    def _contacts(self):
        """(force (2, 2) on each physical foot [N], penetration (2,) [m], contact flags)."""
        mj, m, d = self._mj, self.model, self.data
        force, pen = np.zeros((2, 2)), np.zeros(2)
        for i in range(d.ncon):
            c = d.contact[i]
            for k, g in enumerate(self.geoms):
                if g in (c.geom1, c.geom2):
                    mj.mj_contactForce(m, d, i, self._f6)
                    frame = c.frame.reshape(3, 3)
                    f = frame.T @ self._f6[:3]  # on geom2, in world axes
                    if c.geom1 == g:
                        f = -f
                    force[k] += f[:2]
                    pen[k] = max(pen[k], -c.dist)
        if self.root_foot == 2:  # MuJoCo's geoms foot_1, foot_2 are the physical feet 2, 1
            force, pen = force[::-1].copy(), pen[::-1].copy()
        flags = [bool(force[k, 1] > 0.0) for k in range(2)]
        return force, pen, flags

    def advance(self, u, dt: float, labels: int) -> None:
        """Hold the torques ``u`` [N m] (labelled for a stance on foot ``labels``) for ``dt`` [s]:
        MuJoCo's steps, the knees' springs following the contacts."""
        mj = self._mj
        self.data.ctrl[:] = self.frames.torques(u, labels, self.root_foot)
        steps = max(int(round(dt / self.options.timestep)), 1)
        for _ in range(steps):
            self._push()
            mj.mj_step(self.model, self.data)
            force, pen, flags = self._contacts()
            for k in range(2):
                if flags[k] and not self._contact[k]:
                    self._landed_at[k], self._peak_impact[k] = self.t, 0.0
            impact = self.t - self._landed_at <= IMPACT_WINDOW
            self._peak_impact = np.where(impact, np.maximum(self._peak_impact, force[:, 1]), self._peak_impact)
            self._peak_force = np.where(impact, self._peak_force, np.maximum(self._peak_force, force[:, 1]))
            self._peak_penetration = np.maximum(self._peak_penetration, pen)
            for k in range(2):
                if flags[k] and not self._contact[k]:
                    self.events.append(PlantEvent("touchdown", self.t, k + 1))
                elif self._contact[k] and not flags[k]:
                    self.events.append(PlantEvent("takeoff", self.t, k + 1))
            self._contact = flags
            landed = 3 - self.root_foot
            if flags[landed - 1] and not flags[self.root_foot - 1]:  # a landing: it becomes the root
                self._reroot()
                self.data.ctrl[:] = self.frames.torques(u, labels, self.root_foot)
        if not np.all(np.isfinite(self.data.qpos)):
            self.fallen = "non_finite_state"
        elif self.data.qpos[self.qadr[1]] < -0.5:
            self.fallen = "fell"

    def _push(self) -> None:
        """The pushes whose time falls in the coming MuJoCo step, as a force on the hip point held
        over that step (impulse / timestep), in ``qfrc_applied`` (cleared otherwise)."""
        d, dt = self.data, self.options.timestep
        d.qfrc_applied[:] = 0.0
        for i, p in enumerate(self.pushes):
            if i in self._pushed or not (d.time - 1e-12 <= p.time < d.time + dt - 1e-12):
                continue
            self._pushed.add(i)
            q = np.array(d.qpos[self.qadr], float)  # the hip from the description's kinematics
            pin.framesForwardKinematics(self.biped.flight_model, self._fdata, q)
            hip = np.array(self._fdata.oMf[self._hip_frame].translation)
            force = np.array([p.impulse / dt, 0.0, 0.0])
            self._mj.mj_applyFT(self.model, d, force, np.zeros(3), hip, self._hip_body, d.qfrc_applied)
            self.events.append(PlantEvent("push", float(d.time), 0, p.impulse))

    def measure(self, root: int) -> Measurement:
        """The state rooted at foot ``root`` (the sphere centres lowered by their radius onto the
        feet's points), the contacts, the ground forces and penetrations."""
        q = np.array(self.data.qpos[self.qadr], float)
        v = np.array(self.data.qvel[self.dadr], float)
        q[1] -= self.options.foot_radius  # the foot point, not the sphere's centre
        force, pen, flags = self._contacts()
        q, v = self.frames.rooted(q, v, self.root_foot, root)
        return Measurement(self.t, q, v, tuple(flags), force, pen)

    def take_peaks(self):
        """(largest normal force (2,) [N] outside the landings' impact windows, largest penetration
        (2,) [m]) per physical foot since the last call, and each foot's last landing's impact peak
        (2,) [N]: the largest normal force in the :data:`IMPACT_WINDOW` after its touchdown (kept
        until the foot lands again, so a window that spans the control tick that saw the contact is
        read whole)."""
        out = (self._peak_force.copy(), self._peak_penetration.copy(), self._peak_impact.copy())
        self._peak_force[:] = 0.0
        self._peak_penetration[:] = 0.0
        return out
