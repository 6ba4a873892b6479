"""Running a sweep: its cases on local processes or a Dask cluster, its rows into its file as they come."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

from .. import defaults
from ..errors import SweepError
from ..parallel import process_pool, worker_count
from ..progress import progress_bar
from .evaluate import evaluate_case, evaluate_chunk
from .storage import locked, read_rows, write_rows


@dataclass
class SweepReport:
    """What a sweep did: its file, how many cases it has, computed now, found done, failed, and
    the wall time [s]."""

    out: str
    cases: int
    computed: int
    skipped: int
    failed: int
    seconds: float

    def to_dict(self) -> dict:
        return asdict(self)


def run_sweep(
    cases,
    out,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    command: str = "",
    flush_every: float = 2.0,
    lock_timeout: float = defaults.SWEEP_LOCK_TIMEOUT,
    scheduler_timeout: float = defaults.SCHEDULER_TIMEOUT,
) -> SweepReport:
    """Evaluate ``cases`` into the Parquet file ``out``, skipping the cases already there.

    workers : local processes (default: all cores; 1 runs here). scheduler : a Dask scheduler
    address (``tcp://host:port``) to send the cases to instead, reached within
    ``scheduler_timeout`` [s]. Rows are written as they arrive (at most every ``flush_every``
    seconds), so an interrupted sweep keeps every finished row. The file is held for the whole
    sweep; another sweep holding it is waited for ``lock_timeout`` [s] (0: refused at once).

    Raises
    ------
    SweepError : another sweep holds ``out``, the scheduler cannot be reached, a worker died.
    """
    cases = list(cases)
    if scheduler is None:
        workers = worker_count(workers)
    t0 = time.perf_counter()
    with locked(out, command, lock_timeout):
        rows = read_rows(out)
        done = {r["key"] for r in rows}
        todo = [c for c in cases if c.key() not in done]
        failed = _execute(cases, todo, rows, out, workers, scheduler, progress, command, flush_every, scheduler_timeout)
    return SweepReport(str(out), len(cases), len(todo), len(cases) - len(todo), failed, time.perf_counter() - t0)


def _execute(cases, todo, rows, out, workers, scheduler, progress, command, flush_every, scheduler_timeout) -> int:
    """Compute ``todo`` into ``rows`` (written to ``out`` as they come); returns how many failed."""
    failed = 0
    last = time.perf_counter()
    with progress_bar(len(todo), "sweep", progress, "case") as bar:

        def collect(row):
            nonlocal failed, last
            rows.append(row)
            failed += row["end"] == "error" or bool(row["reason"])
            bar.update(1)
            if time.perf_counter() - last >= flush_every:
                write_rows(out, rows, command)
                last = time.perf_counter()

        try:
            if scheduler is not None:
                _on_cluster(todo, scheduler, scheduler_timeout, collect)
            elif workers <= 1 or len(todo) <= 1:
                for spec in todo:
                    collect(evaluate_case(spec))
            else:
                _on_processes(todo, workers, rows, out, collect)
        finally:
            if rows:
                order = {c.key(): i for i, c in enumerate(cases)}
                rows.sort(key=lambda r: order.get(r["key"], -1))
                write_rows(out, rows, command)
    return failed


def _on_cluster(todo, scheduler: str, timeout: float, collect) -> None:
    """The cases on a Dask cluster, in chunks (a cluster's scheduling costs milliseconds per task,
    as much as a single-step case takes; four chunks per worker thread keep the load even)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError(
            "a sweep on a Dask cluster (--scheduler) needs the dask extra: pip install 'biped_slip[dask]'"
        ) from None
    try:
        client = Client(scheduler, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SweepError(f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s ({reason})") from None
    with client:
        threads = max(1, sum(client.nthreads().values()))
        size = max(1, len(todo) // (4 * threads))
        chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
        for future in as_completed(client.map(evaluate_chunk, chunks, pure=False)):
            for row in future.result():
                collect(row)


def _on_processes(todo, workers: int, rows, out, collect) -> None:
    """The cases on local processes, one case per task: a row is stored as soon as it is done, and
    each worker keeps the models and gaits it built for the cases that follow."""
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    with process_pool(workers) as pool:
        futures = [pool.submit(evaluate_case, spec) for spec in todo]
        try:
            for future in as_completed(futures):
                collect(future.result())
        except BrokenProcessPool:
            for future in futures:  # the rows finished before the death are kept
                if future.done() and not future.exception():
                    row = future.result()
                    if row not in rows:
                        rows.append(row)
            raise SweepError(
                f"a worker process died; the {len(rows)} finished rows are in {out}: "
                "run the same sweep again to compute the rest"
            ) from None
