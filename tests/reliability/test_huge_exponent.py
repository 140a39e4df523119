"""Rational text with a huge decimal exponent (``1e99999999``) from the CLI or a file is refused
at once with one line, exit 2 — never evaluated (``Fraction("1e99999999")`` runs for minutes).
Every case runs in one child process (``_exponent_child.py``) under a timeout, since a Python
thread cannot interrupt the big-integer power once it has started."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

CHILD = Path(__file__).with_name("_exponent_child.py")
CASES = 11


def test_huge_exponents_are_refused_at_once(tmp_path: Path) -> None:
    try:
        proc = subprocess.run([sys.executable, str(CHILD), str(tmp_path)], capture_output=True,
                              text=True, timeout=90)
    except subprocess.TimeoutExpired as exc:
        done = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else exc.stdout
        raise AssertionError(f"a case hung; finished before it:\n{done}") from None
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(rows) == CASES, proc.stdout
    for r in rows:
        assert r["seconds"] < 5, r
        if r["case"] == "certify _short":
            assert r["code"] == 0, r
            continue
        assert r["code"] == 2, r
        lines = r["err"].splitlines()
        assert len(lines) == 1 and lines[0].startswith("roscert: error: "), r
        assert "exponent" in lines[0] and "Traceback" not in r["err"], r
