"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def write_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and durably.

    The bytes go to a temporary file in the same directory (so ``os.replace`` is a rename within
    one file system), are flushed and ``fsync``-ed, then renamed over ``path``; the directory is
    ``fsync``-ed too so the rename survives a crash. On any error the temporary file is removed.
    A new file gets mode ``0o644``; a replaced file keeps its mode.
    """
    target = Path(path)
    try:
        mode = target.stat().st_mode & 0o777  # replacing a file keeps its permissions
    except FileNotFoundError:
        mode = 0o644  # mkstemp's 0o600 would hide a report from its readers
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_dir(target.parent)
    return target


def _fsync_dir(directory: Path) -> None:
    # Not every platform lets a directory be opened for fsync; the rename is atomic regardless.
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)
