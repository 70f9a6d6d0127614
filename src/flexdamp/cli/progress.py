"""The one progress display of the command line: a rich bar per task on stderr.

The layers below report progress through a plain callback ``progress(description, done,
total)`` (``total`` may be ``None`` when unknown); :func:`progress_bars` turns each named
task into such a callback, so every command shows progress the same way.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Callable, Iterator, Optional

__all__ = ["Progress", "progress_bars", "on_terminal", "simulated_seconds"]

Callback = Callable[[str, int, Optional[int]], None]
#: Columns of a bar's line besides its task's name, count and label: the 12-wide bar, both times (7 each) and
#: the 5 gaps between the 6 columns.
FIXED_COLUMNS = 31


class Progress:
    """Named tasks of one rich display; :meth:`task` gives each its callback.

    Each label is cut to what the terminal's ``width`` leaves beside the widest task name and count of the
    display (a count's width taken at its total), so rich never squeezes the counts or the times."""

    def __init__(self, bar=None, width: int = 100) -> None:
        self._bar = bar
        self._tasks: dict[str, int] = {}
        self._width = width
        self._name_w = 0
        self._count_w = 0

    def task(self, name: str) -> Optional[Callback]:
        """The callback of task ``name`` (its bar appears at the first call); ``None`` when quiet."""
        if self._bar is None:
            return None
        self._name_w = max(self._name_w, len(name) + 1)

        def update(what: str, done: float, total: Optional[float]) -> None:
            # counts of items as n/N; a continuous quantity (simulated seconds) says itself in ``what``
            count = f"{done}/{'?' if total is None else total}" if isinstance(done, int) else ""
            if count:  # as wide as it will get: the total's digits twice, or a few more for an unknown total
                self._count_w = max(self._count_w, len(count), 2 * len(str(total)) + 1 if total else len(count) + 2)
            w = max(12, self._width - FIXED_COLUMNS - self._name_w - self._count_w)
            what = what if len(what) <= w else what[: w - 1] + "…"
            if name not in self._tasks:
                self._tasks[name] = self._bar.add_task(f"{name}:", total=total, what="", count=count)
            self._bar.update(self._tasks[name], completed=done, total=total, what=what, count=count)

        return update


def on_terminal() -> bool:
    """Whether stdout and stderr are both terminals (else only results are printed)."""
    return sys.stdout.isatty() and sys.stderr.isatty()


@contextmanager
def progress_bars(quiet: bool = False) -> Iterator[Progress]:
    """A :class:`Progress` whose tasks draw rich bars on stderr (none when ``quiet``, or when stdout
    or stderr is not a terminal: then only results are printed)."""
    if quiet or not on_terminal():
        yield Progress()
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress as Bars, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    # the last item done goes last: a narrow terminal cuts it (Progress), not the counts or the times
    console = Console(stderr=True)
    # a short bar: the label (a sweep case's parameters, a placement's nodes) gets the rest of the line
    with Bars(TextColumn("[bold]{task.description}"), BarColumn(bar_width=12), TextColumn("{task.fields[count]}"),
              TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[what]}", markup=False),
              console=console) as bar:
        yield Progress(bar, width=console.width)


def simulated_seconds(bar: Optional[Callback]):
    """A run's ``progress(t, t_max)`` on ``bar`` (a :meth:`Progress.task`; ``None`` when quiet): the simulated
    time against the time limit, which bounds the run's span (a run ends earlier when its energy has
    decayed), so the bar's remaining time is an upper bound."""
    if bar is None:
        return None
    return lambda t, t_max: bar(f"{t:.3g} of at most {t_max:g} s simulated", t, t_max)
