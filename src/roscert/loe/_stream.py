"""Crash-safe trace recording: an append-mode JSON Lines writer that flushes as it goes.

:func:`~roscert.loe.write_jsonl` writes a finished trace atomically; a *live* run needs the
opposite trade-off — every event on disk as soon as it happens, so that a recorder killed with
SIGKILL (or a machine losing power, with ``fsync_every``) loses at most the events after the last
flush. :class:`JsonlTraceWriter` appends one line per event in the same format (header line, then
:func:`~roscert.loe._jsonl.event_to_json` objects), each line written with a single ``write`` and
flushed at once (``flush_every=1``, the default) or per batch.

A crash can still cut the *last* line short (the kernel may have taken part of a write). A
complete line always ends with ``\\n``, so :func:`recover_jsonl` reads every complete line —
strictly, like :func:`~roscert.loe.iter_jsonl` — and reports a torn tail instead of failing on it.
"""

from __future__ import annotations

import io
import json
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roscert._io import fsync_dir
from roscert.errors import InputError
from roscert.loe._core import Event, Trace
from roscert.loe._jsonl import _header_line, event_to_json, iter_jsonl_lines

__all__ = ["JsonlTraceWriter", "RecoveredTrace", "recover_jsonl"]

_HEADER_START = _header_line().encode()


class JsonlTraceWriter:
    """Append events to a JSON Lines trace file as they are recorded (module docstring).

    * ``path`` — created with the header line if it does not exist; if it exists it must be a
      trace file (its header is checked) and events are appended after its last complete line
      (a torn tail left by a crash is cut off first);
    * ``flush_every`` — flush to the OS every N events (1: each event; what survives a SIGKILL);
    * ``fsync_every`` — also ``fsync`` every N events (``None``: only on :meth:`close`; what
      survives a power loss).

    Thread-safe. Usable as a :class:`~roscert.ros.TraceRecorder` listener (``writer.on_event``)
    and as a context manager. Writing a payload without a codec raises
    :class:`~roscert.errors.InputError` before anything of that event is written.
    """

    def __init__(self, path: str | os.PathLike[str], *, flush_every: int = 1,
                 fsync_every: int | None = None) -> None:
        for name, v in (("flush_every", flush_every), ("fsync_every", fsync_every)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise InputError(f"{name} must be an integer >= 1, got {v!r}", field=name,
                                 allowed="integer >= 1 (events)")
        self.path = Path(path)
        self.flush_every = flush_every
        self.fsync_every = fsync_every
        self._lock = threading.Lock()
        self._dumps = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False).encode
        self._unflushed = 0
        self._unsynced = 0
        self.written = 0
        created = not self.path.exists()
        if not created:
            rec = recover_jsonl(self.path)  # checks the header, finds the last complete line
            if rec.torn_bytes:
                with self.path.open("r+b") as fb:
                    fb.truncate(rec.complete_bytes)
            created = rec.complete_bytes == 0  # empty, or a header cut short: start afresh
        # binary append + our own encoding: one os-level write per line when flushed per event
        self._f: io.BufferedWriter | None = open(self.path, "ab")  # noqa: SIM115 — closed in close()
        if created:
            self._f.write(_header_line().encode())
            self._f.flush()
            os.fsync(self._f.fileno())
            fsync_dir(self.path.parent)

    def write(self, event: Event) -> None:
        """Append one event (and flush/fsync as configured)."""
        line = (self._dumps(event_to_json(event)) + "\n").encode()
        with self._lock:
            f = self._f
            if f is None:
                raise InputError(f"{self.path}: the trace writer is closed", field="writer",
                                 allowed="an open JsonlTraceWriter")
            f.write(line)
            self.written += 1
            self._unflushed += 1
            self._unsynced += 1
            if self._unflushed >= self.flush_every:
                f.flush()
                self._unflushed = 0
            if self.fsync_every is not None and self._unsynced >= self.fsync_every:
                f.flush()
                os.fsync(f.fileno())
                self._unsynced = 0

    def on_event(self, event: Event, key: Any = None) -> None:
        """:class:`~roscert.ros.TraceRecorder` listener signature ``fn(event, key)``."""
        self.write(event)

    def flush(self, *, sync: bool = True) -> None:
        """Flush buffered lines (and ``fsync`` them unless ``sync=False``)."""
        with self._lock:
            if self._f is not None:
                self._f.flush()
                self._unflushed = 0
                if sync:
                    os.fsync(self._f.fileno())
                    self._unsynced = 0

    def close(self) -> None:
        """Flush, ``fsync`` and close; idempotent."""
        with self._lock:
            f, self._f = self._f, None
        if f is not None:
            f.flush()
            os.fsync(f.fileno())
            f.close()

    def __enter__(self) -> JsonlTraceWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class RecoveredTrace:
    """What :func:`recover_jsonl` found: the ``trace`` of every complete event line, the number of
    ``events``, ``complete_bytes`` (length of the file up to its last complete line) and
    ``torn_bytes`` (length of a final line cut short by a crash; 0 if none)."""

    trace: Trace
    events: int
    complete_bytes: int
    torn_bytes: int


def recover_jsonl(path: str | os.PathLike[str]) -> RecoveredTrace:
    """Read a trace file that may have been cut short by a crash: every complete line is parsed
    as strictly as :func:`~roscert.loe.iter_jsonl` (a malformed complete line is still an
    :class:`~roscert.errors.InputError` naming the line); only an unterminated last line is set
    aside and counted in :attr:`RecoveredTrace.torn_bytes`."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})", field="path",
                         allowed="a readable trace file") from None
    cut = data.rfind(b"\n") + 1
    if not cut and data and not _HEADER_START.startswith(data[:len(_HEADER_START)]):
        # not even the header line is complete, and what there is is not the start of one
        raise InputError(f"{p}: line 1 is not a trace header", field="line 1: format",
                         allowed="a roscert.trace file")
    events = list(iter_jsonl_lines(io.BytesIO(data[:cut]), str(p))) if cut else []
    return RecoveredTrace(Trace(events), len(events), cut, len(data) - cut)
