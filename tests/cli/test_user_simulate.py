"""``roscert simulate FILE.py:NAME`` (issue 16): a user's own system, e.g. a feedback loop."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
CART = HERE / "verify" / "loop_cart.py"


def _roscert(*args: str) -> subprocess.CompletedProcess[str]:
    src = Path(__file__).resolve().parents[2] / "src"
    return subprocess.run([sys.executable, "-m", "roscert", *args], capture_output=True,
                          text=True, timeout=300, env={"PYTHONPATH": str(src), "PATH": "/usr/bin"})


def test_simulate_a_users_feedback_loop() -> None:
    out = _roscert("simulate", f"{CART}:BANG_BANG", "--runs", "2", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["system"] == "sensor-cart" and data["violations"] == 0
    assert all(r["checked"] for r in data["runs"])


def test_simulate_names_a_missing_system() -> None:
    out = _roscert("simulate", f"{CART}:NOPE")
    assert out.returncode == 2
    assert "no 'NOPE'" in out.stderr and out.stderr.count("\n") <= 2
