"""biped_slip: make multibody planar bipeds run like the spring-loaded inverted pendulum.

Reproduces and extends Dadashzadeh & Mahjoob, "Dynamics Synchronization of the Running of
Planar Biped Robots with SLIP Model in Stance Phase". Modules:

* :mod:`biped_slip.model` - URDF/SRDF variants as Pinocchio stance and flight models
* :mod:`biped_slip.symbolic` - independent sympy derivation of the paper's equations
* :mod:`biped_slip.slip` and :mod:`biped_slip.gait` - the SLIP template, periodic gaits, stability
* :mod:`biped_slip.com_polar` and :mod:`biped_slip.synchronization` - the control law (any Pinocchio model)
* :mod:`biped_slip.simulation` - one running step, robot and SLIP side by side
* :mod:`biped_slip.study` and :mod:`biped_slip.plots` - the paper's study and figures
* :mod:`biped_slip.viz` - meshcat playback (optional; not imported here)
"""
from .errors import BipedSlipError

__version__ = "0.1.0"
__all__ = ["BipedSlipError", "__version__"]
