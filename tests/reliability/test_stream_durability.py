"""A live run's odometry stream survives the recorder's crash up to the last flushed sample, as the
trace stream does (test_durable_outputs.py): a child process streams samples with
:class:`roscert.ros.OdometryWriter` — flushed per sample, or on its background thread as
:class:`roscert.ros.LiveLoop` writes them — and is killed with SIGKILL mid-stream."""

from __future__ import annotations

import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from test_durable_outputs import _kill_after

from roscert.errors import InputError
from roscert.loe import JsonlTraceWriter
from roscert.ros import OdometryWriter, OdomSample, read_odometry_jsonl, recover_odometry_jsonl

CHILD = """
import sys
from fractions import Fraction
from roscert.ros import OdometryWriter, OdomSample
path, background = sys.argv[1], sys.argv[2] == "background"
w = OdometryWriter(path, background=background)
i = 0
while True:
    w.on_sample(Fraction(i, 20), OdomSample(Fraction(i, 7), Fraction(-i, 3), Fraction(i, 11),
                                            Fraction(1, 2), Fraction(0), 10**18 + i))
    i += 1
    if i % 50 == 0:
        if background:
            w.flush(sync=False)  # what LiveLoop.odometry does before reading back
        print(f"flushed {i}", flush=True)
"""


def _sample(i: int) -> tuple[Fraction, OdomSample]:
    return Fraction(i, 20), OdomSample(Fraction(i, 7), Fraction(-i, 3), Fraction(i, 11),
                                       Fraction(1, 2), Fraction(0), 10**18 + i)


def _run_and_kill(path: Path, mode: str, lines: int, extra: float) -> int:
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path), mode],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return max(int(s.split()[1]) for s in _kill_after(proc, lines, extra))


@pytest.mark.parametrize(("mode", "lines", "extra"), [("sync", 4, 0.0), ("sync", 9, 0.013),
                                                      ("background", 6, 0.007)])
def test_odometry_stream_survives_sigkill_up_to_the_last_flushed_sample(
        tmp_path: Path, mode: str, lines: int, extra: float) -> None:
    path = tmp_path / "run.odom.jsonl"
    flushed = _run_and_kill(path, mode, lines, extra)
    rec = recover_odometry_jsonl(path)
    assert rec.samples >= flushed
    assert list(rec.odometry) == [_sample(i) for i in range(rec.samples)]
    # the writer resumes the same file after the crash (a torn tail is cut off first)
    with OdometryWriter(path) as w:
        w.on_sample(*_sample(rec.samples))
    assert read_odometry_jsonl(path) == [_sample(i) for i in range(rec.samples + 1)]


def test_background_writer_reports_an_encoding_failure_and_keeps_a_clean_prefix(
        tmp_path: Path) -> None:
    path = tmp_path / "bad.odom.jsonl"
    w = OdometryWriter(path, background=True)
    w.on_sample(*_sample(0))
    w.on_sample(Fraction(1), "not a sample")  # type: ignore[arg-type]
    w.on_sample(*_sample(2))
    with pytest.raises(InputError, match="background write failed"):
        w.flush()
    with pytest.raises(InputError):
        w.close()
    assert read_odometry_jsonl(path) == [_sample(0)]
    # an odometry file is not a trace, nor the other way round: neither writer appends to it
    OdometryWriter(tmp_path / "o.jsonl").close()
    JsonlTraceWriter(tmp_path / "t.jsonl").close()
    with pytest.raises(InputError, match="header"):
        JsonlTraceWriter(tmp_path / "o.jsonl")
    with pytest.raises(InputError, match="odometry header"):
        OdometryWriter(tmp_path / "t.jsonl")
