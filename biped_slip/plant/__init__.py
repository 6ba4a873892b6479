"""The controller as it runs on a robot: sampled at a fixed rate from measured states, driving a
plant (the world) that it does not model exactly.

* :mod:`biped_slip.plant.frames` - the two feet, the coordinates rooted at either, and the motor
  torques of one leg's labelling in the other's;
* :mod:`biped_slip.plant.own` - the project's own engine as a plant: the motors' torques held over
  each control period, the contact switches exact events of the physics in between;
* :mod:`biped_slip.plant.mujoco_world` - MuJoCo as the plant: an MJCF from the description (a
  planar root, foot spheres, a ground plane), its soft frictional contact;
* :mod:`biped_slip.plant.sampled` - the sampled controller (stance law, flight plan and tracking,
  switched by a contact estimate) and the tick loop that runs it on a plant;
* :mod:`biped_slip.plant.replay` - a saved run (continuous or sampled) rerun from its file;
* :mod:`biped_slip.plant.runs` - a sampled run from the robot's gait into a
  :class:`~biped_slip.running.result.Result`.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Measurement": ".frames",
    "OwnPlant": ".own",
    "MujocoPlant": ".mujoco_world",
    "MujocoOptions": ".mujoco_world",
    "run_sampled": ".runs",
    "replay": ".replay",
    "PLANTS": ".sampled",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
