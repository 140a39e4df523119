"""A whole live loop on one transport: controller + driver adapter + (simulated) robot + monitor.

Locations and topics follow the iCreate CPS (spec §2.3): the controller ``SWNODE`` reads the target
(``TARGETPOS``, ``Cart2D``; from ``/move_base_simple/goal`` as RViz's "2D Nav Goal" publishes it) and
writes velocity commands (``VELOCITY``, ``Polar2D``; ``/icreate_vel`` as ``geometry_msgs/Vector3``,
the Java shim's layout); ``MOVABLEBASE`` is the driver adapter (records each command receive) in
front of the robot (``/cmd_vel`` Twist, ``/odom`` Odometry); the user at ``EXTERNALCMD`` is any ROS
tool. All nodes share one :class:`TraceRecorder`, so the run is one :class:`~roscert.loe.Trace`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.errors import SpecError
from roscert.loe import EventRef, Topic, Trace
from roscert.physics import VelocityActuator
from roscert.ros._convert import (
    OdomSample,
    bind,
    odometry_sample,
    pose_stamped_cart2d,
    vector3_polar2d,
)
from roscert.ros._driver import HEARTBEAT, DriverAdapter, Heartbeat, heartbeat_codec
from roscert.ros._monitor import MonitorBounds, MonitorVerdict, RuntimeMonitor
from roscert.ros._runner import (
    NS_PER_S,
    Clock,
    NodeRunner,
    ReceiveInfo,
    RosData,
    TraceRecorder,
    Transport,
)
from roscert.ros._simrobot import ODOM, SimRobot
from roscert.sim import Plant


@dataclass(frozen=True)
class LoopNames:
    """ROS names of the loop (defaults as in ``docs/ros-mapping.md``)."""

    goal: str = "/move_base_simple/goal"
    velocity: str = "/icreate_vel"
    cmd_vel: str = "/cmd_vel"
    odom: str = "/odom"
    heartbeat: str = "/roscert/heartbeat"


class LiveLoop:
    """Wire ``agent`` (subscribing ``target_topic``, publishing ``velocity_topic``) to a driver
    adapter, optionally a :class:`SimRobot` (``actuator`` + ``plant``), and a runtime monitor
    (``bounds``). ``resolution`` is the grid ``1/resolution`` incoming floats are rounded to (so a
    rational command like 1/10 is received as 1/10 again, and payloads match across the wire).
    """

    def __init__(self, transport: Transport, agent: SoftwareAgent[Any], *,
                 target_topic: Topic, velocity_topic: Topic,
                 actuator: VelocityActuator | None = None, plant: Plant | None = None,
                 bounds: MonitorBounds | None = None, names: LoopNames = LoopNames(),
                 rate_hz: Fraction | int = 10, calibration: Fraction | int = 1,
                 timeout: Fraction | None = Fraction(1, 2), resolution: int | None = 10**6,
                 on_event: Callable[[Any], None] | None = None) -> None:
        if (actuator is None) != (plant is None):
            raise SpecError("a simulated robot needs both actuator and plant",
                            field="plant", allowed="both or neither")
        self.transport = transport
        self.clock = Clock(transport.now_ns)
        self.recorder = TraceRecorder(self.clock)
        goal_b = bind(target_topic, names.goal, pose_stamped_cart2d(resolution))
        vel_b = bind(velocity_topic, names.velocity, vector3_polar2d(resolution))
        hb_b = bind(HEARTBEAT, names.heartbeat, heartbeat_codec())
        self.driver = DriverAdapter(transport, vel_b, cmd_vel=names.cmd_vel, rate_hz=rate_hz,
                                    calibration=calibration, timeout=timeout, heartbeat=hb_b,
                                    recorder=self.recorder)
        b = bounds or MonitorBounds()
        if velocity_topic not in b.watched_topics:  # the driver records every command receive
            b = replace(b, watched_topics=(*b.watched_topics, velocity_topic))
        self._closing = False
        self._inbox_reported = False
        self.monitor = RuntimeMonitor(b, agents={"SWNODE": agent}, stop=self.driver.stop,
                                      arrival=self._arrival)
        self.recorder.add_listener(self.monitor.on_event)
        # any fail-safe stop (controller lost, handler failure, bad command) voids the run too
        self.driver.add_stop_listener(self._on_driver_stop)
        self.robot = (SimRobot(transport, actuator, plant, clock=self.clock, cmd_vel=names.cmd_vel,
                               odom=names.odom) if actuator is not None and plant is not None
                      else None)
        self._odom_b = bind(ODOM, names.odom, odometry_sample())
        self.odometry: list[tuple[Fraction, OdomSample]] = []
        transport.subscribe(self._odom_b, self._on_odom)
        self.runner = NodeRunner(agent, transport, [goal_b, vel_b], loc="SWNODE",
                                 recorder=self.recorder, on_failure=self._on_failure)
        self.heartbeat = Heartbeat(self.runner, hb_b)
        self.runner.wait_for_subscribers(velocity_topic, 1, 10.0)

    def _arrival(self, ref: EventRef) -> Fraction | None:
        info = self.recorder.receive_info(ref)
        return None if info is None else info.arrival

    def _now(self) -> Fraction:
        return self.clock.to_time(max(self.transport.now_ns(), self.clock.epoch_ns))

    def _on_failure(self, exc: BaseException) -> None:
        self.monitor.fail("handler", self._now(),
                          f"controller handler raised {type(exc).__name__}: {exc}")
        self.driver.on_controller_failure(exc)

    def _on_driver_stop(self, reason: str) -> None:
        if self._closing or reason.startswith("monitor:"):
            return  # a normal shutdown, or the monitor's own stop
        self.monitor.fail("controllerAlive", self._now(), f"driver stopped the robot: {reason}")

    def _on_odom(self, data: RosData, info: ReceiveInfo) -> None:
        s = self._odom_b.from_ros(data)
        t = self.clock.to_time(info.arrival_ns)
        self.odometry.append((t, s))
        self.monitor.on_odometry(t, s)

    def poll(self) -> None:
        """Let the monitor look for overdue deliveries, including a message waiting in the
        controller's inbox beyond the delivery bound (call periodically)."""
        now = self.transport.now_ns()
        self.monitor.poll(self.clock.to_time(max(now, self.clock.epoch_ns)))
        d = self.monitor.bounds.delivery
        oldest = self.runner.oldest_waiting_ns()
        if d is not None and oldest is not None and not self._inbox_reported:
            waited = Fraction(now - oldest, NS_PER_S)
            if waited > d.hi:
                self._inbox_reported = True
                self.monitor.fail("accDelDelay", self.clock.to_time(max(now, self.clock.epoch_ns)),
                                  f"a message has waited {float(waited) * 1e3:.3f} ms in the "
                                  f"controller's inbox, beyond the delivery bound "
                                  f"{float(d.hi) * 1e3:.3f} ms")

    def trace(self) -> Trace:
        return self.recorder.trace()

    def verdict(self) -> MonitorVerdict:
        return self.monitor.verdict()

    def close(self) -> None:
        """Stop the controller, send zero velocity, stop the robot simulation."""
        self._closing = True
        self.runner.close()
        self.driver.close()
        if self.robot is not None:
            self.robot.close()


@dataclass(frozen=True)
class RosExample:
    """What an example CPS hands to ``roscert run … --ros1``: the controller ``agent``, its target
    and velocity topics, the robot's ``actuator`` spec (``HwAgent``, for ``--sim-robot``) and the
    network assumption ``delivery`` (admissible delivery delays, seconds) the monitor checks.
    An example exposes it as ``ros_example() -> RosExample`` (e.g. ``roscert.robots.icreate``)."""

    agent: SoftwareAgent[Any]
    target_topic: Topic
    velocity_topic: Topic
    actuator: VelocityActuator
    delivery: QInterval | None
