"""Crash-safe recording: append-mode JSON Lines writers that flush as they go.

:func:`~roscert.loe.write_jsonl` writes a finished trace atomically; a *live* run needs the
opposite trade-off — every event on disk as soon as it happens, so that a recorder killed with
SIGKILL (or a machine losing power, with ``fsync_every``) loses at most the events after the last
flush. :class:`JsonlTraceWriter` appends one line per event in the same format (header line, then
:func:`~roscert.loe._jsonl.event_to_json` objects), each line written with a single ``write`` and
flushed at once (``flush_every=1``, the default) or per batch. :class:`JsonlAppender` is the same
machinery for any record kind (a header line, then one JSON object per record; e.g. the odometry
stream of ``roscert.ros``), optionally on a background thread so the recording thread does no I/O.

A crash can still cut the *last* line short (the kernel may have taken part of a write). A
complete line always ends with ``\\n``, so :func:`recover_jsonl` reads every complete line —
strictly, like :func:`~roscert.loe.iter_jsonl` — and reports a torn tail instead of failing on it
(:func:`complete_lines` is that split for any record kind).
"""

from __future__ import annotations

import io
import json
import os
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn, Protocol

from roscert._io import fsync_dir, read_input_bytes
from roscert.errors import InputError
from roscert.loe._core import Event, Trace
from roscert.loe._jsonl import _header_line, event_to_json, iter_jsonl_lines

__all__ = ["JsonlAppender", "JsonlTraceWriter", "RecoveredTrace", "complete_lines",
           "recover_jsonl"]


class Recovered(Protocol):
    """What a recover function reports about an existing file (see :func:`recover_jsonl`)."""

    @property
    def complete_bytes(self) -> int: ...

    @property
    def torn_bytes(self) -> int: ...


_STOP = object()  # background queue: close the writer
_FLUSH = object()  # background queue: flush, then set the event that follows


class JsonlAppender:
    """Append records to a JSON Lines file of one kind, crash-safely (module docstring).

    * ``path`` — created with ``header_line`` (one JSON object and ``\\n``) if it does not exist,
      or if ``replace`` (an existing file is then started afresh); otherwise it must be a file of
      this kind — ``recover(path)`` checks it strictly and says where its last complete line ends
      (a torn tail left by a crash is cut off first) — and records are appended after it;
    * ``encode(record)`` — the JSON value of one record's line;
    * ``flush_every`` — flush to the OS every N records (1: each record; what survives a
      SIGKILL);
    * ``fsync_every`` — also ``fsync`` every N records (``None``: only on :meth:`close`; what
      survives a power loss);
    * ``background`` — encode and write on a daemon thread of this writer (``roscert-jsonl``):
      :meth:`append` only enqueues, so a timing-critical caller does no I/O and no encoding. The
      thread writes what is queued and flushes whenever the queue runs empty (and every
      ``flush_every`` records), so a SIGKILL loses at most the records of the last moments still
      queued. An encoding error is then raised by the next :meth:`append`, :meth:`flush` or
      :meth:`close` (the records after it are not written).

    Thread-safe; a context manager. :attr:`written` counts records written to the file.
    """

    def __init__(self, path: str | os.PathLike[str], *, header_line: str,
                 encode: Callable[[Any], Any], recover: Callable[[Path], Recovered],
                 flush_every: int = 1, fsync_every: int | None = None, replace: bool = False,
                 background: bool = False) -> None:
        for name, v in (("flush_every", flush_every), ("fsync_every", fsync_every)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise InputError(f"{name} must be an integer >= 1, got {v!r}", field=name,
                                 allowed="integer >= 1 (records)")
        self.path = Path(path)
        self.flush_every = flush_every
        self.fsync_every = fsync_every
        self._encode = encode
        self._lock = threading.Lock()
        self._dumps = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False).encode
        self._unflushed = 0
        self._unsynced = 0
        self.written = 0
        self._error: BaseException | None = None
        created = replace or not self.path.exists()
        if not created:
            rec = recover(self.path)  # checks the header, finds the last complete line
            if rec.torn_bytes:
                with self.path.open("r+b") as fb:
                    fb.truncate(rec.complete_bytes)
            created = rec.complete_bytes == 0  # empty, or a header cut short: start afresh
        # binary + our own encoding: one os-level write per line when flushed per record
        self._f: io.BufferedWriter | None = open(  # noqa: SIM115 — closed in close()
            self.path, "wb" if created else "ab")
        if created:
            self._f.write(header_line.encode())
            self._f.flush()
            os.fsync(self._f.fileno())
            fsync_dir(self.path.parent)
        self._queue: queue.SimpleQueue[Any] | None = None
        self._thread: threading.Thread | None = None
        if background:
            self._queue = queue.SimpleQueue()
            self._thread = threading.Thread(target=self._drain, name="roscert-jsonl",
                                            daemon=True)
            self._thread.start()

    # -- writing ---------------------------------------------------------------------------------

    def append(self, record: Any) -> None:
        """Write one record (and flush/fsync as configured); with ``background``, enqueue it."""
        if self._error is not None:
            self._raise_error()
        q = self._queue
        if q is not None:
            if self._f is None:
                self._closed()
            q.put(record)
            return
        self._write_line((self._dumps(self._encode(record)) + "\n").encode(), flush_now=False)

    def _write_line(self, line: bytes, *, flush_now: bool) -> None:
        with self._lock:
            f = self._f
            if f is None:
                self._closed()
            f.write(line)
            self.written += 1
            self._unflushed += 1
            self._unsynced += 1
            if flush_now or self._unflushed >= self.flush_every:
                f.flush()
                self._unflushed = 0
            if self.fsync_every is not None and self._unsynced >= self.fsync_every:
                f.flush()
                os.fsync(f.fileno())
                self._unsynced = 0

    def _closed(self) -> NoReturn:
        raise InputError(f"{self.path}: the writer is closed", field="writer",
                         allowed="an open writer")

    def _raise_error(self) -> NoReturn:
        err = self._error
        assert err is not None
        if isinstance(err, InputError):
            raise InputError(str(err), field=err.field, allowed=err.allowed) from err
        raise InputError(f"{self.path}: background write failed: {err!r}", field="writer",
                         allowed="records the encoder accepts") from err

    def _drain(self) -> None:
        q = self._queue
        assert q is not None
        while True:
            item = q.get()
            if item is _STOP:
                return
            if item is _FLUSH:
                self._flush_file(sync=False)
                q.get().set()  # the threading.Event that follows
                continue
            if self._error is not None:
                continue  # after a failure nothing more is written (the file stays a prefix)
            try:
                line = (self._dumps(self._encode(item)) + "\n").encode()
                self._write_line(line, flush_now=q.empty())
            except BaseException as exc:  # noqa: BLE001 — reported to the caller
                self._error = exc
                self._flush_file(sync=False)

    def _flush_file(self, *, sync: bool) -> None:
        with self._lock:
            if self._f is not None:
                self._f.flush()
                self._unflushed = 0
                if sync:
                    os.fsync(self._f.fileno())
                    self._unsynced = 0

    def flush(self, *, sync: bool = True) -> None:
        """Flush buffered lines (with ``background``: everything appended so far) and ``fsync``
        them unless ``sync=False``."""
        q, t = self._queue, self._thread
        if q is not None and t is not None and t.is_alive():
            done = threading.Event()
            q.put(_FLUSH)
            q.put(done)
            done.wait()
        self._flush_file(sync=sync)
        if self._error is not None:
            self._raise_error()

    def close(self) -> None:
        """Write what is queued, flush, ``fsync`` and close; idempotent."""
        q, t = self._queue, self._thread
        if q is not None and t is not None and t.is_alive():
            q.put(_STOP)
            t.join()
        with self._lock:
            f, self._f = self._f, None
        if f is not None:
            f.flush()
            os.fsync(f.fileno())
            f.close()
            if self._error is not None:
                self._raise_error()

    def __enter__(self) -> JsonlAppender:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class JsonlTraceWriter(JsonlAppender):
    """Append events to a JSON Lines trace file as they are recorded (module docstring).

    * ``path`` — created with the header line if it does not exist (or if ``replace``); if it
      exists it must be a trace file (its header is checked) and events are appended after its
      last complete line (a torn tail left by a crash is cut off first);
    * ``flush_every`` — flush to the OS every N events (1: each event; what survives a SIGKILL);
    * ``fsync_every`` — also ``fsync`` every N events (``None``: only on :meth:`close`; what
      survives a power loss);
    * ``background`` — write on the writer's own thread (:class:`JsonlAppender`).

    Thread-safe. Usable as a :class:`~roscert.ros.TraceRecorder` listener (``writer.on_event``)
    and as a context manager. Writing a payload without a codec raises
    :class:`~roscert.errors.InputError` before anything of that event is written.
    """

    def __init__(self, path: str | os.PathLike[str], *, flush_every: int = 1,
                 fsync_every: int | None = None, replace: bool = False,
                 background: bool = False) -> None:
        super().__init__(path, header_line=_header_line(), encode=event_to_json,
                         recover=recover_jsonl, flush_every=flush_every,
                         fsync_every=fsync_every, replace=replace, background=background)

    def write(self, event: Event) -> None:
        """Append one event (and flush/fsync as configured)."""
        self.append(event)

    def on_event(self, event: Event, key: Any = None) -> None:
        """:class:`~roscert.ros.TraceRecorder` listener signature ``fn(event, key)``."""
        self.append(event)

    def __enter__(self) -> JsonlTraceWriter:
        return self


@dataclass(frozen=True)
class RecoveredTrace:
    """What :func:`recover_jsonl` found: the ``trace`` of every complete event line, the number of
    ``events``, ``complete_bytes`` (length of the file up to its last complete line) and
    ``torn_bytes`` (length of a final line cut short by a crash; 0 if none)."""

    trace: Trace
    events: int
    complete_bytes: int
    torn_bytes: int


def complete_lines(path: str | os.PathLike[str], header_line: str, what: str) -> tuple[bytes, int]:
    """The bytes of ``path`` up to and including its last complete line, and the length of the
    torn tail after it (0 if none). A file whose first line is not even the beginning of
    ``header_line`` is an :class:`~roscert.errors.InputError` (``what`` names the kind, e.g.
    ``"trace"``); the complete lines are left to the caller to parse strictly."""
    p = Path(path)
    data = read_input_bytes(p, field="path", allowed=f"a readable {what} file")
    cut = data.rfind(b"\n") + 1
    head = header_line.encode()
    if not cut and data and not head.startswith(data[:len(head)]):
        # not even the header line is complete, and what there is is not the start of one
        raise InputError(f"{p}: line 1 is not a {what} header", field="line 1: format",
                         allowed=f"a roscert.{what} file")
    return data[:cut], len(data) - cut


def recover_jsonl(path: str | os.PathLike[str]) -> RecoveredTrace:
    """Read a trace file that may have been cut short by a crash: every complete line is parsed
    as strictly as :func:`~roscert.loe.iter_jsonl` (a malformed complete line is still an
    :class:`~roscert.errors.InputError` naming the line); only an unterminated last line is set
    aside and counted in :attr:`RecoveredTrace.torn_bytes`."""
    data, torn = complete_lines(path, _header_line(), "trace")
    events = list(iter_jsonl_lines(io.BytesIO(data), str(Path(path)))) if data else []
    return RecoveredTrace(Trace(events), len(events), len(data), torn)
