"""Durable file output shared by every writer (traces, bags, reports): a reader — or a run killed
with SIGKILL in the middle of writing — sees the previous file or the complete new one, never a
part of one.

* :func:`atomic_write_bytes` / :func:`atomic_write_text` — whole contents at once;
* :func:`atomic_writer` — a context manager yielding a file object to stream into;
* :func:`atomic_output_path` — for libraries that insist on writing a path themselves (rosbags,
  mcap): they write a temporary sibling path, which is renamed into place on success;
* :func:`output_dir` / :func:`check_output_path` — check (and create) where output goes before
  the work that produces it, as :class:`~roscert.errors.InputError` naming the option.

Input files are opened through :func:`open_input` / :func:`read_input_bytes` /
:func:`read_input_text`: every way a path given by a user (or written in a certificate) can fail
to be read — missing, unreadable, not a regular file (a directory, a FIFO, a device), a NUL
byte in the name, not UTF-8 — is one :class:`~roscert.errors.InputError` naming the option.

All write into the destination's directory (so the final ``os.replace``/``os.rename`` is a rename
within one file system), ``fsync`` the data before the rename and the directory after it. On any
error — including ``KeyboardInterrupt`` — the temporary file is removed and the destination is
untouched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, Literal, overload

from roscert.errors import InputError

__all__ = ["MAX_INPUT_BYTES", "atomic_output_path", "atomic_write_bytes", "atomic_write_text", "atomic_writer",
           "check_output_path", "fsync_dir", "open_input", "output_dir", "parse_toml",
           "read_input_bytes",
           "read_input_text"]


def _unreadable(path: str | os.PathLike[str], exc: Exception, field: str,
                allowed: str) -> InputError:
    if isinstance(exc, UnicodeDecodeError):
        why = f"not UTF-8 text (byte {exc.start})"
    elif isinstance(exc, OSError):
        why = f"cannot read ({exc.strerror or type(exc).__name__})"
    else:  # ValueError from the OS layer: a NUL byte in the name
        why = "cannot read (the path contains a NUL byte)"
    return InputError(f"{os.fspath(path)!r}: {why}", field=field, allowed=allowed)


MAX_INPUT_BYTES = 1 << 30
"""Largest file :func:`read_input_bytes` reads whole by default (1 GiB; a sparse file of a
terabyte is refused by its size, not read into memory)."""


def open_input(path: str | os.PathLike[str], *, field: str, allowed: str) -> IO[bytes]:
    """``path`` opened for binary reading; an :class:`InputError` naming ``field`` if it cannot
    be (``allowed`` says what it should be). Only a regular file is read: a FIFO would block
    the open, a device such as ``/dev/zero`` would never end. The file stays non-blocking
    (no effect on a regular file's data): a ``/proc`` file that would wait for data, such as
    ``/proc/kmsg``, fails its read instead of hanging."""
    try:
        # O_NONBLOCK: opening a FIFO without a writer returns at once, so it can be refused
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except (OSError, ValueError) as exc:
        raise _unreadable(path, exc, field, allowed) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(f"{os.fspath(path)!r}: not a regular file", field=field,
                             allowed=allowed)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_input_bytes(path: str | os.PathLike[str], *, field: str, allowed: str,
                     max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of ``path`` (as :func:`open_input`), at most ``max_bytes`` of them: a larger
    file (by its size, or by what a ``/proc`` file of size 0 yields) is an
    :class:`InputError`."""
    with open_input(path, field=field, allowed=allowed) as f:
        too_big = InputError(f"{os.fspath(path)!r}: larger than {max_bytes} bytes", field=field,
                             allowed=f"{allowed} of at most {max_bytes} bytes")
        if os.fstat(f.fileno()).st_size > max_bytes:
            raise too_big
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:  # EIO from a failing disk; EAGAIN from a /proc file with no data
            raise _unreadable(path, exc, field, allowed) from None
        if data is None or len(data) > max_bytes:
            if data is None:  # non-blocking read with nothing to give
                raise InputError(f"{os.fspath(path)!r}: cannot read (no data without "
                                 f"waiting)", field=field, allowed=allowed)
            raise too_big
        return data


def read_input_text(path: str | os.PathLike[str], *, field: str, allowed: str,
                    max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of ``path`` (as :func:`read_input_bytes`; not UTF-8 is an error too)."""
    data = read_input_bytes(path, field=field, allowed=allowed, max_bytes=max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _unreadable(path, exc, field, allowed) from None


def parse_toml(text: str, source: str, *, field: str, allowed: str) -> dict[str, Any]:
    """A TOML document's text as a dict; anything that is not valid TOML — including what
    ``tomllib`` itself does not turn into a ``TOMLDecodeError``: an integer of more than 4,300
    digits, nesting deep enough to exhaust the stack — is one :class:`InputError` naming
    ``field`` and ``source``."""
    import tomllib

    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        why = str(exc)
    except ValueError as exc:  # int("9" * 5000) inside tomllib
        why = f"a number too long ({str(exc).partition(':')[0]})"
    except RecursionError:
        why = "nested too deeply"
    raise InputError(f"{source}: not valid TOML: {why}", field=field, allowed=allowed)


def output_dir(directory: str | os.PathLike[str], field: str = "directory") -> Path:
    """``directory``, created with its parents if missing, once it is known to be a directory
    this process can write into; otherwise an :class:`InputError` naming ``field`` (the option
    that gave the path). Call it before long work, so that a bad path fails first, not last."""
    out = Path(directory)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out} exists and is not a directory", field=field,
                         allowed="a directory path")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the directory {out}: {exc.strerror or exc}", field=field,
                         allowed="a directory path that can be created") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"cannot write into {out} (permissions or a read-only file system)",
                         field=field, allowed="a writable directory")
    return out


def check_output_path(path: str | os.PathLike[str], field: str, *,
                      must_not_exist: bool = False) -> Path:
    """``path`` if a file (or, for rosbag2, a directory) can be written there: its parent is a
    writable directory and ``path`` is not a directory (nor existing at all when
    ``must_not_exist``); otherwise an :class:`InputError` naming ``field``. Nothing is created."""
    target = Path(path)
    parent = target.parent
    if must_not_exist and (target.exists() or target.is_symlink()):
        raise InputError(f"{target} exists", field=field, allowed="a path that does not exist")
    if target.is_dir():
        raise InputError(f"{target} is a directory", field=field, allowed="a file path")
    if not parent.is_dir():
        raise InputError(f"the directory {parent} does not exist", field=field,
                         allowed="a path in an existing directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"cannot write into {parent} (permissions or a read-only file system)",
                         field=field, allowed="a path in a writable directory")
    return target


def fsync_dir(directory: str | os.PathLike[str]) -> None:
    """``fsync`` a directory so a rename in it survives a machine crash (best effort: not every
    platform lets a directory be opened; the rename itself is atomic regardless)."""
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


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o777  # replacing a file keeps its permissions
    except FileNotFoundError:
        return 0o644  # mkstemp's 0o600 would hide the file from its readers


@overload
def atomic_writer(path: str | os.PathLike[str], *, binary: Literal[False] = ...,
                  encoding: str = "utf-8") -> contextlib.AbstractContextManager[IO[str]]: ...
@overload
def atomic_writer(path: str | os.PathLike[str], *, binary: Literal[True],
                  encoding: str = "utf-8") -> contextlib.AbstractContextManager[IO[bytes]]: ...


def atomic_writer(path: str | os.PathLike[str], *, binary: bool = False,
                  encoding: str = "utf-8") -> contextlib.AbstractContextManager[IO[Any]]:
    """``with atomic_writer(path) as f: f.write(...)`` — the file appears at ``path`` (complete,
    flushed and ``fsync``-ed) only when the block ends without an exception."""
    return _atomic_writer(Path(path), binary, encoding)


@contextlib.contextmanager
def _atomic_writer(target: Path, binary: bool, encoding: str) -> Iterator[IO[Any]]:
    mode = _mode_for(target)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, mode)
        f: IO[Any]
        f = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding=encoding)
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    fsync_dir(target.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and durably (module docstring); returns the path."""
    target = Path(path)
    with atomic_writer(target, binary=True) as f:
        f.write(data)
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically and durably; returns the path."""
    target = Path(path)
    with atomic_writer(target, encoding=encoding) as f:
        f.write(text)
    return target


@contextlib.contextmanager
def atomic_output_path(path: str | os.PathLike[str], *, replace: bool = True) -> Iterator[Path]:
    """Yield a fresh temporary path next to ``path`` (not yet existing) for a library to write a
    file *or a directory* to; on success its contents are ``fsync``-ed and it is renamed to
    ``path``. ``replace=False`` refuses (``FileExistsError``) to overwrite an existing ``path``; a
    directory is never replaced (POSIX renames a directory only onto an empty one)."""
    target = Path(path)
    holder = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    tmp = holder / target.name  # inside a private directory: nobody else can race for the name
    try:
        yield tmp
        _fsync_tree(tmp)
        if not replace and target.exists():
            raise FileExistsError(str(target))
        if tmp.is_dir():
            os.rename(tmp, target)  # fails if target exists and is not an empty directory
        else:
            os.replace(tmp, target)
    finally:
        shutil.rmtree(holder, ignore_errors=True)
    fsync_dir(target.parent)


def _fsync_tree(p: Path) -> None:
    if p.is_dir():
        for child in p.iterdir():
            _fsync_tree(child)
        fsync_dir(p)
    elif p.exists():
        with p.open("rb") as f:
            os.fsync(f.fileno())
