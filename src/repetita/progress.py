"""Progress bars on stderr that never end part-filled.

rich redraws a bar in place on a terminal; on a pipe or a log file it prints
the bar once, when it stops. A run that ends before the bar's total (a
learning run stopped on divergence, IPOPT converging before its iteration
limit) would then leave a part-filled bar in the log, which reads as a run
that was cut off. :func:`stderr_progress` closes every bar at the count it
reached, so the last picture is a full bar with the final text.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["close_bars", "stderr_progress"]


def close_bars(progress) -> None:
    """Set every bar's total to the count it reached, so it is drawn full.

    Parameters
    ----------
    progress : rich.progress.Progress
        Its tasks are updated in place.
    """
    for task in progress.tasks:
        done = max(task.completed, 1)
        progress.update(task.id, total=done, completed=done)


@contextmanager
def stderr_progress(*columns, transient: bool = False) -> Iterator:
    """A started rich progress display on stderr, closed with :func:`close_bars`.

    Parameters
    ----------
    *columns : rich.progress.ProgressColumn
        The columns; default rich's (description, bar, percentage, time left).
    transient : bool
        Remove the bars when done (on a terminal).

    Yields
    ------
    rich.progress.Progress
        Add tasks and update them; on exit every bar is closed and the
        display stopped, also on an exception.
    """
    from rich.console import Console
    from rich.progress import Progress

    progress = Progress(*columns, console=Console(stderr=True), transient=transient)
    progress.start()
    try:
        yield progress
    finally:
        close_bars(progress)
        progress.stop()
