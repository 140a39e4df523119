"""The ROS 1 back end against a REAL roscore (fixture in conftest.py): runner, driver adapter,
runtime monitor, and a plain ROS tool (``rostopic pub``) as an outside peer."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import pytest

from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import EventKind, Topic
from roscert.ros._convert import (
    OdomSample,
    bind,
    pose_stamped_cart2d,
    twist_polar2d,
    vector3_cart2d,
    vector3_polar2d,
)
from roscert.ros._driver import HEARTBEAT, DriverAdapter, Heartbeat, heartbeat_codec
from roscert.ros._monitor import MonitorBounds, OdomBox, RuntimeMonitor
from roscert.ros._ros1 import Ros1Transport
from roscert.ros._runner import Clock, NodeRunner, ReceiveInfo, RosData, TraceRecorder

pytestmark = pytest.mark.ros

TARGET = Topic("TARGETPOS", Cart2D)
VEL = Topic("VELOCITY", Polar2D)


def _wait(cond: Callable[[], bool], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


def _collect(tr: Ros1Transport, binding: Any) -> list[tuple[RosData, ReceiveInfo]]:
    got: list[tuple[RosData, ReceiveInfo]] = []
    tr.subscribe(binding, lambda d, i: got.append((d, i)))
    return got


def _agent(program: Any, proc: Fraction = Fraction(1, 1000),
           acc: Fraction = Fraction(2, 1000)) -> SoftwareAgent[None]:
    return SoftwareAgent(PureHandler(TARGET, VEL, program), None, (TARGET,), (VEL,), proc, acc)


def test_runner_on_ros1_delays_trace_and_causes(ros1: Ros1Transport) -> None:
    rec = TraceRecorder(Clock(ros1.now_ns))
    b_goal = bind(TARGET, "/t1/goal", pose_stamped_cart2d())
    b_vel = bind(VEL, "/t1/vel", vector3_polar2d())
    delays = [Fraction(0), Fraction(15, 1000), Fraction(5, 1000)]
    runner = NodeRunner(_agent(lambda c: [(d, Polar2D(c.x, c.y + i)) for i, d in
                                          enumerate(delays)]),
                        ros1, [b_goal, b_vel], recorder=rec)
    # a second location receiving the velocity topic, recorded in the same trace
    sink = DriverAdapter(ros1, b_vel, cmd_vel="/t1/cmd_vel", timeout=None, recorder=rec)
    ros1.advertise(b_goal)
    assert runner.wait_for_subscribers(VEL) and ros1.wait_for_subscribers(b_goal, 1, 5)
    ros1.publish(b_goal, b_goal.to_ros(Cart2D(Fraction(1, 2), Fraction(-1, 4))))
    assert _wait(lambda: len(rec.trace().at("MOVABLEBASE")) == 3)
    runner.close()
    sink.close()
    trace = rec.trace()
    sw = list(trace.at("SWNODE"))
    assert [e.kind for e in sw] == [EventKind.RECEIVE] + [EventKind.SEND] * 3
    assert sw[0].message.payload == Cart2D(Fraction(1, 2), Fraction(-1, 4))
    t0 = sw[0].time + Fraction(1, 1000)
    acc = Fraction(0)
    for e, d in zip(sw[1:], delays, strict=True):
        acc += d
        assert abs(e.time - (t0 + acc)) < Fraction(3, 1000)
    hw = list(trace.at("MOVABLEBASE"))
    # each hardware receive is linked to the controller's send that delivered it (FIFO TCPROS)
    assert [e.cause for e in hw] == [e.ref for e in sw[1:]]
    assert [e.message.payload for e in hw] == [e.message.payload for e in sw[1:]]
    assert all(r.time > s.time for r, s in zip(hw, sw[1:], strict=True))


def test_driver_keepalive_calibration_and_zero_on_close(ros1: Ros1Transport) -> None:
    b_vel = bind(VEL, "/t2/vel", vector3_polar2d())
    ros1.advertise(b_vel)
    drv = DriverAdapter(ros1, b_vel, cmd_vel="/t2/cmd_vel", rate_hz=50,
                        calibration=Fraction(21, 20), timeout=None)
    twists = _collect(ros1, bind(Topic("T", Polar2D), "/t2/cmd_vel", twist_polar2d()))
    assert ros1.wait_for_subscribers(b_vel, 1, 5)
    assert ros1.wait_for_subscribers(drv.twist_binding, 1, 5)
    ros1.publish(b_vel, b_vel.to_ros(Polar2D(Fraction(1, 10), Fraction(1, 2))))
    assert _wait(lambda: any(d["linear"]["x"] > 0 for d, _ in twists))
    start = len(twists)
    time.sleep(0.3)
    repeats = [d for d, _ in twists[start:]]
    # 50 Hz for 0.3 s: about 15 repeats of the calibrated command (1.05 x)
    assert 10 <= len(repeats) <= 20
    # the command arrived as the float64 0.1 (exactly Fraction(0.1)); scaling is exact
    assert all(d["linear"]["x"] == float(Fraction(0.1) * Fraction(21, 20)) for d in repeats)
    assert all(d["angular"]["z"] == float(Fraction(1, 2) * Fraction(21, 20)) for d in repeats)
    drv.close()
    assert _wait(lambda: twists[-1][0]["linear"]["x"] == 0.0 and twists[-1][0]["angular"]["z"] == 0.0)


def test_driver_stops_on_controller_loss_and_heartbeat_keeps_it(ros1: Ros1Transport) -> None:
    b_vel = bind(VEL, "/t3/vel", vector3_polar2d())
    b_hb = bind(HEARTBEAT, "/t3/heartbeat", heartbeat_codec())
    runner = NodeRunner(_agent(lambda c: [(Fraction(0), Polar2D(Fraction(1, 5), Fraction(0)))]),
                        ros1, [bind(TARGET, "/t3/goal", vector3_cart2d()), b_vel])
    Heartbeat(runner, b_hb, period=Fraction(1, 20))
    drv = DriverAdapter(ros1, b_vel, cmd_vel="/t3/cmd_vel", rate_hz=20,
                        timeout=Fraction(3, 10), heartbeat=b_hb)
    assert ros1.wait_for_subscribers(b_hb, 1, 5)
    time.sleep(0.5)  # longer than the timeout: heartbeats keep the driver going
    assert drv.stopped_reason is None
    runner.close()  # the controller dies: heartbeats stop
    assert _wait(lambda: drv.stopped_reason is not None, 2.0)
    assert "controller lost" in (drv.stopped_reason or "")
    assert drv.current == Polar2D(0, 0)
    drv.close()


def test_handler_exception_stops_robot(ros1: Ros1Transport) -> None:
    b_goal = bind(TARGET, "/t4/goal", vector3_cart2d())
    b_vel = bind(VEL, "/t4/vel", vector3_polar2d())
    drv = DriverAdapter(ros1, b_vel, cmd_vel="/t4/cmd_vel", timeout=None)

    def program(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
        if c.x < 0:
            raise ValueError("negative target")
        return [(Fraction(0), Polar2D(Fraction(1, 10), Fraction(0)))]

    runner = NodeRunner(_agent(program), ros1, [b_goal, b_vel],
                        on_failure=drv.on_controller_failure)
    ros1.advertise(b_goal)
    assert ros1.wait_for_subscribers(b_goal, 1, 5) and runner.wait_for_subscribers(VEL)
    ros1.publish(b_goal, b_goal.to_ros(Cart2D(Fraction(1), Fraction(0))))
    # 1/10 crosses the wire as the float64 0.1, i.e. exactly Fraction(0.1) without a grid
    assert _wait(lambda: drv.current == Polar2D(Fraction(0.1), Fraction(0)))
    ros1.publish(b_goal, b_goal.to_ros(Cart2D(Fraction(-1), Fraction(0))))
    assert _wait(lambda: drv.stopped_reason is not None)
    assert "ValueError" in (drv.stopped_reason or "") and drv.current == Polar2D(0, 0)
    runner.close()
    drv.close()


def test_monitor_voids_on_late_send_and_odometry_breach(ros1: Ros1Transport) -> None:
    rec = TraceRecorder(Clock(ros1.now_ns))
    b_goal = bind(TARGET, "/t5/goal", vector3_cart2d())
    b_vel = bind(VEL, "/t5/vel", vector3_polar2d())

    def slow(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
        time.sleep(0.02)  # takes 20 ms, but the agent claims procTime = 1 ms
        return [(Fraction(0), Polar2D(Fraction(1, 10), Fraction(0)))]

    agent = _agent(slow)
    drv = DriverAdapter(ros1, b_vel, cmd_vel="/t5/cmd_vel", timeout=None, recorder=rec)
    mon = RuntimeMonitor(MonitorBounds(delivery=QInterval(Fraction(0), Fraction(1, 10)),
                                       odometry=OdomBox(QInterval(-1, 1), QInterval(-1, 1))),
                         agents={"SWNODE": agent}, stop=drv.stop)
    rec.add_listener(mon.on_event)
    runner = NodeRunner(agent, ros1, [b_goal, b_vel], recorder=rec)
    ros1.advertise(b_goal)
    assert ros1.wait_for_subscribers(b_goal, 1, 5) and runner.wait_for_subscribers(VEL)
    ros1.publish(b_goal, b_goal.to_ros(Cart2D(Fraction(1), Fraction(0))))
    assert _wait(lambda: not mon.verdict().valid)
    v = mon.verdict()
    assert v.first is not None and v.first.assumption == "timingAcc"
    assert _wait(lambda: drv.stopped_reason is not None)  # stop() follows the verdict
    assert "monitor: timingAcc" in (drv.stopped_reason or "")
    assert _wait(lambda: len(rec.trace().at("MOVABLEBASE")) == 1)
    assert mon.verdict().checked_receives == 1  # the driver's receive, delay well within 100 ms
    assert drv.current == Polar2D(0, 0)  # stopped, whichever of command and stop came first
    mon.on_odometry(Fraction(1), OdomSample(Fraction(2), Fraction(0), Fraction(0), Fraction(0),
                                            Fraction(0), 0))
    assert [b.assumption for b in mon.verdict().breaches] == ["timingAcc", "odomEnvelope"]
    runner.close()
    drv.close()


def test_rostopic_pub_goal_reaches_runner(ros1: Ros1Transport) -> None:
    """An outside ROS tool publishes an RViz-style goal; the runner receives it (cause unknown)."""
    b_goal = bind(TARGET, "/t6/move_base_simple/goal", pose_stamped_cart2d())
    b_vel = bind(VEL, "/t6/vel", vector3_polar2d())
    runner = NodeRunner(_agent(lambda c: [(Fraction(0), Polar2D(c.x, c.y))]), ros1,
                        [b_goal, b_vel])
    got = _collect(ros1, b_vel)
    pub = subprocess.run(
        ["rostopic", "pub", "-1", "/t6/move_base_simple/goal", "geometry_msgs/PoseStamped",
         "{header: {frame_id: map}, pose: {position: {x: 1.0, y: -0.5}, orientation: {w: 1.0}}}"],
        env=os.environ.copy(), capture_output=True, timeout=30)
    assert pub.returncode == 0, pub.stderr
    assert _wait(lambda: bool(got))
    assert got[0][0]["x"] == 1.0 and got[0][0]["y"] == -0.5
    ev = runner.recorder.trace().at("SWNODE")[0]
    assert ev.cause is None
    info = runner.recorder.receive_info(ev.ref)
    assert info is not None and info.sender is not None and info.sender.startswith("/rostopic")
    runner.close()
