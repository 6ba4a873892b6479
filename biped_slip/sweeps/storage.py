"""A sweep's file: its rows in one Parquet table, written atomically, and the lock that guards it.

Two sweeps into one file would each read it, compute their cases and write their own rows over the
other's. So a sweep holds ``<file>.lock`` (``filelock``: an OS lock, released if the process dies)
from reading the file to its last write; who holds it (process, host, command, since when) is in
``<file>.lock.holder`` so that a second sweep can name it. The second sweep waits up to its
``lock_timeout`` for the file, then refuses.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from dataclasses import fields
from pathlib import Path

from ..errors import OutputError, SweepError
from ..outputs import check_folder
from .cases import PARAMETERS, CaseSpec
from .evaluate import COLUMNS, PER_MOTOR


def _frame(rows):
    import pandas as pd

    # the case's fields, what identifies the row, every robot's per-motor columns, the results
    head = [f.name for f in fields(CaseSpec)] + ["key", "end", "reason", "motors"]
    tail = [c for c in COLUMNS if c not in head]
    prefixes = tuple(f"{w}_" for w in PER_MOTOR)
    motor_columns = list(dict.fromkeys(k for row in rows for k in row if k.startswith(prefixes) and k not in head))
    return pd.DataFrame(rows, columns=head + motor_columns + tail)


def read_rows(path) -> list[dict]:
    """The rows already in a sweep's Parquet file (empty if there is none)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        return []
    try:
        rows = pd.read_parquet(path).to_dict("records")
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types on a broken file
        raise OutputError(f"{path} is not a readable sweep file ({type(exc).__name__}: {exc}); move it away") from None
    # a file from before a field existed (model_error, motors): its rows had the field's default
    defaults_ = {f.name: f.default for f in fields(CaseSpec)}
    out = []
    for row in rows:
        row = {**{k: v for k, v in defaults_.items() if k not in row}, **row}
        if not row.get("motors"):  # before the motors column: the kneed biped's three motors
            row["motors"] = ",".join(m for m in ("hip", "stance_knee", "swing_knee") if f"peak_torque_{m}" in row)
        out.append(row)
    return out


def write_rows(path, rows, command: str = "") -> Path:
    """Write all rows to ``path`` atomically (a temporary file of this process renamed over it),
    with the package version, the command and the units in the Parquet metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .. import __version__

    path = Path(path)
    table = pa.Table.from_pandas(_frame(rows), preserve_index=False)
    units = {**PARAMETERS, **COLUMNS}
    units.update({c: PER_MOTOR[w] for c in table.column_names for w in PER_MOTOR if c.startswith(f"{w}_")})
    meta = dict(table.schema.metadata or {})
    meta.update(
        {
            b"biped_slip_version": __version__.encode(),
            b"biped_slip_command": command.encode(),
            b"biped_slip_units": json.dumps(units).encode(),
        }
    )
    table = table.replace_schema_metadata(meta)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def check_sweep_file(path) -> Path:
    """``path`` as a sweep file one can write (a file, not a folder, in a folder one can write
    into); an OutputError naming it and the reason otherwise. Checked before any case runs."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"--out {path}: a folder; a sweep writes one Parquet file (e.g. {path / 'sweep.parquet'})")
    check_folder(path.parent)
    return path


def _holder_path(path: Path) -> Path:
    return path.with_name(path.name + ".lock.holder")


@contextlib.contextmanager
def locked(path, command: str = "", timeout: float = 0.0):
    """Hold the sweep file ``path`` for this process: wait at most ``timeout`` [s] (0: not at all)
    for another sweep to release it, then raise a :class:`~biped_slip.errors.SweepError` naming the
    file and its holder."""
    from filelock import FileLock, Timeout

    path = Path(path)
    check_sweep_file(path)
    lock = FileLock(str(path) + ".lock", timeout=timeout)
    try:
        lock.acquire()
    except Timeout:
        holder = "another process"
        try:
            h = json.loads(_holder_path(path).read_text())
            holder = f"pid {h['pid']} on {h['host']} since {h['since']} ({h['command'] or 'no command recorded'})"
        except (OSError, ValueError, KeyError):
            pass
        raise SweepError(
            f"{path} is being written by another sweep: {holder}; wait for it to finish, give another --out, "
            f"or --lock-timeout SECONDS to wait for it (waited {timeout:g} s)"
        ) from None
    except OSError as exc:
        raise OutputError(f"cannot lock {path}: {exc.strerror or exc}") from None
    holder = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "command": command,
        "since": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    try:
        _holder_path(path).write_text(json.dumps(holder))
        yield path
    finally:
        with contextlib.suppress(OSError):
            _holder_path(path).unlink()
        lock.release()
