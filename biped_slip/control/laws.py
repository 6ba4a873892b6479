"""The synchronization laws built for a robot: the paper's law or its QP, with the robot's motor
limits and, for a robot with a torso, its torso task (one factory, above both laws)."""

from __future__ import annotations

import numpy as np

from ..template.slip import SlipParams
from .pinv import SynchronizationLaw, SyncTerms
from .qp import QPSynchronizationLaw
from .torso import TorsoLawTask


def biped_law(biped, slip: SlipParams, qp: bool = False, **kwargs) -> SynchronizationLaw:
    """The law for a :class:`~biped_slip.robot.model.Biped` in stance (stance foot A at the origin), with
    the robot's motor limits (``limits=None`` in ``kwargs``: none); ``qp``: the
    :class:`~biped_slip.control.qp.QPSynchronizationLaw`. ``kwargs`` go to the law (the feedback,
    the allocation, the QP's friction)."""
    kwargs.setdefault("limits", biped.motor_limits if biped.limited else None)
    torso = kwargs.pop("torso_task", None)
    if biped.torso_row is not None:
        kwargs["torso"] = TorsoLawTask(biped.torso_row, torso or biped.options.torso_task, biped.n_motors)
    if qp:
        return QPSynchronizationLaw(biped.model, biped.data, biped.B, biped.springs.torque, slip, **kwargs)
    return SynchronizationLaw(biped.model, biped.data, biped.B, biped.springs.torque, slip, **kwargs)


def biped_control(biped, q, v, slip: SlipParams, **kwargs) -> SyncTerms:
    """:func:`synchronizing_control` for a :class:`~biped_slip.robot.model.Biped` in stance (with its
    torso task, if it has a torso; no motor limits unless ``limits`` is given)."""
    kwargs.setdefault("limits", None)
    law = biped_law(biped, slip, **kwargs)
    law(np.asarray(q, float), np.asarray(v, float))
    return law.terms()
