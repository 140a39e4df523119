"""The goal gate and the status line of :class:`roscert.ros.LiveLoop`, in process on the
in-memory transport (the live back ends are tested in test_ros2.py and test_ros1_run.py)."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from fractions import Fraction
from typing import Any

import pytest

from roscert.geometry import Cart2D
from roscert.ros import LiveLoop, MemoryTransport, MonitorBounds
from roscert.ros._convert import Codec, bind
from roscert.ros._runner import ReceiveInfo


def _goal(x: float, y: float, frame: str = "map") -> dict[str, Any]:
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame},
            "pose": {"position": {"x": x, "y": y, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}


@pytest.fixture
def loop() -> Iterator[Any]:
    from roscert.robots.icreate import ros_example

    ex = ros_example()
    tr = MemoryTransport()
    lp = LiveLoop(tr, ex.agent, target_topic=ex.target_topic, velocity_topic=ex.velocity_topic,
                  bounds=MonitorBounds(delivery=ex.delivery), timeout=None, odom_timeout=None,
                  goal_check=lambda g: None if g.x < 10 else "too far (test check)")
    yield lp
    lp.discard()


def _send(lp: Any, name: str, data: dict[str, Any]) -> None:
    raw = bind(lp.target_topic, name, Codec("geometry_msgs/PoseStamped", dict, dict))
    lp.transport.advertise(raw)
    lp.transport.publish(raw, data)


def test_bad_goals_are_rejected_and_a_good_one_runs(loop: Any,
                                                     caplog: pytest.LogCaptureFixture) -> None:
    assert loop.status().startswith("waiting for a goal | 0 events")
    _send(loop, "/goal_pose", _goal(math.nan, 0.0))
    _send(loop, "/move_base_simple/goal", _goal(1.0, 0.0, "base_link"))
    _send(loop, "/goal_pose", _goal(20.0, 0.0))
    assert loop.goals_rejected == 3 and not loop.goals
    assert [r.getMessage().split(": ", 1)[1] for r in caplog.records
            if "goal rejected" in r.getMessage()][:1] == [
        "position.x must be finite, got nan (allowed: finite float)"]
    assert "too far (test check)" in caplog.text and "'base_link'" in caplog.text
    _send(loop, "/goal_pose", _goal(0.5, 0.0))
    assert [g.goal for g in loop.goals] == [Cart2D(Fraction(1, 2), Fraction(0))]
    deadline = time.monotonic() + 10
    while loop.recorder.event_count < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    s = loop.status()
    assert s.startswith("goal (0.5, 0) program running") and "monitor ok" in s, s
    assert "3 rejected" in s
    # busy: policy reject refuses a second goal while the program runs
    _send(loop, "/move_base_simple/goal", _goal(0.2, 0.0))
    assert loop.goals_rejected == 4 and len(loop.goals) == 1
    assert "still running" in caplog.text


def test_rejections_are_logged_at_most_five_a_second(loop: Any,
                                                     caplog: pytest.LogCaptureFixture) -> None:
    cb = loop._on_goal
    t0 = time.monotonic_ns()
    for k in range(50):
        cb(_goal(math.inf, 0.0), ReceiveInfo("/flood", k, t0 + k * 1000))
    lines = [r for r in caplog.records if "goal rejected" in r.getMessage()]
    assert loop.goals_rejected == 50 and len(lines) == 5
    cb(_goal(math.inf, 0.0), ReceiveInfo("/flood", 50, t0 + 2 * 10**9))
    last = [r.getMessage() for r in caplog.records if "goal rejected" in r.getMessage()][-1]
    assert "(45 more rejected since the last line)" in last, last
