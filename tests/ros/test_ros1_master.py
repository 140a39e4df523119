"""Finding the ROS 1 master (``_ros1.master_uri``, the probe before ``init_node``) without a real
roscore: a malformed ``ROS_MASTER_URI``, nothing listening (fails after the short refusal grace, not
the 10 s ``master_timeout``), a master that starts during the grace, and one that accepts but
never answers (retried up to the timeout)."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from xmlrpc.server import SimpleXMLRPCServer

import pytest

from roscert.errors import InputError
from roscert.ros import free_port
from roscert.ros._ros1 import MASTER_REFUSED_GRACE, _wait_for_master, master_uri


@pytest.fixture
def port(monkeypatch: pytest.MonkeyPatch) -> int:
    p = free_port()
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{p}")
    return p


def test_malformed_master_uri_is_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    for bad in ("garbage", "http://:11311", "http://127.0.0.1:x", "ftp://127.0.0.1:11311"):
        monkeypatch.setenv("ROS_MASTER_URI", bad)
        with pytest.raises(InputError) as info:
            master_uri()
        assert info.value.field == "ROS_MASTER_URI" and bad in str(info.value)
    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:11311")
    assert master_uri() == "http://127.0.0.1:11311"


def test_no_master_fails_after_the_refusal_grace_not_the_timeout(port: int) -> None:
    t0 = time.monotonic()
    with pytest.raises(InputError) as info:
        _wait_for_master(10.0)
    elapsed = time.monotonic() - t0
    assert info.value.field == "ROS_MASTER_URI"
    assert "connection refused" in str(info.value) and str(port) in str(info.value)
    # retried for the grace (a roscore just started), then at once; loose bound: 2 shared cores
    assert MASTER_REFUSED_GRACE <= elapsed < 5, elapsed


@pytest.fixture
def late_master(port: int) -> Iterator[list[SimpleXMLRPCServer]]:
    """An XML-RPC server answering ``getUri`` like rosmaster, bound 0.3 s from now."""
    box: list[SimpleXMLRPCServer] = []

    def serve() -> None:
        time.sleep(0.3)
        srv = SimpleXMLRPCServer(("127.0.0.1", port), logRequests=False)
        srv.register_function(lambda caller: [1, "", f"http://127.0.0.1:{port}/"], "getUri")
        box.append(srv)
        srv.serve_forever(poll_interval=0.05)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    yield box
    deadline = time.monotonic() + 5
    while not box and time.monotonic() < deadline:
        time.sleep(0.01)
    box[0].shutdown()
    box[0].server_close()
    th.join(5)


def test_master_starting_during_the_grace_is_waited_for(
        late_master: list[SimpleXMLRPCServer]) -> None:
    t0 = time.monotonic()
    _wait_for_master(10.0)
    assert 0.3 <= time.monotonic() - t0 < 5


def test_master_that_accepts_but_never_answers_is_retried_up_to_the_timeout(port: int) -> None:
    with socket.socket() as silent:  # listens (the kernel accepts) but never replies
        silent.bind(("127.0.0.1", port))
        silent.listen(16)
        t0 = time.monotonic()
        with pytest.raises(InputError) as info:
            _wait_for_master(1.2)
        elapsed = time.monotonic() - t0
    assert info.value.field == "ROS_MASTER_URI" and "after 1.2 s" in str(info.value)
    assert elapsed >= 1.2 and elapsed < 5, elapsed  # waited the whole timeout, then gave up
