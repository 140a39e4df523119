"""Durable outputs: traces, bags and reports are written atomically, and a live trace survives the
recorder's crash up to the last flushed event. The crashes are real: a child process
(``_child.py``) is killed with SIGKILL while it writes, at staggered moments."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import pytest

from roscert._io import atomic_output_path, atomic_write_bytes, atomic_write_text, atomic_writer
from roscert.errors import InputError
from roscert.loe import (
    Event,
    EventKind,
    JsonlTraceWriter,
    Topic,
    mk_imm_mesg,
    read_jsonl,
    recover_jsonl,
)
from roscert.ros import read_bag

CHILD = Path(__file__).with_name("_child.py")
T = Topic("t", Fraction)


def _event(i: int) -> Event:
    return Event("loc", i, Fraction(i, 7), EventKind.SEND, mk_imm_mesg(T, Fraction(i, 3)), 0, None)


def _spawn(mode: str, path: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(CHILD), mode, str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _kill_after(proc: subprocess.Popen[str], lines: int, extra: float) -> list[str]:
    """Read ``lines`` progress lines, wait ``extra`` seconds, SIGKILL; all progress lines seen."""
    seen: list[str] = []
    assert proc.stdout is not None
    while len(seen) < lines:
        line = proc.stdout.readline()
        if not line:
            raise AssertionError(f"child died: {proc.stderr.read() if proc.stderr else ''}")
        seen.append(line.strip())
    time.sleep(extra)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    seen += [ln.strip() for ln in proc.stdout.read().splitlines()]
    assert proc.returncode == -signal.SIGKILL
    return seen


# -- the helper itself ---------------------------------------------------------------------------


def test_atomic_helpers_write_and_keep_the_old_file_on_error(tmp_path: Path) -> None:
    p = tmp_path / "out.txt"
    atomic_write_text(p, "old")
    assert p.read_text() == "old" and (p.stat().st_mode & 0o777) == 0o644
    with pytest.raises(RuntimeError), atomic_writer(p) as f:
        f.write("new, half")
        raise RuntimeError("crash in the middle")
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["out.txt"]  # temp removed
    atomic_write_bytes(p, b"new")
    assert p.read_bytes() == b"new"


def test_atomic_output_path_renames_files_and_directories_and_never_replaces_dirs(
        tmp_path: Path) -> None:
    d = tmp_path / "bagdir"
    with atomic_output_path(d, replace=False) as tmp:
        assert not tmp.exists() and tmp.name == "bagdir"
        tmp.mkdir()
        (tmp / "x.db3").write_bytes(b"x")
    assert (d / "x.db3").read_bytes() == b"x"
    with pytest.raises(FileExistsError), atomic_output_path(d, replace=False) as tmp:
        tmp.mkdir()
    with pytest.raises(ValueError), atomic_output_path(tmp_path / "f", replace=True) as tmp:
        tmp.write_bytes(b"partial")
        raise ValueError("library failed")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["bagdir"]


# -- SIGKILL while writing whole files -----------------------------------------------------------


@pytest.mark.parametrize("mode", ["jsonl", "report"])
def test_sigkill_mid_write_leaves_the_old_or_the_new_file(tmp_path: Path, mode: str) -> None:
    path = tmp_path / ("trace.jsonl" if mode == "jsonl" else "page.bin")
    valid = {6_000, 2_000} if mode == "jsonl" else {3_000_000, 1_000_000}
    for k, extra in enumerate((0.0, 0.013, 0.029, 0.047, 0.071)):
        before = path.read_bytes() if path.exists() else None
        seen = _kill_after(_spawn(mode, path), 1 + k % 2, extra)
        assert seen and all(s.startswith("wrote ") for s in seen)
        if mode == "jsonl":
            n = len(read_jsonl(path))  # strict reader: any torn file would raise
        else:
            data = path.read_bytes()
            assert data in (b"A" * 3_000_000, b"B" * 1_000_000)
            n = len(data)
        assert n in valid
        assert before is None or path.exists()
    # the child does little but write, so the kills land mid-write: their temporaries remain
    # (SIGKILL runs no cleanup) and are the only other files
    leftovers = [q.name for q in tmp_path.iterdir() if q.name != path.name]
    assert leftovers
    assert all(q.startswith(f".{path.name}.") and q.endswith(".tmp") for q in leftovers)


def test_sigkill_mid_bag_write_leaves_no_partial_bag(tmp_path: Path) -> None:
    base = tmp_path / "run"
    seen = _kill_after(_spawn("bag", base), 2, 0.02)
    ks = [int(s.split()[1]) for s in seen]
    bags = sorted(tmp_path.glob("run.*.bag"))
    assert {int(b.name.split(".")[1]) for b in bags} in ({*ks}, {*ks, ks[-1] + 1})
    for b in bags:
        assert len(read_bag(b)) == 3_000  # every bag that exists is complete


# -- the streaming recorder ----------------------------------------------------------------------


def test_streaming_trace_survives_sigkill_up_to_the_last_flushed_event(tmp_path: Path) -> None:
    path = tmp_path / "live.jsonl"
    seen = _kill_after(_spawn("stream", path), 6, 0.01)
    flushed = max(int(s.split()[1]) for s in seen)
    rec = recover_jsonl(path)
    assert rec.events >= flushed
    assert list(rec.trace.at("loc")) == [_event(i) for i in range(rec.events)]
    # the recorder can resume the same file after the crash
    with JsonlTraceWriter(path) as w:
        w.write(_event(rec.events))
    assert len(read_jsonl(path)) == rec.events + 1


def test_torn_last_line_is_set_aside_and_cut_on_resume(tmp_path: Path) -> None:
    path = tmp_path / "torn.jsonl"
    with JsonlTraceWriter(path, flush_every=3, fsync_every=5) as w:
        for i in range(4):
            w.on_event(_event(i), None)
    full = path.read_bytes()
    path.write_bytes(full + full.splitlines(keepends=True)[1][:17])  # a crash mid-line
    with pytest.raises(InputError, match="line 6"):
        read_jsonl(path)
    rec = recover_jsonl(path)
    assert (rec.events, rec.complete_bytes, rec.torn_bytes) == (4, len(full), 17)
    with JsonlTraceWriter(path) as w:
        w.write(_event(4))
    assert len(read_jsonl(path)) == 5


def test_writer_refuses_non_traces_bad_settings_and_writes_after_close(tmp_path: Path) -> None:
    other = tmp_path / "notes.txt"
    other.write_text("hello\n")
    with pytest.raises(InputError, match="header"):
        JsonlTraceWriter(other)
    with pytest.raises(InputError, match="flush_every"):
        JsonlTraceWriter(tmp_path / "x.jsonl", flush_every=0)
    w = JsonlTraceWriter(tmp_path / "y.jsonl")
    w.close()
    w.close()
    with pytest.raises(InputError, match="closed"):
        w.write(_event(0))
    # a header cut short at creation is restarted
    cut = tmp_path / "cut.jsonl"
    cut.write_bytes(b'{"format": "ros')
    with JsonlTraceWriter(cut) as w2:
        w2.write(_event(0))
    assert len(read_jsonl(cut)) == 1
    assert os.path.getsize(cut) > 0
