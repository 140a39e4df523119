"""RosMaster: a real roscore on a free loopback port, up when /rosout has registered, stopped by
PID with its whole process group."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from roscert.errors import InputError, RoscertError
from roscert.ros import RosMaster, free_port, master_ready
from roscert.ros._master import _launched_under

_ENV = ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME", "ROS_LOG_DIR")


@pytest.fixture
def own_env(monkeypatch: pytest.MonkeyPatch) -> None:
    # start() exports ROS_* for the process: give them back to the session's roscore afterwards
    for k in _ENV:
        monkeypatch.setenv(k, os.environ.get(k, ""))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.usefixtures("own_env")
def test_a_second_master_starts_exports_and_stops(tmp_path: Path) -> None:
    with RosMaster(tmp_path / "home") as m:
        assert m.uri == os.environ["ROS_MASTER_URI"] and os.environ["ROS_IP"] == "127.0.0.1"
        assert master_ready(m.uri) and m.pid is not None
        assert len(_launched_under(tmp_path / "home" / "log")) == 2  # rosmaster, rosout
        pid = m.pid
    assert m.pid is None and not master_ready(m.uri)
    assert not _alive(pid) and _launched_under(tmp_path / "home" / "log") == []
    m.stop()  # idempotent
    assert (tmp_path / "home" / "roscore.out").is_file()


def test_nothing_listening_is_not_ready() -> None:
    assert not master_ready(f"http://127.0.0.1:{free_port()}")


@pytest.mark.usefixtures("own_env")
def test_a_taken_port_is_a_clear_error(tmp_path: Path, roscore: str) -> None:
    port = int(roscore.rsplit(":", 1)[1])  # taken by the session's roscore
    with pytest.raises(RoscertError, match=f"port {port} on 127.0.0.1 is in use"):
        RosMaster(tmp_path, port=port, timeout=5).start()
    assert master_ready(roscore)  # the running one is untouched


@pytest.mark.parametrize("kw", [{"port": 0}, {"port": 70000}, {"port": "1"}, {"timeout": 0}])
def test_bad_arguments(tmp_path: Path, kw: dict[str, object]) -> None:
    with pytest.raises(InputError):
        RosMaster(tmp_path, **kw)  # type: ignore[arg-type]


@pytest.mark.usefixtures("own_env")
def test_a_roscore_not_up_in_time_is_stopped_and_reported(tmp_path: Path) -> None:
    m = RosMaster(tmp_path, timeout=0.001)
    with pytest.raises(RoscertError, match="roscore did not come up on http://127.0.0.1:"):
        m.start()
    assert m.pid is None and not master_ready(m.uri)
    # nothing it launched lives on (a SIGINT during roslaunch's start used to orphan rosmaster)
    assert _launched_under(tmp_path / "log") == []
