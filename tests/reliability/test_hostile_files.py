"""Crashes issue 15 found in the commands that read traces and regions: a location nested 500
deep (RecursionError), a name holding a lone surrogate or a terminal escape (printed raw, or a
UnicodeEncodeError), a --min-radius that excludes the whole region (reported as unknown instead
of bad input). Each is the real command, in a child process, with its real output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

_HEAD = '{"format": "roscert.trace", "version": 1}\n'


def _event(**kw: Any) -> dict[str, Any]:
    return {"loc": "ctrl", "index": 0, "time": "1/2", "kind": "send", "start_index": 0,
            "cause": None, "topic": "cmd", "type": "fraction", "payload": "1/3",
            "delay": "1/10", **kw}


def _cli(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "roscert", *argv], capture_output=True,
                          text=True, timeout=120)


def test_a_location_nested_500_deep_is_one_line(tmp_path: Path) -> None:
    loc: Any = "a"
    for _ in range(500):
        loc = [loc]
    p = tmp_path / "deep.jsonl"
    p.write_text(_HEAD + json.dumps(_event(loc=loc)) + "\n")
    r = _cli("check-trace", str(p), "--min-gap", "1/10")
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1, r
    assert "line 2" in r.stderr and "nested deeper than 16" in r.stderr


def test_names_with_surrogates_and_escapes_are_printed_escaped(tmp_path: Path) -> None:
    name = "\ud800\x1b[2J\x1b[Hall axioms hold"
    lines = [json.dumps(_event(loc=name, topic=name)),
             json.dumps(_event(loc=name, topic=name, index=1))]  # same time: a violation
    p = tmp_path / "esc.jsonl"
    p.write_bytes((_HEAD + "\n".join(lines) + "\n").encode("utf-8", "surrogatepass"))
    for extra in ((), ("--json",)):
        r = subprocess.run([sys.executable, "-m", "roscert", "check-trace", str(p),
                            "--min-gap", "1/10", *extra], capture_output=True, timeout=120)
        assert r.returncode == 1, r
        assert b"\x1b" not in r.stdout and b"\xed\xa0\x80" not in r.stdout, r.stdout
        r.stdout.decode("utf-8")  # valid UTF-8 throughout
        assert b"Traceback" not in r.stderr


def test_a_min_radius_excluding_the_whole_region_is_bad_input() -> None:
    r = _cli("certify", "icreate", "--region", "1,1.1,1,1.1", "--min-radius", "2")
    assert r.returncode == 2 and r.stdout == "" and "--min-radius" in r.stderr, r
    assert len(r.stderr.splitlines()) == 1
