"""Local worker processes, one way for every part that fans work out (maps, sweeps, studies).

The processes are forked where the platform allows (the parent's imported modules and built
models come along for free), spawned elsewhere.
"""

from __future__ import annotations

import contextlib
import os

from .errors import ParameterError


def worker_count(workers: int | None) -> int:
    """``workers`` (None: every core), checked to be >= 1."""
    if workers is None:
        return os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise ParameterError(f"workers = {workers!r}: it must be an integer >= 1")
    return workers


@contextlib.contextmanager
def process_pool(workers: int | None):
    """A ``ProcessPoolExecutor`` of ``workers`` processes (None: every core), or None when one
    worker is asked for (run in this process); shut down, pending work cancelled, on exit."""
    n = worker_count(workers)
    if n <= 1:
        yield None
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    pool = ProcessPoolExecutor(n, mp_context=ctx)
    try:
        yield pool
    finally:
        pool.shutdown(cancel_futures=True)


def pool_map(pool, fn, items, chunksize: int = 1, tick=None) -> list:
    """``fn`` over ``items`` in their order: on ``pool`` (a :func:`process_pool`), or in this
    process where it is None; ``tick()`` (if given) as each result arrives."""
    results = []
    for r in (fn(x) for x in items) if pool is None else pool.map(fn, items, chunksize=chunksize):
        results.append(r)
        if tick is not None:
            tick()
    return results
