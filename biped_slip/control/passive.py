"""The motors-off law: the robot moves under gravity and its springs alone (u = 0)."""
from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin


class MotorsOff:
    """A :class:`~biped_slip.control.ControlLaw` with zero motor torque: qdd = ABA(q, v, tau_springs).

    ``com_acceleration`` is computed on demand (one more Pinocchio pass), ``condition`` is 1.
    """

    condition = 1.0

    def __init__(self, model: pin.Model, passive_torque: Callable | None, n_motors: int = 3):
        self.model, self.data = model, model.createData()
        self.passive = passive_torque
        self.u = np.zeros(n_motors)
        self._state = None
        self.qdd = np.zeros(model.nv)

    def __call__(self, q, v, t: float = 0.0) -> np.ndarray:
        tau = np.zeros(self.model.nv) if self.passive is None else self.passive(q)
        self.qdd = pin.aba(self.model, self.data, q, v, tau).copy()
        self._state = (q, v)
        return self.qdd

    @property
    def com_acceleration(self) -> np.ndarray:
        q, v = self._state
        pin.centerOfMass(self.model, self.data, q, v, self.qdd)
        return np.array(self.data.acom[0][:2])
