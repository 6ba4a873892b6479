"""The world off the flat: the ground under the robot and the pushes it takes.

* :mod:`~biped_slip.terrain.ground` - :class:`Ground`, a piecewise-flat height profile (from a
  ``--ground`` spec, a seeded random profile or a JSON file)
* :mod:`~biped_slip.terrain.pushes` - :class:`Push`, a horizontal impulse on the hip at a time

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
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
