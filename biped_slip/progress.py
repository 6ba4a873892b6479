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

    def set_description_str(self, text: str) -> None:
        pass

    def write(self, text: str) -> None:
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


class Reporter:
    """What a long job tells its user: a line per finished part (:meth:`say`: on stderr, above the
    bar where one is drawn) and its progress (:meth:`tick`). ``quiet``: neither."""

    def __init__(self, bar=None, quiet: bool = False):
        self.bar = _Silent() if bar is None else bar
        self.quiet = quiet

    def say(self, line: str) -> None:
        if self.quiet:
            return
        if isinstance(self.bar, _Silent):
            print(line, file=sys.stderr, flush=True)
        else:
            self.bar.write(line)

    def tick(self, n: int = 1, stage: str | None = None) -> None:
        if stage is not None:
            self.bar.set_description_str(stage)
        self.bar.update(n)


@contextmanager
def reporting(total: int, what: str, quiet: bool = False, unit: str = "part"):
    """A :class:`Reporter` with a bar of ``total`` units (drawn where :func:`shown`)."""
    with progress_bar(total, what, not quiet, unit) as bar:
        yield Reporter(bar, quiet)
