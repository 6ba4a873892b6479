"""Sweeps: many cases, one row each, on two cores or on a Dask cluster, stored in Parquet.

A sweep is a list of :class:`CaseSpec` (frozen, serializable: every field a number or a string),
usually the grid of :func:`grid` over parameters such as the gear ratio and the speed. Each case
is one synchronized step of the robot (or its dynamic extension for series springs, or a run of
N steps), and gives one row (:func:`evaluate_case`): the inputs, the end event, peak abs(u) and
peak abs(power) per motor, positive motor work, the mechanical cost of transport, the
synchronization error and the wall time. A case that fails (no SLIP gait, an event ends the
stance) is a row with its reason, never a crashed sweep.

:func:`run_sweep` executes the cases on local processes (each worker builds a model and a gait
once and keeps them for the cases that need the same ones) or, given a scheduler address, on a
Dask ``distributed`` cluster: the same function on the same specs, so the rows are equal bit for
bit. Rows go to one Parquet file (pandas / pyarrow; the package version and the command in its
metadata) as they arrive, so a sweep that dies loses no finished row, and a rerun into the same
file computes only the cases that are missing. A sweep holds its file for its whole run
(``filelock``), so two sweeps into one file never lose each other's rows: the second waits
(``lock_timeout``) or refuses, naming the holder.

* :mod:`~biped_slip.sweeps.cases` - :class:`CaseSpec`, :data:`PARAMETERS`, :func:`grid`
* :mod:`~biped_slip.sweeps.evaluate` - one case, one row (:func:`evaluate_case`)
* :mod:`~biped_slip.sweeps.storage` - the Parquet file and its lock
* :mod:`~biped_slip.sweeps.execute` - :func:`run_sweep` on local processes or a Dask cluster

The names below are imported when first used.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "SweepError": "..errors",
    "CONTROLLERS": ".cases",
    "PARAMETERS": ".cases",
    "CaseSpec": ".cases",
    "grid": ".cases",
    "parse_param": ".cases",
    "COLUMNS": ".evaluate",
    "PER_MOTOR": ".evaluate",
    "evaluate_case": ".evaluate",
    "motor_values": ".evaluate",
    "SweepReport": ".execute",
    "run_sweep": ".execute",
    "read_rows": ".storage",
    "write_rows": ".storage",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
