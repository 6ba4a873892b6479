"""biped_slip: make multibody planar bipeds run like the spring-loaded inverted pendulum.

Reproduces and extends Dadashzadeh & Mahjoob, "Dynamics Synchronization of the Running of
Planar Biped Robots with SLIP Model in Stance Phase". What a user reaches for is here::

    import biped_slip as bs

    biped = bs.build_biped("parallel")                      # a robot from its URDF + SRDF
    gait = bs.find_periodic_gait(10.0, touchdown_angle=0.33)  # the SLIP's periodic gait
    step = bs.simulate_step(biped, gait)                     # the paper's synchronized step
    result = bs.run(biped, gait, steps=20)                   # running: many steps
    result.save("results/run/run.npz"); same = bs.load_result("results/run")

and it is imported when first used, so ``import biped_slip`` stays light. The modules:

* :mod:`biped_slip.robot.model`, :mod:`biped_slip.robot.description` - URDF/SRDF robots as Pinocchio models
* :mod:`biped_slip.template.slip`, :mod:`biped_slip.template.gait` - the SLIP template, periodic gaits, stability
* :mod:`biped_slip.robot.com_polar`, :mod:`biped_slip.control` - the control laws (any Pinocchio model)
* :mod:`biped_slip.sim` - the phase integrators; :mod:`biped_slip.running` - steps, runs, results
* :mod:`biped_slip.sweeps`, :mod:`biped_slip.studies.design` - sweeps (local or Dask) and studies
* :mod:`biped_slip.verification.symbolic`, :mod:`biped_slip.verification.crosscheck` - sympy and MuJoCo against Pinocchio
* :mod:`biped_slip.studies.paper`, :mod:`biped_slip.plots` - the paper's study and the figures
* :mod:`biped_slip.viz.meshcat` - meshcat playback (optional; not imported here)
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from ._lazy import lazy_exports
from .errors import BipedSlipError

try:  # one source for the version: the installed package's metadata (pyproject.toml)
    __version__ = _version("biped_slip")
except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
    __version__ = "0.0.0+unknown"

_EXPORTS = {
    # the robot
    "Biped": ".robot.model",
    "build_biped": ".robot.model",
    "ActuatorLimits": ".robot.records",
    # the template
    "SlipParams": ".template.slip",
    "PeriodicGait": ".template.gait",
    "find_periodic_gait": ".template.gait",
    # steps and runs
    "SimulationOptions": ".sim.options",
    "RunOptions": ".running.options",
    "StepState": ".running.state",
    "StepSummary": ".running.summary",
    "Result": ".running.result",
    "load_result": ".running.result",
    "simulate_step": ".running.single",
    "run": ".running.runs",
    "replay": ".plant.replay",
    "RobotGait": ".running.gait",
    "find_robot_gait": ".running.gait",
    # sweeps
    "CaseSpec": ".sweeps.cases",
    "grid": ".sweeps.cases",
    "run_sweep": ".sweeps.execute",
}
__all__ = ["BipedSlipError", "__version__", *sorted(_EXPORTS)]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
