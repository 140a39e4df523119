"""A live run's memory is bounded: what the recorder, the monitor, the simulated robot and the loop
keep does not grow with the run's length (counted, not timed), and what they stream to disk reads
back whole."""

from __future__ import annotations

import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.errors import SpecError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Event, EventKind, Topic, mk_imm_mesg, read_jsonl
from roscert.physics import PiecewisePolynomial, UnicyclePath, VelocityActuator, polar_components
from roscert.ros import (
    LiveLoop,
    MemoryTransport,
    MonitorBounds,
    OdometryWriter,
    OdomSample,
    ReceiveInfo,
    RecordingTransport,
    RuntimeMonitor,
    SimRobot,
    TraceRecorder,
    bind,
    pose_stamped_cart2d,
    read_odometry_jsonl,
    recover_odometry_jsonl,
    twist_polar2d,
)
from roscert.ros._bag import SEEN_KEPT
from roscert.ros._monitor import MAX_BREACHES
from roscert.ros._runner import Clock, SendKey
from roscert.sim import make_plant

Q = Fraction
T = Topic("T", Fraction)
TARGET = Topic("TARGETPOS", Cart2D)
VEL = Topic("VELOCITY", Polar2D)


def _send_receive_blocks(rec: TraceRecorder, mon: RuntimeMonitor, clock: Clock, start: int,
                         n: int) -> None:
    """``n`` blocks, 1/10 s apart: a receive that races ahead of its send (held back), the send,
    and a receive at a second location 1 ms later; all on one expected link."""
    for k in range(start, start + n):
        ns = clock.epoch_ns + k * 100_000_000
        key = SendKey("/me", "/t", k)
        info = ReceiveInfo("/me", k, ns)
        rec.record_receive("A", ns, mk_imm_mesg(T, Q(k)), ros_name="/t", info=info)
        rec.record_send("S", ns, mk_imm_mesg(T, Q(k)), start_index=0, cause=None, key=key)
        rec.record_receive("B", ns + 1_000_000, mk_imm_mesg(T, Q(k)), ros_name="/t",
                           info=ReceiveInfo("/me", k, ns + 1_000_000))


def test_recorder_and_monitor_retain_a_constant_number_of_objects() -> None:
    clock = Clock(lambda: 0, 0)
    written: list[Event] = []
    rec = TraceRecorder(clock, retain=False, horizon=1, replay=lambda: list(written))
    rec.expect_sends("/me", "/t")
    mon = RuntimeMonitor(MonitorBounds(delivery=QInterval(Q(0), Q(1, 100)),
                                       watched_topics=(T,)), horizon=1)
    rec.add_listener(mon.on_event)
    rec.add_listener(lambda e, k: written.append(e), linked=True)
    _send_receive_blocks(rec, mon, clock, 0, 100)
    kept = (rec.retained(), mon.retained())
    _send_receive_blocks(rec, mon, clock, 100, 900)
    # ten times the run, the same number of objects: only the last second is remembered
    assert (rec.retained(), mon.retained()) == kept
    # per block of the last second (12 blocks, boundaries included): a few keys and records
    assert 0 < kept[0] <= 6 * 12 and 0 < kept[1] <= 8 * 12
    v = mon.verdict()
    assert v.valid, v.breaches
    assert (v.checked_receives, v.unchecked_receives) == (2000, 0)
    # every event reached the linked listener once, the raced receive linked to its send
    assert len(written) == 3000 == rec.recorded
    trace = rec.trace()
    assert [e.cause for e in trace.at("A")] == [e.ref for e in trace.at("S")]
    assert [e.cause for e in trace.at("B")] == [e.ref for e in trace.at("S")]


def test_linked_listener_holds_only_receives_of_announced_links() -> None:
    clock = Clock(lambda: 0, 0)
    rec = TraceRecorder(clock, retain=False, horizon=1)
    rec.expect_sends("/me", "/t")
    got: list[tuple[str, Any]] = []
    rec.add_listener(lambda e, k: got.append((str(e.loc), e.cause)), linked=True)
    info = ReceiveInfo("/me", 0, 10)
    rec.record_receive("A", 10, mk_imm_mesg(T, Q(0)), ros_name="/t", info=info)  # held
    rec.record_receive("G", 20, mk_imm_mesg(T, Q(0)), ros_name="/goal",
                       info=ReceiveInfo("/me", 0, 20))  # nobody announced /goal: at once
    assert got == [("G", None)]
    with pytest.raises(SpecError, match="retain"):
        rec.events()
    # never sent: released unlinked once the horizon has passed
    rec.release_held(Q(2))
    assert got == [("G", None), ("A", None)]
    assert rec.retained() == 0  # the window of a retain=False recorder emptied too


def test_linked_listener_gets_every_duplicate_delivery_that_raced_its_send() -> None:
    # a duplicate delivery: two receives with one wire key, both recorded before the send; the
    # crash-safe writer must get both, linked (it once kept only the second: a lost event)
    clock = Clock(lambda: 0, 0)
    rec = TraceRecorder(clock, retain=False, horizon=1)
    rec.expect_sends("/me", "/t")
    got: list[tuple[str, int, Any]] = []
    rec.add_listener(lambda e, k: got.append((str(e.loc), e.index, e.cause)), linked=True)
    info = ReceiveInfo("/me", 0, 10)
    for _ in range(2):
        rec.record_receive("A", 10, mk_imm_mesg(T, Q(0)), ros_name="/t", info=info)  # held
    assert got == []
    send = rec.record_send("S", 5, mk_imm_mesg(T, Q(0)), start_index=0, cause=None,
                           key=SendKey("/me", "/t", 0))
    assert got == [("S", 0, None), ("A", 0, send.ref), ("A", 1, send.ref)]
    rec.release_held(Q(5))
    assert rec.retained() == 0


def test_monitor_judges_what_it_has_forgotten() -> None:
    d = QInterval(Q(0), Q(1, 100))
    mon = RuntimeMonitor(MonitorBounds(delivery=d), horizon=1)
    clock = Clock(lambda: 0, 0)
    rec = TraceRecorder(clock)
    rec.add_listener(mon.on_event)
    key = SendKey("/me", "/t", 0)
    rec.record_send("S", 0, mk_imm_mesg(T, Q(0)), start_index=0, cause=None, key=key)
    rec.record_send("S", 3 * 10**9, mk_imm_mesg(T, Q(1)), start_index=0, cause=None,
                    key=SendKey("/me", "/t", 1))
    # send 0 is forgotten (3 s > horizon); its receive now is still known to be 3 s late
    rec.record_receive("R", 3 * 10**9 + 1, mk_imm_mesg(T, Q(0)), ros_name="/t",
                       info=ReceiveInfo("/me", 0, 3 * 10**9))
    v = mon.verdict()
    assert not v.valid and v.first is not None and v.first.assumption == "accDelDelay"
    assert "more than 1 s" in v.first.reason and v.checked_receives == 1
    # a receive from an outside peer waiting for a send that never comes: unchecked once forgotten
    rec.record_receive("R", 4 * 10**9, mk_imm_mesg(T, Q(2)), ros_name="/goal",
                       info=ReceiveInfo("/peer", 0, 4 * 10**9))
    mon.poll(Q(6))
    assert mon.verdict().unchecked_receives == 1 and mon.retained() <= 2


def test_monitor_keeps_at_most_max_breaches() -> None:
    mon = RuntimeMonitor(MonitorBounds())
    for i in range(MAX_BREACHES + 5):
        mon.fail("handler", Q(i), "x")
    v = mon.verdict()
    assert len(v.breaches) == MAX_BREACHES and v.dropped_breaches == 5


def _icreate_like_actuator() -> VelocityActuator:
    return VelocityActuator(VEL, ("linear", "angular"), polar_components, Q(1, 20),
                            lambda cmd: (Q(1, 100), Q(1, 100)), Polar2D(Q(0), Q(0)))


def test_sim_robot_keeps_constant_size_and_matches_the_whole_history() -> None:
    act = _icreate_like_actuator()
    plant = make_plant("nominal")
    clock = Clock(lambda: 0, 0)
    robot = SimRobot(MemoryTransport("/bus"), act, plant, clock=clock, rate_hz=Q(1, 1000))
    try:
        # the oracle: the whole history, as the robot kept it before (restricted_after)
        lin, om = PiecewisePolynomial.constant(0), PiecewisePolynomial.constant(0)
        cmds = [Polar2D(Q(1, 2), Q(0)), Polar2D(Q(0), Q(2)), Polar2D(Q(1, 4), Q(-1)),
                Polar2D(Q(0), Q(0))]
        sizes = []
        for k in range(60):
            tm = Q(k, 4)
            cmd = cmds[k % 4]
            before = [lin(tm), om(tm)]
            phases = act.phases_for(tm, None, cmd, before)
            lin = lin.restricted_after(tm, plant.actuate(("cmd", k, "linear"), "linear",
                                                         phases["linear"], before[0]))
            om = om.restricted_after(tm, plant.actuate(("cmd", k, "angular"), "angular",
                                                       phases["angular"], before[1]))
            robot._on_twist({"linear": {"x": float(cmd.rad), "y": 0.0, "z": 0.0},
                             "angular": {"x": 0.0, "y": 0.0, "z": float(cmd.theta)}},
                            ReceiveInfo("/x", k, clock.to_ns(tm)))
            _, rl, ro = robot.current_signals
            sizes.append(len(rl.knots) + len(ro.knots))
            if k % 7 == 0 or k == 59:  # the robot knows the present: compare until the next
                path = UnicyclePath(lin, om.integral(0))
                for t in (tm, tm + Q(1, 30), tm + Q(1, 5)):
                    got = robot.pose_at(t)
                    xs, ys = path.at_float([float(t)])
                    assert (got.theta, got.v, got.omega) == (path.heading(t), lin(t), om(t))
                    assert abs(float(got.x) - xs[0]) < 1e-12 > abs(float(got.y) - ys[0])
        assert max(sizes) <= 6 and len(lin.knots) > 100  # the history grew; the robot did not
        assert robot.command_count == 60 == len(robot.commands)
    finally:
        robot.close()


def test_odometry_file_round_trips_and_recovers_a_torn_tail(tmp_path: Path) -> None:
    path = tmp_path / "run.odom.jsonl"
    recs = [(Q(k, 20), OdomSample(Q(k, 7), Q(-k, 3), Q(k, 11), Q(1, 2), Q(0), 10**18 + k))
            for k in range(50)]
    with OdometryWriter(path, flush_every=4) as w:
        for t, s in recs[:30]:
            w.on_sample(t, s)
    with OdometryWriter(path, background=True) as w:  # appends after the complete lines
        for t, s in recs[30:]:
            w.on_sample(t, s)
    assert read_odometry_jsonl(path) == recs
    full = path.read_bytes()
    path.write_bytes(full + full.splitlines(keepends=True)[1][:21])  # a crash mid-line
    rec = recover_odometry_jsonl(path)
    assert (list(rec.odometry), rec.complete_bytes, rec.torn_bytes) == (recs, len(full), 21)
    with OdometryWriter(path) as w:  # resuming cuts the torn tail first
        w.on_sample(Q(5), recs[0][1])
    assert len(read_odometry_jsonl(path)) == 51
    with OdometryWriter(path, replace=True):
        pass
    assert read_odometry_jsonl(path) == []


def _goal_program(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
    return [(Q(0), Polar2D(Q(1, 10), Q(0))), (Q(1, 50), Polar2D(Q(0), Q(0)))]


def test_live_loop_streams_the_run_and_keeps_a_bounded_window(tmp_path: Path) -> None:
    bus = MemoryTransport("/bus")
    agent = SoftwareAgent(PureHandler(TARGET, VEL, _goal_program), None, (TARGET,), (VEL,),
                          Q(1, 1000), Q(1, 20))
    trace_file = tmp_path / "live.jsonl"
    trace_file.write_text("left over from another run\n")  # started afresh
    loop = LiveLoop(bus, agent, target_topic=TARGET, velocity_topic=VEL,
                    actuator=_icreate_like_actuator(), plant=make_plant("nominal"),
                    bounds=MonitorBounds(delivery=QInterval(Q(0), Q(1, 20))), horizon=Q(1, 5),
                    trace_file=trace_file)
    goal = bind(TARGET, "/move_base_simple/goal", pose_stamped_cart2d())
    bus.advertise(goal)
    kept = []
    try:
        for k in range(60):  # a goal every 40 ms: each block ends after 21 ms
            bus.publish(goal, goal.to_ros(Cart2D(Q(1, 10), Q(0))))
            assert loop.runner.wait_idle(2.0)
            loop.poll()
            if k in (29, 59):
                kept.append(loop.recorder.retained() + loop.monitor.retained())
            time.sleep(0.02)
    finally:
        loop.close()
    trace = loop.trace()
    assert len(trace.at("SWNODE")) == 180 and len(trace.at("MOVABLEBASE")) == 120
    assert [e.cause for e in trace.at("MOVABLEBASE")] == [
        e.ref for e in trace.at("SWNODE") if e.kind is EventKind.SEND]
    assert read_jsonl(trace_file) == trace  # rereading the file gives the same run
    # goals come at most every 20 ms, so at most 11 blocks (5 events each) fall within the 1/5 s
    # horizon, each with a few keys and records: after 30 goals as after 60 (retaining the run
    # would hold 150 and 300 events, each with its keys)
    assert max(kept) <= 11 * 5 * 5, kept
    assert len(loop.runner.sends) == loop.runner.send_count == 120
    assert loop.retained() == loop.recorder.retained() + loop.monitor.retained() + 120
    odom = loop.odometry
    assert len(odom) == loop.odometry_count > 0 and odom[-1] == loop.last_odometry
    assert odom == read_odometry_jsonl(loop.odometry_file)
    v = loop.verdict()
    assert v.checked_sends == 120 and v.checked_receives == 120


def test_recording_transport_streams_the_wire_and_reads_it_back(tmp_path: Path) -> None:
    bus = MemoryTransport("/bus")
    rt = RecordingTransport(bus, spool=tmp_path / "wire.jsonl")
    tw = bind(VEL, "/cmd_vel", twist_polar2d())
    rt.advertise(tw)
    got: list[Any] = []
    rt.subscribe(tw, lambda d, i: got.append(d))
    for k in range(5):  # ours: recorded as published (the copy delivered back is ours, skipped)
        rt.publish(tw, tw.to_ros(Polar2D(Q(k, 3), Q(-1, 7))))
    n_peer = SEEN_KEPT + 100
    for k in range(n_peer):  # an outside peer's, each delivered twice: recorded once
        data = {"linear": {"x": k / 3, "y": 0.0, "z": 0.0},
                "angular": {"x": 0.0, "y": 0.0, "z": -0.1}}
        bus.deliver("/cmd_vel", data, ReceiveInfo("/peer", k, k))
        bus.deliver("/cmd_vel", data, ReceiveInfo("/peer", k, k))
    msgs = rt.messages
    assert rt.recorded == len(msgs) == 5 + n_peer and len(got) == 5 + 2 * n_peer
    assert [m.data["linear"]["x"] for m in msgs[:5]] == [float(Q(k, 3)) for k in range(5)]
    assert [m.data["linear"]["x"] for m in msgs[5:]] == [k / 3 for k in range(n_peer)]
    assert all(m.ros_name == "/cmd_vel" and m.ros_type == "geometry_msgs/Twist" for m in msgs)
    assert len(rt._seen) <= SEEN_KEPT  # the duplicate filter is a window, not the whole run
    rt.close()
    assert len(rt.messages) == 5 + n_peer
