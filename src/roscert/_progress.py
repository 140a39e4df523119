"""A progress bar with an ETA for commands that can run longer than a second (rich).

The bar goes to stderr and only when stderr is a terminal and the output is not machine-read
(``--json``); otherwise :func:`progress` returns a silent tracker with the same interface, so the
calling code does not branch::

    with progress(n, "campaign", json_output=args.json) as bar:
        for ...:
            bar.advance()
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import IO, Any


class Progress:
    """Counts completed units of a task of ``total`` units (``None``: unknown) and, when
    ``enabled``, shows a rich bar with the count, the elapsed time and the ETA."""

    def __init__(self, total: int | None, description: str, *, enabled: bool,
                 stream: IO[str] | None = None, unit: str = "") -> None:
        self.total = total
        self.description = description
        self.enabled = enabled
        self.completed = 0
        self._stream = stream if stream is not None else sys.stderr
        self._unit = unit
        self._bar: Any = None
        self._task: Any = None

    def __enter__(self) -> Progress:
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            console = Console(file=self._stream, force_terminal=True)
            self._bar = RichProgress(TextColumn("[bold]{task.description}"), BarColumn(),
                                     MofNCompleteColumn(), TextColumn(self._unit),
                                     TimeElapsedColumn(), TextColumn("ETA"),
                                     TimeRemainingColumn(), console=console, transient=False)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.description, total=self.total)
        return self

    def advance(self, n: int = 1) -> None:
        """``n`` more units are done."""
        self.completed += n
        if self._bar is not None:
            self._bar.update(self._task, completed=self.completed)

    def update(self, completed: int, total: int | None) -> None:
        """Set the count and the total outright (for tasks whose total grows as they run, such
        as a branch-and-bound that splits boxes)."""
        self.completed = completed
        self.total = total
        if self._bar is not None:
            self._bar.update(self._task, completed=completed, total=total)

    def describe(self, description: str) -> None:
        """Change the text in front of the bar (e.g. the sub-task now running)."""
        self.description = description
        if self._bar is not None:
            self._bar.update(self._task, description=description)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.__exit__(exc_type, exc, tb)
            self._bar = None


def progress(total: int | None, description: str, *, json_output: bool = False,
             stream: IO[str] | None = None, enabled: bool | None = None,
             unit: str = "") -> Progress:
    """A :class:`Progress` for ``total`` units; shown only when ``stream`` (default stderr) is a
    TTY and ``json_output`` is false, unless ``enabled`` forces the choice."""
    out = stream if stream is not None else sys.stderr
    if enabled is None:
        isatty = getattr(out, "isatty", None)
        enabled = bool(isatty and isatty()) and not json_output
    return Progress(total, description, enabled=enabled, stream=out, unit=unit)
