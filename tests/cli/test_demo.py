"""roscert demo: the main job with nothing but the package — certificate, campaign, table, report."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from fractions import Fraction as Q
from pathlib import Path

import pytest

from roscert.cli import main


def test_demo_table_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "rep"
    assert main(["demo", "--out", str(out_dir), "--runs", "3000", "--exact-runs", "4"]) == 0
    out = capsys.readouterr().out
    for fragment in ("rest box [proved]", "mt3 box [proved]", "paper box at mt3 [paper]",
                     "tightness", "X' (m)", "Y' (m)", "no run left the proved box [tested]",
                     f"report: {out_dir / 'index.html'}"):
        assert fragment in out, fragment
    # each thing is said once ("proved the pose boxes: proved in 0.02 s", the campaign twice)
    assert "proved in" not in out and out.count("no run left the proved box") == 1
    assert out.count("tightness") == 2  # the column and the line that defines it
    # every tightness printed is a ratio >= 1 (nothing escaped) and close to 1 (a tight proof)
    rows = [ln for ln in out.splitlines() if ln.startswith(("x (m)", "y (m)", "θ (rad)"))]
    ratios = [float(ln.split()[-1]) for ln in rows[:3]]
    assert all(1 - 1e-9 <= r <= 1.05 for r in ratios), ratios
    page = (out_dir / "index.html").read_text()
    assert "data:image/png;base64," in page and "adversarial" in page
    cert = json.loads((out_dir / "certificate.json").read_text())
    assert cert["label"] == "proved" and cert["target"] == ["1", "1"]


def test_demo_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--out", str(tmp_path), "--runs", "1000", "--exact-runs", "2",
                 "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["ok"] and js["label"] == "proved" and js["report"].endswith("index.html")
    exact, floats = js["campaigns"]
    assert exact["engine"] == "exact" and exact["runs"] == 2 and exact["escapes"] == 0
    assert floats["engine"] == "vectorised" and floats["runs"] == 1000
    box = js["certificate"]["final_box"]["exact"]
    for c, t in js["tightness"].items():
        assert t >= 1 - 1e-9
        lo, hi = (float(Q(v)) for v in box[c])
        assert lo <= floats["observed"]["rest"][c]["min"] <= floats["observed"]["rest"][c]["max"]
        assert floats["observed"]["rest"][c]["max"] <= hi + 1e-12


def test_demo_bad_arguments(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["demo", "--runs", "0"], ["demo", "--exact-runs", "-1"], ["demo", "--seed", "-1"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("roscert: error:") and err.count("\n") == 1 and "allowed:" in err


def test_demo_as_installed_takes_seconds(tmp_path: Path) -> None:
    """The real command with its defaults, in a fresh process (no ROS involved)."""
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "roscert", "demo", "--out",
                           str(tmp_path / "r")], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path)
    seconds = time.monotonic() - t0
    assert proc.returncode == 0, proc.stderr
    assert "20000 + " in proc.stdout and "adversarial runs (vectorised engine)" in proc.stdout and (tmp_path / "r" / "index.html").exists()
    # the demo needs no ROS install and no cluster: neither rospy (Debian's ROS 1), Cyclone DDS
    # nor Dask is even imported
    check = subprocess.run([sys.executable, "-c",
                            "import sys; from roscert.cli import main; "
                            f"main(['demo', '--out', {str(tmp_path / 's')!r}, '--runs', '500', "
                            "'--exact-runs', '1', '--json']); "
                            "print(sorted(m for m in sys.modules if m.startswith(('rospy', "
                            "'roslib', 'cyclonedds', 'dask', 'distributed'))))"],
                           capture_output=True, text=True, timeout=120)
    assert check.returncode == 0, check.stderr
    assert check.stdout.strip().splitlines()[-1] == "[]"
    assert seconds < 60, seconds
