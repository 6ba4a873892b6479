"""Control laws the simulator runs, behind one protocol.

A law is any object with the :class:`ControlLaw` shape: called at a state (Pinocchio's q, v of
the model it controls, and the time), it returns the closed-loop accelerations and keeps, for
the events and the outputs, the motor torques, the CoM acceleration and a condition number of
its last evaluation (the names below but :class:`ControlLaw` are imported when first used). The simulator never looks inside a law, nor relies on kinematics a law has
left in a ``pinocchio.Data``: what an event needs, it computes with its own data or asks for
through these attributes.

* :mod:`biped_slip.control.pinv` - the paper's synchronization law, u = pinv(B') (C' - D^-1 C),
  with an optional PD on the synchronization error;
* :mod:`biped_slip.control.tracking` - computed torque that makes the shape follow a plan in flight;
  :mod:`biped_slip.control.orientation` - the orientation closure;
  :mod:`biped_slip.control.prediction` - what a plan predicts (feet, torques);
  :mod:`biped_slip.control.plans` - the quintic plans;
* :mod:`biped_slip.control.plant` - motors off, and a law's torques applied to another model.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .._lazy import lazy_exports


@runtime_checkable
class ControlLaw(Protocol):
    """What the simulator needs of a control law.

    ``law(q, v, t)`` returns qdd (nv,) [rad/s^2, m/s^2] for the Pinocchio state (q, v) at time
    ``t`` [s] from the phase's start. After a call, ``u`` (nu,) holds the motor (rotor-side)
    torques [N m], ``com_acceleration`` (2,) the CoM's planar acceleration [m/s^2] and
    ``condition`` a condition number of the law's input map (``inf`` where it is singular; 1.0
    for a law without one), all at that state.
    """

    def __call__(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray: ...

    @property
    def u(self) -> np.ndarray: ...

    @property
    def com_acceleration(self) -> np.ndarray: ...

    @property
    def condition(self) -> float: ...


_EXPORTS = {
    "SynchronizationLaw": ".pinv",
    "SyncTerms": ".pinv",
    "synchronizing_control": ".pinv",
    "biped_law": ".laws",
}
__all__ = ["ControlLaw", *sorted(_EXPORTS)]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
