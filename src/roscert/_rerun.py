"""Re-running a certificate's proof in a child process whose wall-clock time and memory the
parent limits (``roscert check-cert --max-seconds S --max-memory MB``, design §3b).

The limits are the parent's, so code in the child cannot switch them off: the address-space
limit (``RLIMIT_AS``, soft and hard) is set before the child's interpreter starts, and the wall
clock is the parent's ``wait`` — on expiry the child's whole process group gets ``SIGKILL``. A
child that ignores ``SIGALRM``, catches ``MemoryError`` or forks does not outlive them.

The child (``python -P -m roscert._rerun FD``: ``-P`` keeps the working directory off
``sys.path``) reads one JSON request on stdin — the certificate, its kind and, for a user's CPS,
the trusted source folder and the bytes of the file already hashed — re-runs the proof with
:data:`roscert.integrity.KINDS` and writes one JSON answer to ``FD``. What the user's code prints
goes to the parent's stderr, never into the answer or the parent's stdout.
"""

from __future__ import annotations

import base64
import json
import os
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass
from typing import Any

__all__ = ["DEFAULT_MAX_MEMORY_MB", "Outcome", "rerun_in_child"]

DEFAULT_MAX_MEMORY_MB = 4096
"""``--max-memory`` when not given (MiB of address space for the child)."""

_ANSWER_LIMIT = 256 << 20  # bytes of answer read from the child at most


@dataclass(frozen=True)
class Outcome:
    """What a child re-run gave: ``fresh`` (the re-issued certificate's JSON), or ``error`` (a
    :class:`~roscert.errors.RoscertError` in the re-run: the proof no longer goes through), or
    ``not_checked`` (out of time or memory, or the child ended without an answer: says nothing
    about the certificate)."""

    fresh: dict[str, Any] | None = None
    error: str = ""
    not_checked: str = ""


def _limits(max_memory_mb: int) -> Any:
    def apply() -> None:  # runs in the child between fork and exec
        import resource

        cap = max_memory_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    return apply


def rerun_in_child(request: dict[str, Any], *, max_seconds: float | None,
                   max_memory_mb: int = DEFAULT_MAX_MEMORY_MB) -> Outcome:
    """Run the re-run ``request`` (module doc) in a child limited to ``max_seconds`` of wall
    time (``None``: none) and ``max_memory_mb`` MiB of address space."""
    r, w = os.pipe()
    try:
        proc = subprocess.Popen(
            [sys.executable, "-P", "-m", "roscert._rerun", str(w)], stdin=subprocess.PIPE,
            stdout=sys.stderr.fileno() if _has_fileno(sys.stderr) else subprocess.DEVNULL,
            pass_fds=(w,), start_new_session=True, preexec_fn=_limits(max_memory_mb))
    finally:
        os.close(w)
    chunks: list[bytes] = []

    def read() -> None:
        with os.fdopen(r, "rb") as f:
            total = 0
            while total <= _ANSWER_LIMIT:
                b = f.read(1 << 16)
                if not b:
                    return
                chunks.append(b)
                total += len(b)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    expired = False
    try:
        assert proc.stdin is not None
        try:
            proc.stdin.write(json.dumps(request).encode("utf-8"))
            proc.stdin.close()
        except BrokenPipeError:
            pass
        proc.wait(timeout=max_seconds)
    except subprocess.TimeoutExpired:
        expired = True
    except BaseException:  # Ctrl-C in the parent: the child goes too
        _kill(proc)
        raise
    finally:
        _kill(proc)
    reader.join(timeout=5)
    if expired:
        return Outcome(not_checked=f"the check took longer than --max-seconds "
                                   f"{max_seconds:g}")
    try:
        answer = json.loads(b"".join(chunks).decode("utf-8")) if chunks else None
    except ValueError:
        answer = None
    if not isinstance(answer, dict):
        how = (f"was killed by signal {-proc.returncode}" if proc.returncode < 0
               else f"exited with code {proc.returncode}")
        return Outcome(not_checked=f"the re-run {how} without an answer (a limit of "
                                   f"--max-memory {max_memory_mb} MiB may have been reached)")
    if answer.get("memory"):
        return Outcome(not_checked=f"the re-run needed more than --max-memory {max_memory_mb} "
                                   f"MiB")
    if isinstance(answer.get("fresh"), dict):
        return Outcome(fresh=answer["fresh"])
    return Outcome(error=str(answer.get("error", "the re-run gave no result")))


def _has_fileno(stream: Any) -> bool:
    try:
        stream.fileno()
    except (AttributeError, OSError, ValueError):  # pytest's captured streams
        return False
    return True


def _kill(proc: subprocess.Popen[bytes]) -> None:
    try:  # its whole group, even after it ended itself: what it forked goes too
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def _child(fd: int) -> None:
    out = os.fdopen(fd, "w", encoding="utf-8")
    sys.stdout = sys.stderr  # what user code prints is not the answer
    try:
        answer = _answer(json.loads(sys.stdin.buffer.read().decode("utf-8")))
    except MemoryError:
        answer = {"memory": True}
    except BaseException as exc:  # noqa: BLE001 — the user's code (SystemExit, anything): one
        answer = {"error": f"{type(exc).__name__}: {exc}"[:2000]}  # line, not a traceback
    out.write(json.dumps(answer))
    out.flush()
    os._exit(0)  # no finalisers or atexit hooks of the user's code after the answer


def _answer(req: dict[str, Any]) -> dict[str, Any]:
    from roscert.errors import RoscertError
    from roscert.integrity import KINDS

    kind = KINDS[req["kind"]]
    try:
        inputs = kind.inputs(req["data"])
        if kind.runs_user_code:
            source_dir = req["source_dir"]
            sys.path.insert(0, source_dir)  # a user's helper modules, from the trusted folder
            inputs = (*inputs, base64.b64decode(req["source"]), source_dir)
        return {"fresh": kind.rerun(inputs)}
    except RoscertError as exc:
        return {"error": str(exc)}


if __name__ == "__main__":
    _child(int(sys.argv[1]))
