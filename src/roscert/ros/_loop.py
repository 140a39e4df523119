"""A whole live loop on one transport: controller + driver adapter + (simulated) robot + monitor.

Locations and topics follow the iCreate CPS (spec §2.3): the controller ``SWNODE`` reads the target
(``TARGETPOS``, ``Cart2D``; from ``/move_base_simple/goal`` as RViz's "2D Nav Goal" publishes it) and
writes velocity commands (``VELOCITY``, ``Polar2D``; ``/icreate_vel`` as ``geometry_msgs/Vector3``,
the Java shim's layout); ``MOVABLEBASE`` is the driver adapter (records each command receive) in
front of the robot (``/cmd_vel`` Twist, ``/odom`` Odometry); the user at ``EXTERNALCMD`` is any ROS
tool. All nodes share one :class:`TraceRecorder`, so the run is one :class:`~roscert.loe.Trace`.

A live run may last hours, so its memory is bounded: the trace events and the odometry samples go
to disk as they happen — crash-safe JSON Lines (:class:`~roscert.loe.JsonlTraceWriter`,
:class:`~roscert.ros.OdometryWriter`; one flushed line each, written by the writers' own threads
so the controller's scheduler thread does no I/O) — to ``trace_file`` and ``odometry_file``
(default: a temporary directory kept while the loop object lives). In memory stay only the
windows the recorder and the monitor match events in (``horizon`` seconds), the last
:data:`SENDS_KEPT` send records, the last odometry sample and counters. :meth:`LiveLoop.trace`
and :attr:`LiveLoop.odometry` read the files back (for the end-of-run outputs).
"""

from __future__ import annotations

import logging
import os
import tempfile
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.errors import InputError, SpecError
from roscert.loe import Event, EventRef, JsonlTraceWriter, Topic, Trace, recover_jsonl
from roscert.physics import VelocityActuator
from roscert.ros._bag_trace import (
    OdometryWriter,
    OdomRecord,
    odometry_path,
    recover_odometry_jsonl,
)
from roscert.ros._convert import (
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
    SendKey,
    TraceRecorder,
    Transport,
)
from roscert.ros._simrobot import ODOM, SimRobot
from roscert.sim import Plant

_log = logging.getLogger("roscert.ros.loop")

SENDS_KEPT = 1024
"""How many :class:`~roscert.ros.NodeRunner` send records a :class:`LiveLoop` keeps
(``runner.sends``; ``runner.send_count`` counts all, ``runner.add_send_listener`` sees all)."""


@dataclass(frozen=True)
class LoopNames:
    """ROS names of the loop (defaults as in ``docs/ros-mapping.md``)."""

    goal: str = "/move_base_simple/goal"
    goal_aliases: tuple[str, ...] = ("/goal_pose",)
    """Further goal topics, read as ``goal`` is (RViz2's "2D Goal Pose" publishes ``/goal_pose``)."""
    velocity: str = "/icreate_vel"
    cmd_vel: str = "/cmd_vel"
    odom: str = "/odom"
    heartbeat: str = "/roscert/heartbeat"


REJECTS_LOGGED = 5
"""At most this many rejected goals are logged per second (the rest are counted)."""

GOAL_POLICIES = ("reject", "preempt")
"""What a :class:`LiveLoop` does with a goal that arrives while the controller is still running
the program for the previous one: ``reject`` it (one logged line; the running program goes on),
or ``preempt`` — stop the robot (zero velocity, not latched), abandon the running program's
remaining commands, reset the controller and start it on the new goal."""


@dataclass(frozen=True, slots=True)
class GoalRecord:
    """One admitted goal: its payload (``Cart2D``, metres), when it arrived (event time, s) and
    the sender's name (``None`` when the transport cannot tell)."""

    goal: Any
    arrival: Fraction
    sender: str | None


class LiveLoop:
    """Wire ``agent`` (subscribing ``target_topic``, publishing ``velocity_topic``) to a driver
    adapter, optionally a :class:`SimRobot` (``actuator`` + ``plant``), and a runtime monitor
    (``bounds``). ``resolution`` is the grid ``1/resolution`` incoming floats are rounded to (so a
    rational command like 1/10 is received as 1/10 again, and payloads match across the wire).

    ``trace_file`` / ``odometry_file`` — where the run is streamed (module docstring; an existing
    file is started afresh; ``odometry_file`` defaults to :func:`~roscert.ros.odometry_path`
    ``(trace_file)``, and is removed at :meth:`close` if no sample came); ``horizon`` — seconds
    of event time the recorder and the monitor remember per event (for linking receives to sends
    and matching delivery delays; at least the delivery bound).

    Goals: every goal topic (``names.goal`` and ``names.goal_aliases``) goes through one gate
    before the controller sees it. A goal is rejected — one warning line on the
    ``roscert.ros.loop`` logger, counted in :attr:`goals_rejected`, the controller stays alive —
    when it does not convert (NaN or ±∞, an unknown frame), when ``goal_check(goal)`` returns a
    reason (e.g. outside a certificate's target or region), when ``one_goal`` is set and a goal
    was already admitted (a certificate covers one goal from the start pose), or, with
    ``goal_policy="reject"``, while the previous program runs (:data:`GOAL_POLICIES`).
    ``odom_covariance`` is the pose covariance the simulated robot's ``/odom`` carries;
    ``odom_timeout`` (seconds) — from the first admitted goal on, a gap in odometry longer than
    this (or none at all) stops the robot and is reported as a lost robot (:attr:`lost`).
    """

    def __init__(self, transport: Transport, agent: SoftwareAgent[Any], *,
                 target_topic: Topic, velocity_topic: Topic,
                 actuator: VelocityActuator | None = None, plant: Plant | None = None,
                 bounds: MonitorBounds | None = None, names: LoopNames = LoopNames(),
                 rate_hz: Fraction | int = 10, calibration: Fraction | int = 1,
                 timeout: Fraction | None = Fraction(1, 2), resolution: int | None = 10**6,
                 on_event: Callable[[Any], None] | None = None,
                 trace_file: str | os.PathLike[str] | None = None,
                 odometry_file: str | os.PathLike[str] | None = None,
                 horizon: Fraction | int = 10,
                 goal_check: Callable[[Any], str | None] | None = None,
                 goal_policy: str = "reject", one_goal: bool = False,
                 odom_covariance: Sequence[float] | None = None,
                 odom_timeout: Fraction | None = Fraction(1)) -> None:
        if (actuator is None) != (plant is None):
            raise SpecError("a simulated robot needs both actuator and plant",
                            field="plant", allowed="both or neither")
        if goal_policy not in GOAL_POLICIES:
            raise InputError(f"goal policy {goal_policy!r} is not known", field="goal_policy",
                             allowed=", ".join(GOAL_POLICIES))
        self.transport = transport
        self.clock = Clock(transport.now_ns)
        self.goal_policy = goal_policy
        self._goal_check = goal_check
        self._one_goal = one_goal
        self._goal_lock = threading.Lock()
        self.goals: list[GoalRecord] = []
        self.goals_rejected = 0
        self._reject_window_ns = 0
        self._rejects_in_window = 0
        self._rejects_unlogged = 0
        self.lost: str | None = None
        self._odom_timeout_ns = (None if odom_timeout is None
                                 else round(Fraction(odom_timeout) * NS_PER_S))
        self._last_odom_ns: int | None = None
        self._spool: tempfile.TemporaryDirectory[str] | None = None
        if trace_file is None:
            self._spool = tempfile.TemporaryDirectory(prefix="roscert-run-")
            trace_file = Path(self._spool.name) / "run.jsonl"
        self.trace_file = Path(trace_file)
        self.odometry_file = (Path(odometry_file) if odometry_file is not None
                              else odometry_path(self.trace_file))
        self._files_lock = threading.Lock()
        self._files_open = True
        self._trace_w = JsonlTraceWriter(self.trace_file, replace=True, background=True)
        self._odom_w = OdometryWriter(self.odometry_file, replace=True, background=True)
        self.odometry_count = 0
        self._last_odom: OdomRecord | None = None
        self.recorder = TraceRecorder(self.clock, retain=False, horizon=horizon,
                                      replay=self._stored_events)
        self.recorder.add_listener(self._write_event, linked=True)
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
                                      arrival=self._arrival, horizon=horizon)
        self.recorder.add_listener(self.monitor.on_event)
        # any fail-safe stop (controller lost, handler failure, bad command) voids the run too
        self.driver.add_stop_listener(self._on_driver_stop)
        self.robot = (SimRobot(transport, actuator, plant, clock=self.clock, cmd_vel=names.cmd_vel,
                               odom=names.odom, pose_covariance=odom_covariance)
                      if actuator is not None and plant is not None else None)
        self._odom_b = bind(ODOM, names.odom, odometry_sample())
        transport.subscribe(self._odom_b, self._on_odom)
        self.runner = NodeRunner(agent, transport, [goal_b, vel_b], loc="SWNODE",
                                 recorder=self.recorder, on_failure=self._on_failure,
                                 sends_kept=SENDS_KEPT, external=(target_topic,))
        self._goal_b = goal_b
        self.target_topic = target_topic
        self.goal_bindings = [replace(goal_b, ros_name=name)
                              for name in dict.fromkeys((names.goal, *names.goal_aliases))]
        for gb in self.goal_bindings:
            transport.subscribe(gb, self._on_goal)
        self.heartbeat = Heartbeat(self.runner, hb_b)
        self.runner.wait_for_subscribers(velocity_topic, 1, 10.0)

    # -- streaming -------------------------------------------------------------------------------

    def _write_event(self, ev: Event, key: SendKey | None) -> None:
        with self._files_lock:  # events recorded after close() (late deliveries) are dropped
            if self._files_open:
                self._trace_w.write(ev)

    def _stored_events(self) -> Iterator[Event]:
        self._trace_w.flush(sync=False)
        return iter(recover_jsonl(self.trace_file).trace)

    @property
    def odometry(self) -> list[OdomRecord]:
        """Every odometry sample ``(t, sample)`` received so far (arrival order), read back from
        :attr:`odometry_file`."""
        if self.odometry_count == 0:
            return []
        self._odom_w.flush(sync=False)
        return list(recover_odometry_jsonl(self.odometry_file).odometry)

    @property
    def last_odometry(self) -> OdomRecord | None:
        """The latest odometry sample ``(t, sample)``, or ``None``."""
        return self._last_odom

    def retained(self) -> int:
        """How many per-event objects the loop holds in memory (recorder, monitor, send
        records): bounded by the event rate times ``horizon``, not by the run's length."""
        return self.recorder.retained() + self.monitor.retained() + len(self.runner.sends)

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

    # -- goals ----------------------------------------------------------------------------------

    def _reject(self, reason: str, info: ReceiveInfo) -> None:
        self.goals_rejected += 1
        # a flood of goals must not become a flood of log lines: at most REJECTS_LOGGED a
        # second, the rest counted into the next line
        now = info.arrival_ns
        if now - self._reject_window_ns >= NS_PER_S:
            self._reject_window_ns, self._rejects_in_window = now, 0
        self._rejects_in_window += 1
        if self._rejects_in_window > REJECTS_LOGGED:
            self._rejects_unlogged += 1
            return
        who = f" from {info.sender}" if info.sender else ""
        more = (f" ({self._rejects_unlogged} more rejected since the last line)"
                if self._rejects_unlogged else "")
        self._rejects_unlogged = 0
        _log.warning("goal rejected%s: %s%s", who, reason, more)

    def _on_goal(self, data: RosData, info: ReceiveInfo) -> None:
        """The goal gate (class docstring): admit, reject or preempt."""
        try:
            goal = self._goal_b.from_ros(data)
        except (InputError, KeyError, TypeError, ValueError) as exc:
            self._reject(str(exc), info)
            return
        reason = self._goal_check(goal) if self._goal_check is not None else None
        if reason is not None:
            self._reject(reason, info)
            return
        with self._goal_lock:
            if self._closing or self.runner.failed is not None:
                self._reject("the controller has stopped", info)
                return
            if self._one_goal and self.goals:
                self._reject("the certificate covers one goal from the start pose, and one was "
                             "already run (start a new run from the start pose)", info)
                return
            busy = not self.runner.idle
            if busy and self.goal_policy == "reject":
                self._reject("the program for the previous goal is still running "
                             "(goal policy reject)", info)
                return
            self.goals.append(GoalRecord(goal, self.clock.to_time(info.arrival_ns), info.sender))
            if busy:
                self.runner.restart(self.target_topic, data, info,
                                    before=lambda: self.driver.halt("goal preempted"))
                _log.warning("goal (%s, %s) preempts the running program: the robot is stopped "
                             "first (goal policy preempt)", float(goal.x), float(goal.y))
            else:
                self.runner.inject(self.target_topic, data, info)

    @property
    def goal_done(self) -> bool:
        """A goal was admitted and the controller has sent every command of its program."""
        return bool(self.goals) and self.runner.idle and self.runner.failed is None

    def last_send_time(self) -> Fraction | None:
        """Event time (s) of the controller's latest send, or ``None``."""
        return self.runner.sends[-1].event.time if self.runner.sends else None

    def _on_odom(self, data: RosData, info: ReceiveInfo) -> None:
        s = self._odom_b.from_ros(data)
        t = self.clock.to_time(info.arrival_ns)
        with self._files_lock:
            if self._files_open:
                self._odom_w.on_sample(t, s)
                self._last_odom = (t, s)
                self._last_odom_ns = info.arrival_ns
                self.odometry_count += 1
        self.monitor.on_odometry(t, s)

    def poll(self) -> None:
        """Let the monitor look for overdue deliveries, including a message waiting in the
        controller's inbox beyond the delivery bound (call periodically)."""
        now = self.transport.now_ns()
        # from the first goal on, odometry must keep coming (a robot that never reports is lost)
        last = self._last_odom_ns
        if last is None and self.goals:
            last = self.clock.to_ns(self.goals[0].arrival)
        if (self._odom_timeout_ns is not None and last is not None and self.lost is None
                and now - last > self._odom_timeout_ns):
            self.robot_lost(f"no odometry for {(now - last) / NS_PER_S:.3f} s (more than "
                            f"{self._odom_timeout_ns / NS_PER_S:g} s)")
        self.recorder.release_held(self.clock.to_time(max(now, self.clock.epoch_ns)))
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

    def status(self) -> str:
        """One line on the run's state, for a live status display: the goal and the program's
        state, the events so far, the latest odometry pose, the monitor's verdict."""
        if not self.goals:
            state = "waiting for a goal"
        else:
            g = self.goals[-1].goal
            state = (f"goal ({float(g.x):g}, {float(g.y):g}) "
                     f"{'program sent' if self.goal_done else 'program running'}")
        if self.lost is not None:
            state = f"robot stopped, peer lost: {self.lost}"
        odo = self._last_odom
        pose = (f"odom ({float(odo[1].x):.3f}, {float(odo[1].y):.3f}) m" if odo is not None
                else "no odometry")
        v = self.monitor.verdict()
        monitor = "ok" if v.valid else f"VOID ({v.first.assumption if v.first else '?'})"
        return (f"{state} | {self.recorder.event_count} events | {pose} | monitor {monitor}"
                f"{f' | {self.goals_rejected} rejected' if self.goals_rejected else ''}")

    def robot_lost(self, reason: str) -> None:
        """A peer the run depends on is gone (the robot's odometry stopped, the ROS master
        died): stop the robot (zero velocity, latched) and void the run. First call counts."""
        if self.lost is not None:
            return
        self.lost = reason
        self.driver.stop(f"peer lost: {reason}")

    def trace(self) -> Trace:
        """The run's trace so far, read back from :attr:`trace_file` (plus receives still waiting
        for their send to be recorded)."""
        return self.recorder.trace()

    def verdict(self) -> MonitorVerdict:
        return self.monitor.verdict()

    def close(self) -> None:
        """Stop the controller, send zero velocity, stop the robot simulation; then write the
        last events and close the files (an odometry file without samples is removed).
        Idempotent; :meth:`trace` and :attr:`odometry` still read the files afterwards."""
        self._closing = True
        self.runner.close()
        self.driver.close()
        if self.robot is not None:
            self.robot.close()
        self.recorder.release_held()
        with self._files_lock:
            was_open, self._files_open = self._files_open, False
        if was_open:
            self._trace_w.close()
            self._odom_w.close()
            if self.odometry_count == 0:
                self.odometry_file.unlink(missing_ok=True)


    def discard(self) -> None:
        """:meth:`close`, then remove the temporary directory the loop streamed to when no
        ``trace_file`` was given (the end of a run, once its outputs are written). Idempotent."""
        self.close()
        if self._spool is not None:
            self._spool.cleanup()
            self._spool = None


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
