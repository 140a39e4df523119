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
        self._console: Any = None
        self._text: Any = None
        self._count: Any = None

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
            from rich.table import Column

            console = Console(file=self._stream, force_terminal=True)
            self._console = console

            def fixed(width: int) -> Column:
                return Column(no_wrap=True, min_width=width)

            # On a narrow terminal rich shrinks every column, numbers included ("411/50…"):
            # the counts and times keep their width and the description gives way instead.
            self._text = TextColumn("[bold]{task.description}", table_column=Column(
                no_wrap=True, overflow="ellipsis"))
            self._count = MofNCompleteColumn(table_column=fixed(3))
            self._bar = RichProgress(self._text, BarColumn(table_column=Column(min_width=3)),
                                     self._count, TextColumn(self._unit, table_column=fixed(
                                         len(self._unit))),
                                     TimeElapsedColumn(table_column=fixed(7)),
                                     TextColumn("ETA", table_column=fixed(3)),
                                     TimeRemainingColumn(table_column=fixed(7)), console=console,
                                     transient=False)
            self._fit()
            self._bar.__enter__()
            self._task = self._bar.add_task(self.description, total=self.total)
        return self

    def _fit(self) -> None:
        """Widths for the current total: the count column fits ``total/total``, the description
        what is left of the terminal's width after the fixed columns and a short bar."""
        digits = len(str(self.total)) if self.total is not None else 6
        count = 2 * digits + 1
        self._count.get_table_column().min_width = count
        fixed = count + len(self._unit) + 7 + 3 + 7 + 6 + 10  # columns, separators, bar
        self._text.get_table_column().max_width = max(8, self._console.width - fixed)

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
            self._fit()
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
