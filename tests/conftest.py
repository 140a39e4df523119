"""Shared fixtures. A REAL roscore for the ROS 1 tests (tests/ros, tests/reliability): started once
per session on a free loopback port, polled until ``/rosout`` is registered, stopped by PID
(SIGINT, then SIGKILL). Never mocked. It lives at the root because rospy allows one node per
process: two session roscores (one per directory) would leave the node on the first master while
child processes are pointed at the second."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import settings

# Hypothesis' per-example deadline (200 ms) is a wall-clock limit; on a loaded 2-core CI machine it
# fails correct tests. Speed is measured by benchmarks/, not by tests; hangs are caught by the fuzz
# surfaces' own alarms.
settings.register_profile("roscert", deadline=None)
settings.load_profile("roscert")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _rosout_registered(uri: str) -> bool:
    import xmlrpc.client

    try:
        code, _, state = xmlrpc.client.ServerProxy(uri).getSystemState("/roscert_test")
    except OSError:
        return False
    return code == 1 and any(name == "/rosout" for name, _ in state[1])


@pytest.fixture(scope="session")
def roscore(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Start ``roscore -p PORT`` and export ``ROS_MASTER_URI``/``ROS_IP``/``ROS_HOME``/``ROS_LOG_DIR``
    for this process and its children; yields the master URI."""
    home: Path = tmp_path_factory.mktemp("ros_home")
    port = _free_port()
    uri = f"http://127.0.0.1:{port}"
    env = {"ROS_MASTER_URI": uri, "ROS_IP": "127.0.0.1", "ROS_HOME": str(home),
           "ROS_LOG_DIR": str(home / "log")}
    os.environ.update(env)
    os.environ.pop("ROS_HOSTNAME", None)
    log = open(home / "roscore.out", "wb")  # noqa: SIM115 — closed at teardown
    proc = subprocess.Popen(["roscore", "-p", str(port)], stdout=log, stderr=subprocess.STDOUT,
                            env={**os.environ, **env}, start_new_session=True)
    deadline = time.monotonic() + 20
    while not _rosout_registered(uri):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"roscore did not come up: {(home / 'roscore.out').read_text()}")
        time.sleep(0.05)
    try:
        yield uri
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
        log.close()


@pytest.fixture(scope="session")
def ros1(roscore: str):  # type: ignore[no-untyped-def]
    """The test process's one rospy node (rospy allows one ``init_node`` per process)."""
    from roscert.ros._ros1 import Ros1Transport

    tr = Ros1Transport("roscert_test", anonymous=True)
    yield tr
    tr.close()
