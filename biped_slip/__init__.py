"""biped_slip: make multibody planar bipeds run like the spring-loaded inverted pendulum.

Reproduces and extends Dadashzadeh & Mahjoob, "Dynamics Synchronization of the Running of
Planar Biped Robots with SLIP Model in Stance Phase". Modules:

* :mod:`biped_slip.model` - URDF/SRDF variants as Pinocchio stance and flight models
* :mod:`biped_slip.symbolic` - independent sympy derivation of the paper's equations
* :mod:`biped_slip.slip` and :mod:`biped_slip.gait` - the SLIP template, periodic gaits, stability
* :mod:`biped_slip.com_polar` and :mod:`biped_slip.control` - the control laws (any Pinocchio model)
* :mod:`biped_slip.sim` - the engine: one step, the series robot, running many steps
* :mod:`biped_slip.sweeps` and :mod:`biped_slip.design_studies` - sweeps (local or Dask) and studies
* :mod:`biped_slip.crosscheck` - Pinocchio against sympy and MuJoCo
* :mod:`biped_slip.study` and :mod:`biped_slip.plots` - the paper's study and figures
* :mod:`biped_slip.viz` - meshcat playback (optional; not imported here)
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from .errors import BipedSlipError

try:  # one source for the version: the installed package's metadata (pyproject.toml)
    __version__ = _version("biped_slip")
except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
    __version__ = "0.0.0+unknown"
__all__ = ["BipedSlipError", "__version__"]
