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
#: Columns a bar's line needs besides its label: the task's name (up to 12, "sensitivity:"), a 12-wide bar,
#: the count (up to 9, "1140/1140"), both times (7 each) and the 5 gaps between the 6 columns.
LABEL_SPARE = 52


class Progress:
    """Named tasks of one rich display; :meth:`task` gives each its callback."""

    def __init__(self, bar=None, label_width: int = 48) -> None:
        self._bar = bar
        self._tasks: dict[str, int] = {}
        self._width = label_width

    def task(self, name: str) -> Optional[Callback]:
        """The callback of task ``name`` (its bar appears at the first call); ``None`` when quiet."""
        if self._bar is None:
            return None

        def update(what: str, done: float, total: Optional[float]) -> None:
            # counts of items as n/N; a continuous quantity (simulated seconds) says itself in ``what``
            count = f"{done}/{'?' if total is None else total}" if isinstance(done, int) else ""
            w = self._width  # what the terminal leaves beside the bar and the times: a long name cannot squeeze them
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

    # the last item done goes last: a narrow terminal cuts it, not the counts
    console = Console(stderr=True)
    # a short bar: the label (a sweep case's parameters, a placement's nodes) gets the rest of the line
    with Bars(TextColumn("[bold]{task.description}"), BarColumn(bar_width=12), TextColumn("{task.fields[count]}"),
              TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[what]}", markup=False),
              console=console) as bar:
        # the label takes what is left (at least a word): a wider one made rich squeeze the times to "0:00:…"
        yield Progress(bar, label_width=max(12, console.width - LABEL_SPARE))


def simulated_seconds(bar: Optional[Callback]):
    """A run's ``progress(t, t_max)`` on ``bar`` (a :meth:`Progress.task`; ``None`` when quiet): the simulated
    time against the time limit, which is at most the run's span (a run ends when its energy has decayed),
    so the bar's remaining time is an upper bound."""
    if bar is None:
        return None
    return lambda t, t_max: bar(f"{t:.3g} of at most {t_max:g} s simulated", t, t_max)
