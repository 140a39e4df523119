"""Shared fixtures. A REAL roscore for the ROS 1 tests (tests/ros, tests/reliability): started once
per session on a free loopback port by :class:`roscert.ros.RosMaster`, polled until ``/rosout`` is
registered, stopped by PID (SIGINT, then SIGKILL). Never mocked. It lives at the root because rospy allows one node per
process: two session roscores (one per directory) would leave the node on the first master while
child processes are pointed at the second."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from hypothesis import settings

# Hypothesis' per-example deadline (200 ms) is a wall-clock limit; on a loaded 2-core CI machine it
# fails correct tests. Speed is measured by benchmarks/, not by tests; hangs are caught by the fuzz
# surfaces' own alarms.
settings.register_profile("roscert", deadline=None)
settings.load_profile("roscert")


@pytest.fixture(scope="session")
def roscore(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real ``roscore`` (:class:`roscert.ros.RosMaster`) for the session, ``ROS_MASTER_URI`` and
    friends exported for this process and its children; yields the master URI."""
    from roscert.ros import RosMaster

    with RosMaster(tmp_path_factory.mktemp("ros_home")) as master:
        yield master.uri


@pytest.fixture(scope="session")
def ros1(roscore: str):  # type: ignore[no-untyped-def]
    """The test process's one rospy node (rospy allows one ``init_node`` per process)."""
    from roscert.ros._ros1 import Ros1Transport

    tr = Ros1Transport("roscert_test", anonymous=True)
    yield tr
    tr.close()
