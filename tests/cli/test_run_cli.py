"""``roscert run --ros1`` with no master listening: one line naming ``ROS_MASTER_URI``, exit 2, at
once (a fresh process, so rospy is not initialised yet and the master probe runs)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time


def test_run_without_a_master_fails_at_once() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1")
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "roscert", "run", "icreate", "--ros1",
                        "--duration", "1"], capture_output=True, text=True, env=env, timeout=30)
    elapsed = time.monotonic() - t0
    assert r.returncode == 2 and r.stdout == "", (r.stdout, r.stderr)
    assert r.stderr.startswith("roscert: error: no ROS master at") and r.stderr.count("\n") == 1
    # "connection refused" is the refusal path (about 1.8 s here: start-up plus the 1 s grace),
    # not the 10 s master_timeout's message; timing itself is no test on a shared machine, so
    # only the gross bound of the timeout is checked
    assert "ROS_MASTER_URI" in r.stderr and "connection refused" in r.stderr, r.stderr
    assert elapsed < 30, elapsed
