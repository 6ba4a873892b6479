"""Where results are written: a folder that receives a command's files all at once, or not at all.

A command (a run, the paper's study) writes its files into a staging folder beside its output
folder (:func:`staged`); only when every file is written do they replace that folder's files, and
its own files from an earlier call that this one did not write again (a failed run's stale
figures) are removed. An error before that (bad input, a crash, a full disk) leaves the output
folder as it was. Other files in the folder are never touched.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import OutputError


def check_folder(out) -> Path:
    """``out`` as a folder one can write into (created if missing); an OutputError naming it and
    the reason otherwise (a file in its place, no permission, a read-only file system)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"cannot write into {out}: it is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".biped_slip_probe."):
            pass
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    return out


@contextmanager
def staged(out, ours: tuple[str, ...]):
    """A staging folder for the files of ``out`` (yielded): on a clean exit its files and folders
    move into ``out``, replacing those of the same name, and ``out``'s files matching the glob
    patterns ``ours`` that were not written again are removed; on an error ``out`` is unchanged."""
    out = check_folder(out)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging.", dir=out.parent))
    except OSError as exc:
        raise OutputError(f"cannot write beside {out}: {exc.strerror or exc}") from None
    try:
        yield tmp
        written = {p.name for p in tmp.iterdir()}
        try:
            for pattern in ours:
                for stale in out.glob(pattern):
                    if stale.name not in written and stale.is_file():
                        stale.unlink()
            for item in tmp.iterdir():
                target = out / item.name
                if target.is_dir() and not target.is_symlink():
                    shutil.rmtree(target)
                os.replace(item, target)
        except OSError as exc:
            raise OutputError(f"cannot move the results into {out}: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
