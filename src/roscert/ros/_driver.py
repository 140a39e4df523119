"""Driver adapter for differential-drive robots (the Java shim's ``ICreateDriverNoRep``, spec §4.7).

The controller publishes a velocity command (``Polar2D``: linear m/s, angular rad/s) only when it
changes; real Create/TurtleBot drivers stop the robot when no ``geometry_msgs/Twist`` arrives within
about 100 ms. The adapter therefore

* subscribes to the controller's velocity topic, records each command as a receive event of the
  hardware agent's location (``MOVABLEBASE``; ROSCoq's ``HwAgent`` has only receive events),
* publishes ``Twist`` on ``/cmd_vel`` at once and then repeats the last command at ``rate_hz``
  (default 10 Hz),
* scales both components by ``calibration`` (exact rational; the Java shim hard-coded an
  undocumented 1.05, here the default is 1),
* sends zero velocity — and keeps sending it — on :meth:`close`, on :meth:`stop` (called by the
  controller's runner when its handler raises, and by the runtime monitor), and when the controller
  is lost: no command and no heartbeat within ``timeout`` seconds. A stop is latched: later commands
  are ignored (logged) until :meth:`reset`, because a run that has stopped is no longer the
  certified one.

:class:`Heartbeat` publishes the controller's liveness (``std_msgs/Header``) from the controller
runner's own scheduler thread, so a handler stuck in a loop stops the heartbeat too. Heartbeats are
transport-level and are not events of the trace.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from roscert.errors import InputError
from roscert.geometry import Polar2D
from roscert.loe import Topic, mk_imm_mesg
from roscert.ros._convert import Codec, bind, ns_to_stamp, twist_polar2d
from roscert.ros._runner import (
    NS_PER_S,
    NodeRunner,
    ReceiveInfo,
    RosData,
    Scheduler,
    TopicBinding,
    TraceRecorder,
    Transport,
)

_log = logging.getLogger("roscert.ros.driver")

CMD_VEL = Topic("CMD_VEL", Polar2D)
"""The driver's output topic (not a ROSCoq topic: the Twist stream is internal to ``MOVABLEBASE``)."""

HEARTBEAT = Topic("HEARTBEAT", dict)

_SHUTDOWN = "driver shutdown"


def heartbeat_codec() -> Codec:
    """``std_msgs/Header`` carrying the sender's monotonic stamp and its location name."""
    return Codec("std_msgs/Header", lambda d: dict(d), lambda d: dict(d))


def _positive(value: Fraction | int, name: str, unit: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (int, Fraction)) or value <= 0:
        raise InputError(f"{name} must be a positive rational, got {value!r}", field=name,
                         allowed=f"Fraction > 0 ({unit})")
    return Fraction(value)


class Heartbeat:
    """Publish a heartbeat on ``binding`` every ``period`` seconds from ``runner``'s scheduler
    thread (so it stops when the runner fails, stops or hangs)."""

    def __init__(self, runner: NodeRunner[Any], binding: TopicBinding, *,
                 period: Fraction = Fraction(1, 10)) -> None:
        self._period_ns = round(_positive(period, "period", "seconds") * NS_PER_S)
        self._runner = runner
        self._binding = binding
        runner.transport.advertise(binding)
        self._next = runner.transport.now_ns()
        runner.scheduler.call_at(self._next, self._beat)

    def _beat(self, now: int) -> None:
        if self._runner.failed is not None:
            return
        self._runner.transport.publish(self._binding, {
            "stamp": ns_to_stamp(now), "frame_id": str(self._runner.loc)})
        self._next += self._period_ns
        self._runner.scheduler.call_at(max(self._next, now + 1), self._beat)


class DriverAdapter:
    """Velocity commands → a ``Twist`` keep-alive stream, with fail-safe stops (module docstring).

    * ``command`` — binding of the controller's velocity topic (e.g. ``VELOCITY`` on
      ``/icreate_vel`` as ``geometry_msgs/Vector3``);
    * ``cmd_vel`` — ROS name of the driver's Twist topic (default ``/cmd_vel``);
    * ``rate_hz`` — repeat rate (exact rational, Hz, default 10);
    * ``calibration`` — factor applied to both components (default 1; the paper's driver used 1.05);
    * ``timeout`` — seconds without command or heartbeat after which the controller counts as lost
      (``None``: never); the clock starts at construction;
    * ``heartbeat`` — binding of the controller's heartbeat topic, or ``None``;
    * ``recorder``/``loc`` — where command receives are recorded (location ``MOVABLEBASE``).
    """

    def __init__(self, transport: Transport, command: TopicBinding, *,
                 cmd_vel: str = "/cmd_vel", rate_hz: Fraction | int = 10,
                 calibration: Fraction | int = 1, timeout: Fraction | int | None = Fraction(1, 2),
                 heartbeat: TopicBinding | None = None, recorder: TraceRecorder | None = None,
                 loc: str = "MOVABLEBASE") -> None:
        self.transport = transport
        self.loc = loc
        self.recorder = recorder
        self.calibration = _positive(calibration, "calibration", "dimensionless")
        self._period_ns = round(NS_PER_S / _positive(rate_hz, "rate_hz", "Hz"))
        self._timeout_ns = (None if timeout is None
                            else round(_positive(timeout, "timeout", "seconds") * NS_PER_S))
        self._command = command
        self._twist = bind(CMD_VEL, cmd_vel, twist_polar2d())
        self._lock = threading.Lock()
        # held from reading the command in force to publishing it: without it a keep-alive tick
        # that read the old command could publish it just after a stop's zero Twist
        self._send_lock = threading.RLock()
        self._current: Polar2D[Fraction] = Polar2D(Fraction(0), Fraction(0))
        self._last_seen = transport.now_ns()
        self.stopped_reason: str | None = None
        self.twists_sent = 0
        self._stop_listeners: list[Callable[[str], None]] = []
        transport.advertise(self._twist)
        transport.subscribe(command, self._on_command)
        if heartbeat is not None:
            transport.subscribe(heartbeat, self._on_heartbeat)
        self._sched = Scheduler(transport.now_ns, spin_ns=0, name=f"roscert-driver-{loc}")
        self._next = transport.now_ns()
        self._sched.call_at(self._next, self._tick)

    @property
    def twist_binding(self) -> TopicBinding:
        return self._twist

    @property
    def current(self) -> Polar2D[Fraction]:
        """The command being repeated (after calibration), m/s and rad/s."""
        with self._lock:
            return self._current

    def _on_heartbeat(self, data: RosData, info: ReceiveInfo) -> None:
        with self._lock:
            self._last_seen = max(self._last_seen, info.arrival_ns)

    def _on_command(self, data: RosData, info: ReceiveInfo) -> None:
        try:
            cmd = self._command.from_ros(data)
            if self.recorder is not None:
                self.recorder.record_receive(self.loc, info.arrival_ns,
                                             mk_imm_mesg(self._command.topic, cmd),
                                             ros_name=self._command.ros_name, info=info)
            scaled = Polar2D(cmd.rad * self.calibration, cmd.theta * self.calibration)
        except Exception as exc:  # noqa: BLE001 — any bad command must stop the robot
            self.stop(f"bad velocity command: {exc}")
            return
        with self._send_lock:
            with self._lock:
                self._last_seen = max(self._last_seen, info.arrival_ns)
                stopped = self.stopped_reason
                if stopped is None:
                    self._current = scaled
            if stopped is None:
                self._send(scaled)
        if stopped is not None:
            _log.warning("ignoring command %s: driver stopped (%s)", cmd, stopped)

    def _send(self, cmd: Polar2D[Fraction]) -> None:
        self.transport.publish(self._twist, self._twist.to_ros(cmd))
        self.twists_sent += 1

    def _tick(self, now: int) -> None:
        lost = False
        with self._send_lock:
            with self._lock:
                if (self._timeout_ns is not None and self.stopped_reason is None
                        and now - self._last_seen > self._timeout_ns):
                    lost = True
                cmd = self._current
            if not lost:
                self._send(cmd)
        if lost:
            self.stop(f"controller lost: no command or heartbeat for more than "
                      f"{self._timeout_ns / NS_PER_S if self._timeout_ns else 0} s")
        self._next += self._period_ns
        if self._sched.running:
            self._sched.call_at(max(self._next, now + 1), self._tick)

    def stop(self, reason: str) -> None:
        """Latch a stop: publish zero velocity now and repeat it at the keep-alive rate."""
        with self._send_lock:
            with self._lock:
                first = self.stopped_reason is None
                if first:
                    self.stopped_reason = reason
                self._current = Polar2D(Fraction(0), Fraction(0))
            self._send(Polar2D(Fraction(0), Fraction(0)))  # zero velocity first, then the words
        if first:
            # the normal end of a run is not a warning
            _log.log(logging.INFO if reason == _SHUTDOWN else logging.WARNING,
                     "driver %s stops the robot: %s", self.loc, reason)
            for fn in list(self._stop_listeners):
                fn(reason)

    def halt(self, reason: str) -> None:
        """Publish zero velocity now and repeat it, *without* latching a stop: the next
        command is obeyed (a goal policy ends one program before starting the next)."""
        with self._send_lock:
            with self._lock:
                self._current = Polar2D(Fraction(0), Fraction(0))
            self._send(Polar2D(Fraction(0), Fraction(0)))
        _log.warning("driver %s halts the robot: %s", self.loc, reason)

    def add_stop_listener(self, fn: Callable[[str], None]) -> None:
        """Call ``fn(reason)`` once, when a stop is first latched (after the zero Twist went out)."""
        self._stop_listeners.append(fn)

    def on_controller_failure(self, exc: BaseException) -> None:
        """For :class:`~roscert.ros._runner.NodeRunner`'s ``on_failure``."""
        self.stop(f"controller handler raised {type(exc).__name__}: {exc}")

    def reset(self) -> None:
        """Clear a latched stop (a new, uncertified episode starts)."""
        with self._lock:
            self.stopped_reason = None
            self._last_seen = self.transport.now_ns()

    def close(self) -> None:
        """Stop the robot (zero Twist) and stop repeating."""
        self.stop(_SHUTDOWN)
        self._sched.stop()
        # rospy publishes asynchronously: give the zero Twist time to leave before unregistering
        threading.Event().wait(0.1)
