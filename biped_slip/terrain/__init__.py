"""Off the flat: the ground under the robot and the pushes it takes, and the policy that survives them.

* :mod:`~biped_slip.terrain.ground` - :class:`Ground`, a piecewise-flat height profile (from a
  ``--ground`` spec, a seeded random profile or a JSON file)
* :mod:`~biped_slip.terrain.pushes` - :class:`Push`, a horizontal impulse on the hip at a time
* :mod:`~biped_slip.terrain.policy` - :class:`TerrainPolicy`: the touchdown angle chosen at each
  take-off (deadbeat on the apex height) and the SLIP's energy regulated in each stance
* :mod:`~biped_slip.terrain.robustness` - ``biped-slip study robustness``: the largest single step
  survived
* :mod:`~biped_slip.terrain.random_study` - ``biped-slip study random-ground``: the largest random
  ground amplitude every seed's run survives

The names below are imported when first used.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Ground": ".ground",
    "FLAT": ".ground",
    "parse_ground": ".ground",
    "random_ground": ".ground",
    "load_ground": ".ground",
    "Push": ".pushes",
    "parse_pushes": ".pushes",
    "TerrainPolicy": ".policy",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
