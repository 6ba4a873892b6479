"""Progress of long work on stderr: one bar (tqdm), shown only where someone watches.

Every long call of the toolkit (a run's steps, a study's cases, a sweep's rows, a GIF's frames)
takes ``progress`` (a bool, default False in the library; the command line passes True unless
``--quiet``). A bar is drawn only when ``progress`` is on *and* stderr is a terminal, so a test, a
pipe or a log file never receives control characters, and a bar never touches stdout (where
``--json`` prints).
"""

from __future__ import annotations

import sys
from contextlib import contextmanager


class _Silent:
    """A bar that shows nothing (the same methods as tqdm's, doing nothing)."""

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, text: str) -> None:
        pass

    def set_description_str(self, text: str) -> None:
        pass


def shown(progress: bool) -> bool:
    """Whether a bar is drawn: ``progress`` asked for and stderr a terminal."""
    return bool(progress) and sys.stderr.isatty()


@contextmanager
def progress_bar(total: int | None, what: str, progress: bool = False, unit: str = "step"):
    """A progress bar of ``total`` units (None: unknown) named ``what``; a silent one unless
    :func:`shown`. Use it as ``with progress_bar(n, "run", progress) as bar: ... bar.update()``."""
    if not shown(progress):
        yield _Silent()
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=what, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True) as bar:
        yield bar
