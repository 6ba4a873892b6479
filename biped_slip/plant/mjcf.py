"""The robot's description as MuJoCo reads it: the same URDF with the compiler settings MuJoCo needs,
and the plain MuJoCo model of the stance robot (the cross-check's; the plant's world is built on it
in :mod:`biped_slip.plant.mujoco_world`).

MuJoCo reads the ``<mujoco><compiler .../></mujoco>`` element inside the shipped URDFs (other
URDF parsers ignore it). It bounds every body's mass and principal inertias from below by 1e-12
(``boundmass``, ``boundinertia``), because MuJoCo refuses the idealized bodies (thin rods with no
inertia about their own axis, the series variant's massless motor shafts). A user's URDF without
that element gets it added in memory (:func:`mujoco_urdf_text`).
"""

from __future__ import annotations

import numpy as np
from lxml import etree

from ..errors import BipedSlipError, DescriptionError

#: The compiler settings MuJoCo needs for a kneed-biped URDF (see the module docstring).
MUJOCO_COMPILER = {
    "angle": "radian",
    "discardvisual": "true",
    "fusestatic": "true",
    "boundmass": "1e-12",
    "boundinertia": "1e-12",
}


def mujoco_urdf_text(description) -> str:
    """The description's URDF as MuJoCo should read it: with a ``<mujoco><compiler/>``
    element (:data:`MUJOCO_COMPILER`) added if the file has none."""
    root = etree.parse(str(description.urdf_path)).getroot()
    if root.find("mujoco") is None:
        etree.SubElement(etree.SubElement(root, "mujoco"), "compiler", **MUJOCO_COMPILER)
    return etree.tostring(root, encoding="unicode")


def mujoco_model(biped):
    """(MjModel, qpos address, dof address) of each of ``biped``'s stance-model coordinates:
    the same URDF (rooted at the stance foot), gravity along -y, Pinocchio's armature.

    Raises
    ------
    DescriptionError : MuJoCo rejects the description (its message is kept).
    """
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a test dependency
        raise BipedSlipError(f"the MuJoCo check needs the mujoco package ({exc}): pip install mujoco") from None
    try:
        model = mujoco.MjModel.from_xml_string(mujoco_urdf_text(biped.description))
    except ValueError as exc:
        raise DescriptionError(f"{biped.description.urdf_path}: MuJoCo rejects it: {exc}") from None
    model.opt.gravity[:] = biped.model.gravity.linear
    dof = np.empty(biped.model.nv, int)
    qadr = np.empty(biped.model.nq, int)
    for jid in range(1, biped.model.njoints):
        name = biped.model.names[jid]
        mj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if mj < 0:
            raise DescriptionError(f"{biped.description.urdf_path}: MuJoCo has no joint {name!r}")
        dof[biped.model.joints[jid].idx_v] = model.jnt_dofadr[mj]
        qadr[biped.model.joints[jid].idx_q] = model.jnt_qposadr[mj]
    model.dof_armature[dof] = biped.model.armature
    return model, qadr, dof
