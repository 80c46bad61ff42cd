"""One small terminal progress bar (rich, on stderr), quiet when nobody is watching.

:func:`progress_bar` returns a :class:`ProgressBar`; it draws a transient rich bar on
``sys.stderr`` only when that stream is a terminal and the bar is enabled, otherwise every
method does nothing.  rich is imported only when a bar is actually drawn.

``bar.update(done, total=None)`` has the ``progress(done, total)`` signature of the
library's callbacks (:func:`prfplan.sim.simulate` passes ``(t, t_max)``,
:func:`prfplan.plotting.write_animation` passes ``(frames done, frames)``), so
``progress=bar.update`` can be handed over directly.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Any

__all__ = ["ProgressBar", "progress_bar"]


class ProgressBar:
    """A rich progress bar on stderr, or nothing (see the module doc).

    ``description``: the label; ``total``: the amount of work (any unit; ``None``: set by
    the first :meth:`update` with a ``total``); ``enabled``: ``False`` draws nothing.
    Use as a context manager or call :meth:`close`.
    """

    def __init__(self, description: str, total: float | None = None, *,
                 enabled: bool = True) -> None:
        self.description = description
        self.total = total
        self._bar: Any = None
        self._task: Any = None
        stream = sys.stderr
        if not enabled or stream is None or not stream.isatty():
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        counts = MofNCompleteColumn() if isinstance(total, int) else TextColumn(
            "{task.percentage:>3.0f}%")
        self._bar = Progress(TextColumn("{task.description}"), BarColumn(), counts,
                             TimeRemainingColumn(), console=Console(file=stream),
                             transient=True)
        self._bar.start()
        self._task = self._bar.add_task(description, total=total)

    @property
    def active(self) -> bool:
        """True while a bar is drawn on the terminal."""
        return self._bar is not None

    def update(self, done: float, total: float | None = None,
               description: str | None = None) -> None:
        """Set the work done (and, when given, the total and a new label)."""
        if total is not None:
            self.total = total
        if description is not None:
            self.description = description
        if self._bar is not None:
            self._bar.update(self._task, completed=done, total=self.total,
                             description=self.description)

    def close(self) -> None:
        """Remove the bar (idempotent)."""
        if self._bar is not None:
            self._bar.stop()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def progress_bar(description: str, total: float | None = None, *,
                 enabled: bool = True) -> ProgressBar:
    """A :class:`ProgressBar` (drawn only on a terminal and when ``enabled``)."""
    return ProgressBar(description, total, enabled=enabled)
