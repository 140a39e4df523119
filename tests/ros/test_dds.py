"""The ROS 2 wire over Cyclone DDS: CDR bytes, ROS 2 names, the loopback guard, the transport, and
interop with separate processes (``roscert dds pub/echo``, plain Cyclone DDS with ROS 2 QoS).

Real Cyclone DDS on 127.0.0.1, never mocked. The module refuses to run (errors, not skips) unless
``CYCLONEDDS_URI`` is a loopback-only configuration; it installs roscert's when unset. A domain id
reserved with a lock file keeps concurrent test sessions apart.
"""

from __future__ import annotations

import fcntl
import json
import os
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import IO, Any

import pytest

from roscert.agents import PureHandler, SoftwareAgent
from roscert.cli import build_parser
from roscert.errors import InputError, ParseError, SpecError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import EventKind, Topic
from roscert.ros._convert import Codec, bind, odometry_sample, pose_stamped_cart2d, twist_polar2d
from roscert.ros._dds import (
    CONFIG_ENV,
    DOMAIN_ENV,
    DdsTransport,
    check_loopback_config,
    connect,
    dds_topic_name,
    domain_id_from_env,
    ensure_loopback_env,
    loopback_config,
    open_participant,
    require_loopback_config,
)
from roscert.ros._dds_types import (
    IDL_TYPES,
    Header,
    Odometry,
    Pose,
    PoseStamped,
    Time,
    Twist,
    Vector3,
    dds_type_name,
    from_idl,
    to_idl,
)
from roscert.ros._runner import NodeRunner, ReceiveInfo, RosData, TopicBinding

pytestmark = pytest.mark.dds


def _reserve_domain() -> tuple[int, IO[str]]:
    """A DDS domain id in 100..199 that no other roscert test session on this machine holds: an
    exclusive ``flock`` on a per-id lock file, held until the returned file is closed. Two
    concurrent sessions (helpers run the suite in parallel) must never share a domain, or one
    session's robot odometry would reach the other's loop."""
    start = os.getpid() % 100
    for k in range(100):
        did = 100 + (start + k) % 100
        f = open(Path(tempfile.gettempdir()) / f"roscert-dds-domain-{did}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        return did, f
    raise RuntimeError("all DDS test domains 100..199 are held by other sessions")


@pytest.fixture(scope="module")
def domain() -> Iterator[int]:
    """Loopback configuration (checked: a non-loopback CYCLONEDDS_URI fails every test here) and a
    DDS domain reserved for this session in ROS_DOMAIN_ID, for this process and its children."""
    saved = {k: os.environ.get(k) for k in (CONFIG_ENV, DOMAIN_ENV)}
    ensure_loopback_env()
    did, lock = _reserve_domain()
    os.environ[DOMAIN_ENV] = str(did)
    try:
        yield did
    finally:
        lock.close()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _twist_binding(name: str = "/cmd_vel") -> TopicBinding:
    return bind(Topic("VEL", Polar2D), name, twist_polar2d())


def _roscert(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "roscert", "dds", *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ))


def _wait(cond: Any, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


# ---------------------------------------------------------------------------------------------
# wire format and names (no network)


def test_twist_cdr_bytes_are_plain_little_endian_cdr() -> None:
    tw = Twist(Vector3(0.1, -2.0, 3.5), Vector3(0.0, 1e-3, -0.5))
    # encapsulation CDR_LE (00 01) + options 00 00, then six float64 LE, no padding
    expected = bytes([0x00, 0x01, 0x00, 0x00]) + struct.pack("<6d", 0.1, -2.0, 3.5, 0.0, 1e-3, -0.5)
    assert tw.serialize(use_version_2=False) == expected
    assert Twist.deserialize(expected) == tw


def test_odometry_cdr_bytes_with_strings_alignment_and_arrays() -> None:
    cov_p = [float(i) for i in range(36)]
    cov_t = [float(-i) for i in range(36)]
    odom = to_idl("nav_msgs/Odometry", {
        "header": {"stamp": {"sec": 7, "nanosec": 250_000_000}, "frame_id": "odom"},
        "child_frame_id": "base_link",
        "pose": {"pose": {"position": {"x": 1.5, "y": -0.25},
                          "orientation": {"z": 0.6, "w": 0.8}}, "covariance": cov_p},
        "twist": {"twist": {"linear": {"x": 0.1}, "angular": {"z": 0.5}}, "covariance": cov_t}})
    body = struct.pack("<iI", 7, 250_000_000)
    body += struct.pack("<I", 5) + b"odom\0"                 # string: length incl. NUL
    body += b"\0" * (-len(body) % 4) + struct.pack("<I", 10) + b"base_link\0"
    body += b"\0" * (-len(body) % 8)                         # float64 aligned to 8 from body start
    body += struct.pack("<7d", 1.5, -0.25, 0.0, 0.0, 0.0, 0.6, 0.8) + struct.pack("<36d", *cov_p)
    body += struct.pack("<6d", 0.1, 0, 0, 0, 0, 0.5) + struct.pack("<36d", *cov_t)
    assert odom.serialize(use_version_2=False) == b"\x00\x01\x00\x00" + body
    assert isinstance(odom, Odometry) and Odometry.deserialize(b"\x00\x01\x00\x00" + body) == odom


def test_pose_stamped_defaults_and_bytes() -> None:
    ps = PoseStamped(Header(Time(1, 2), "map"), Pose())
    assert ps.pose.orientation.w == 1.0  # ROS default quaternion is the identity
    b = ps.serialize(use_version_2=False)
    assert b[4:20] == struct.pack("<iII", 1, 2, 4) + b"map\0"
    assert b[20:] == struct.pack("<7d", 0, 0, 0, 0, 0, 0, 1)


def test_ros2_type_names_and_field_order() -> None:
    assert dds_type_name("geometry_msgs/Twist") == "geometry_msgs::msg::dds_::Twist_"
    assert dds_type_name("geometry_msgs/msg/Vector3") == "geometry_msgs::msg::dds_::Vector3_"
    assert dds_type_name("nav_msgs::msg::dds_::Odometry_") == "nav_msgs::msg::dds_::Odometry_"
    for ros_name, cls in IDL_TYPES.items():
        pkg, typ = ros_name.split("/")
        assert cls.__idl_typename__ == f"{pkg}::msg::dds_::{typ}_"
    fields = {k: list(from_idl(cls())) for k, cls in IDL_TYPES.items()}
    assert fields["builtin_interfaces/Time"] == ["sec", "nanosec"]
    assert fields["std_msgs/Header"] == ["stamp", "frame_id"]
    assert fields["geometry_msgs/Quaternion"] == ["x", "y", "z", "w"]
    assert fields["geometry_msgs/PoseStamped"] == ["header", "pose"]
    assert fields["geometry_msgs/PoseWithCovariance"] == ["pose", "covariance"]
    assert fields["nav_msgs/Odometry"] == ["header", "child_frame_id", "pose", "twist"]
    with pytest.raises(InputError, match="type_name"):
        dds_type_name("sensor_msgs/LaserScan")


def test_mapping_layer_round_trips_roscert_payloads_exactly() -> None:
    vel = twist_polar2d()
    cmd = Polar2D(Fraction(1, 8), Fraction(-3, 4))
    wire = to_idl("geometry_msgs/Twist", vel.to_ros(cmd)).serialize(use_version_2=False)
    assert vel.from_ros(from_idl(Twist.deserialize(wire))) == cmd
    odo = odometry_sample()
    d = odo.to_ros(odo.from_ros(from_idl(to_idl("nav_msgs/Odometry", {
        "header": {"stamp": {"sec": 3, "nanosec": 9}}, "pose": {"pose": {"position": {"x": 0.5}}},
        "twist": {"twist": {"linear": {"x": 0.25}}}}))))
    back = odo.from_ros(from_idl(Odometry.deserialize(
        to_idl("nav_msgs/Odometry", d).serialize(use_version_2=False))))
    assert (back.x, back.v, back.stamp_ns) == (Fraction(1, 2), Fraction(1, 4), 3 * 10**9 + 9)


@pytest.mark.parametrize("type_name,data,field", [
    ("geometry_msgs/Twist", {"linear": {"w": 1.0}}, "Twist.linear.w"),
    ("geometry_msgs/Twist", {"linear": {"x": "1"}}, "Twist.linear.x"),
    ("geometry_msgs/Twist", {"linear": {"x": True}}, "Twist.linear.x"),
    ("geometry_msgs/Twist", {"linear": 3}, "Twist.linear"),
    ("builtin_interfaces/Time", {"nanosec": -1}, "Time.nanosec"),
    ("builtin_interfaces/Time", {"sec": 2**31}, "Time.sec"),
    ("std_msgs/Header", {"frame_id": 5}, "Header.frame_id"),
    ("nav_msgs/Odometry", {"pose": {"covariance": [0.0] * 35}}, "Odometry.pose.covariance"),
])
def test_mapping_layer_rejects_bad_fields(type_name: str, data: dict[str, Any], field: str) -> None:
    with pytest.raises(InputError) as exc:
        to_idl(type_name, data)
    assert exc.value.field == field


def test_topic_names() -> None:
    assert dds_topic_name("/cmd_vel") == "rt/cmd_vel"
    assert dds_topic_name("ROSCoq/TARGETPOS") == "rt/ROSCoq/TARGETPOS"
    assert dds_topic_name("rt/odom") == "rt/odom"
    for bad in ("", "/", "a//b", "a b", "1abc", "a/", "a-b"):
        with pytest.raises(InputError, match="topic"):
            dds_topic_name(bad)


# ---------------------------------------------------------------------------------------------
# the loopback guard


def test_loopback_config_passes_its_own_check() -> None:
    xml = loopback_config(5)
    check_loopback_config(xml)
    assert "<MaxAutoParticipantIndex>5</MaxAutoParticipantIndex>" in xml
    with pytest.raises(InputError, match="max_participants"):
        loopback_config(0)


@pytest.mark.parametrize("old,new,reason", [
    ('multicast="false"', "", "multicast"),
    ('address="127.0.0.1" multicast', 'address="192.168.1.5" multicast', "not loopback"),
    ("<AllowMulticast>false", "<AllowMulticast>true", "AllowMulticast"),
    ('<Peer address="127.0.0.1"/>', '<Peer address="10.0.0.2"/>', "Peer"),
    ('<Peers><Peer address="127.0.0.1"/></Peers>', "", "no Peer"),
    ("<ParticipantIndex>auto", "<ParticipantIndex>none", "ParticipantIndex"),
    ("<Interfaces>", "<Interfaces><NetworkInterface autodetermine=\"true\" multicast=\"false\"/>",
     "not loopback"),
    ("</CycloneDDS>", "", "well-formed"),
    ("<Domain Id=\"any\">", "<Domain Id=\"0\"/><Domain Id=\"any\">", "exactly one General"),
])
def test_guard_refuses_non_loopback_configs(old: str, new: str, reason: str) -> None:
    xml = loopback_config()
    assert old in xml
    with pytest.raises(InputError, match=reason) as exc:
        check_loopback_config(xml.replace(old, new, 1))
    assert exc.value.field == CONFIG_ENV and "127.0.0.1" in (exc.value.allowed or "")


def test_guard_reads_env_and_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not set"):
        require_loopback_config({})
    f = tmp_path / "cdds.xml"
    f.write_text(loopback_config())
    assert require_loopback_config({CONFIG_ENV: f"file://{f}"}) == loopback_config()
    with pytest.raises(InputError, match="cannot read"):
        require_loopback_config({CONFIG_ENV: f"file://{tmp_path}/missing.xml"})
    with pytest.raises(InputError, match="one configuration"):
        require_loopback_config({CONFIG_ENV: f"file://{f},file://{f}"})
    env: dict[str, str] = {}
    assert ensure_loopback_env(env) == loopback_config() == env[CONFIG_ENV]
    with pytest.raises(InputError, match="AllowMulticast"):
        ensure_loopback_env({CONFIG_ENV: loopback_config().replace(">false<", ">true<")})


def test_no_participant_without_loopback_config(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(CONFIG_ENV, raising=False)
    with pytest.raises(InputError, match=CONFIG_ENV):
        open_participant(3)
    with pytest.raises(InputError, match=CONFIG_ENV):
        DdsTransport("x", domain_id=3)
    monkeypatch.setenv(CONFIG_ENV, "<CycloneDDS/>")
    with pytest.raises(InputError, match="no <Domain>"):
        DdsTransport("x", domain_id=3)


def test_connect_installs_loopback_config_when_unset(monkeypatch: pytest.MonkeyPatch,
                                                    domain: int) -> None:
    other, lock = _reserve_domain()  # a second domain: its configuration may differ from ours
    try:
        monkeypatch.delenv(CONFIG_ENV)
        with connect("cli", domain_id=other) as tr:
            assert os.environ[CONFIG_ENV] == loopback_config() and tr.domain_id == other
        monkeypatch.setenv(CONFIG_ENV, loopback_config().replace("<AllowMulticast>false",
                                                                 "<AllowMulticast>true"))
        with pytest.raises(InputError, match="AllowMulticast"):
            connect("cli", domain_id=other)
    finally:
        lock.close()
    assert os.environ[CONFIG_ENV] != loopback_config()  # a set configuration is never overridden


def test_domain_ids() -> None:
    assert domain_id_from_env({}) == 0
    assert domain_id_from_env({DOMAIN_ENV: "42"}) == 42
    for bad in ("-1", "233", "x"):
        with pytest.raises(InputError, match=DOMAIN_ENV + "|domain_id"):
            domain_id_from_env({DOMAIN_ENV: bad})


def test_cli_refuses_without_loopback_and_bad_json() -> None:
    env = {**os.environ, CONFIG_ENV: loopback_config().replace('multicast="false"', "")}
    r = subprocess.run([sys.executable, "-m", "roscert", "dds", "pub", "/x", "std_msgs/String",
                        "{}"], env=env, capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "CYCLONEDDS_URI" in r.stderr and r.stderr.count("\n") == 1
    r = subprocess.run([sys.executable, "-m", "roscert", "dds", "pub", "/x", "std_msgs/String",
                        "{bad"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "data" in r.stderr
    from roscert.cli._dds import _pub

    ns = build_parser().parse_args(["dds", "pub", "/x", "std_msgs/String", "[1,"])
    with pytest.raises(ParseError) as exc:
        _pub(ns)
    assert exc.value.position == 3 and exc.value.field == "data"


# ---------------------------------------------------------------------------------------------
# transport (real DDS on loopback)


def test_transport_in_process_identity_seq_and_qos(domain: int) -> None:
    b = _twist_binding("/t_local")
    with DdsTransport("alpha") as a, DdsTransport("beta") as c:
        got: list[tuple[RosData, ReceiveInfo]] = []
        assert not a.wait_for_subscribers(b, 1, 0.05)
        c.subscribe(b, lambda d, i: got.append((d, i)))
        assert a.wait_for_subscribers(b, 1, 5.0) and c.wait_for_publishers(b, 1, 5.0)
        for k in range(20):
            assert a.publish(b, b.to_ros(Polar2D(Fraction(k, 16), Fraction(-k, 4)))) == k
        assert _wait(lambda: len(got) == 20, 5.0)
        assert [b.from_ros(d) for d, _ in got] == [
            Polar2D(Fraction(k, 16), Fraction(-k, 4)) for k in range(20)]
        assert [i.seq for _, i in got] == list(range(20))
        assert {i.sender for _, i in got} == {a.identity}
        # a burst is taken in batches, yet every delivery has its own, later arrival time
        arrivals = [i.arrival_ns for _, i in got]
        assert all(x < y for x, y in zip(arrivals, arrivals[1:], strict=False))
        # the writer speaks XCDR1 (plain CDR), ROS 2's encoding
        from cyclonedds.core import Policy

        qos = a._writer(b).get_qos()
        assert Policy.DataRepresentation(use_cdrv0_representation=True) in list(qos)
        with pytest.raises(SpecError, match="already bound"):
            a.advertise(TopicBinding(Topic("S", str), "/t_local", "std_msgs/String",
                                     lambda p: {"data": p}, lambda d: d["data"]))
    with pytest.raises(SpecError, match="closed"):
        a.advertise(b)


def test_best_effort_topics_match_sensor_data_publishers(domain: int) -> None:
    """A reliable reader ignores a best-effort writer (ROS 2 sensor-data QoS); a topic named in
    ``best_effort`` reads it."""
    from cyclonedds.pub import DataWriter
    from cyclonedds.topic import Topic as DdsTopic

    from roscert.ros._dds import ros2_qos

    b = _twist_binding("/t_sensor")
    dp = open_participant(domain)
    be = ros2_qos(best_effort=True)
    writer = DataWriter(dp, DdsTopic(dp, "rt/t_sensor", Twist, qos=be), qos=be)
    got: list[RosData] = []
    with DdsTransport("strict") as strict, DdsTransport("lenient", best_effort=["/t_sensor"]) as ok:
        strict.subscribe(b, lambda d, i: got.append(d))
        ok.subscribe(b, lambda d, i: got.append(d))
        assert ok.wait_for_publishers(b, 1, 5.0)
        assert not strict.wait_for_publishers(b, 1, 0.2)  # incompatible reliability: no match
        writer.write(Twist(Vector3(0.5, 0.0, 0.0), Vector3()))
        assert _wait(lambda: len(got) == 1, 5.0)
        time.sleep(0.05)
    assert got == [from_idl(Twist(Vector3(0.5, 0.0, 0.0), Vector3()))]


def test_interop_subprocess_publisher_to_transport(domain: int) -> None:
    """A separate process publishes three Twists and exits; they arrive in order with the peer's
    DDS identity, even when the peer is gone before this process takes them."""
    b = _twist_binding("/t_from_peer")
    blocker = bind(Topic("HOLD", int), "/t_hold",
                   Codec("std_msgs/Int64", lambda p: {"data": p}, lambda d: d["data"]))
    release = threading.Event()
    got: list[tuple[RosData, ReceiveInfo]] = []
    with DdsTransport("listener") as tr, DdsTransport("holder") as holder:
        # the receive thread serves /t_hold first and is held there until the peer has exited
        tr.subscribe(blocker, lambda d, i: release.wait(20))
        tr.subscribe(b, lambda d, i: got.append((d, i)))
        holder.advertise(blocker)
        assert holder.wait_for_subscribers(blocker, 1, 5.0)
        holder.publish(blocker, {"data": 1})
        peer = _roscert("pub", "/t_from_peer", "geometry_msgs/Twist",
                        json.dumps({"linear": {"x": 0.25}, "angular": {"z": -0.5}}),
                        "--count", "3", "--rate", "100", "--domain", str(domain))
        out, err = peer.communicate(timeout=20)
        assert peer.returncode == 0, err
        assert not got  # still held: the peer's samples wait in the reader
        release.set()
        assert _wait(lambda: len(got) == 3, 5.0)
    assert [b.from_ros(d) for d, _ in got] == [Polar2D(Fraction(1, 4), Fraction(-1, 2))] * 3
    senders = {i.sender for _, i in got}
    assert len(senders) == 1
    sender = next(iter(senders))
    assert sender is not None and sender.startswith("dds:") and sender != holder.identity
    assert [i.seq for _, i in got] == [0, 1, 2]


def test_interop_transport_to_subprocess_echo(domain: int) -> None:
    b = bind(Topic("ODOM", object), "/t_to_peer", odometry_sample())
    peer = _roscert("echo", "/t_to_peer", "nav_msgs/Odometry", "--count", "2",
                    "--domain", str(domain), "--timeout", "15")
    try:
        assert peer.stdout is not None and peer.stdout.readline() == "ready\n"
        with DdsTransport("talker") as tr:
            tr.advertise(b)
            assert tr.wait_for_subscribers(b, 1, 10.0)
            sent = [{"header": {"stamp": {"sec": 5, "nanosec": k}, "frame_id": "odom"},
                     "child_frame_id": "base_link",
                     "pose": {"pose": {"position": {"x": 0.5 * k, "y": -1.0}},
                              "covariance": [0.01 * i for i in range(36)]},
                     "twist": {"twist": {"angular": {"z": 0.125}}}} for k in range(2)]
            for d in sent:
                tr.publish(b, d)
            out, err = peer.communicate(timeout=20)
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait()
    assert peer.returncode == 0, err
    lines = [json.loads(line) for line in out.splitlines()]
    assert lines == [from_idl(to_idl("nav_msgs/Odometry", d)) for d in sent]


def test_node_runner_over_dds_with_goal_from_another_process(domain: int) -> None:
    """A SoftwareAgent on the shared NodeRunner: goal (PoseStamped) from a separate process,
    delayed Twist outputs observed by a second transport, trace linked and delays honoured."""
    goal_t, vel_t = Topic("GOAL", Cart2D), Topic("VEL", Polar2D)
    goal_b = bind(goal_t, "/t_goal", pose_stamped_cart2d())
    vel_b = bind(vel_t, "/t_vel", twist_polar2d())
    delays = [Fraction(0), Fraction(3, 100), Fraction(5, 100)]

    def program(target: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
        return [(delays[0], Polar2D(Fraction(0), target.y)),
                (delays[1], Polar2D(target.x, Fraction(0))),
                (delays[2], Polar2D(Fraction(0), Fraction(0)))]

    agent = SoftwareAgent(PureHandler(goal_t, vel_t, program), None, (goal_t,), (vel_t,),
                          Fraction(1, 1000), Fraction(1, 100))
    got: list[tuple[RosData, ReceiveInfo]] = []
    with DdsTransport("controller") as ctl, DdsTransport("robot") as robot:
        runner = NodeRunner(agent, ctl, [goal_b, vel_b], loc="SWNODE")
        robot.subscribe(vel_b, lambda d, i: got.append((d, i)))
        assert runner.wait_for_subscribers(vel_t, 1, 5.0)
        peer = _roscert("pub", "/t_goal", "geometry_msgs/PoseStamped",
                        json.dumps({"header": {"frame_id": "map"},
                                    "pose": {"position": {"x": 0.75, "y": -0.5}}}),
                        "--domain", str(domain))
        _, err = peer.communicate(timeout=20)
        assert peer.returncode == 0, err
        assert _wait(lambda: len(got) == 3, 5.0)
        assert runner.wait_idle(2.0)
        runner.close()
        assert runner.failed is None
    assert [vel_b.from_ros(d) for d, _ in got] == [
        Polar2D(Fraction(0), Fraction(-1, 2)), Polar2D(Fraction(3, 4), Fraction(0)),
        Polar2D(Fraction(0), Fraction(0))]
    assert {i.sender for _, i in got} == {ctl.identity} and [i.seq for _, i in got] == [0, 1, 2]
    evs = list(runner.recorder.trace().at("SWNODE"))
    assert [e.kind for e in evs] == [EventKind.RECEIVE] + [EventKind.SEND] * 3
    assert evs[0].cause is None  # the goal came from an outside peer
    assert evs[0].message.payload == Cart2D(Fraction(3, 4), Fraction(-1, 2))
    acc = Fraction(1, 1000)
    for e, d in zip(evs[1:], delays, strict=True):
        acc += d
        want = evs[0].time + acc
        assert e.cause == evs[0].ref
        # never early; the upper bound is loose because this shared machine can stall a thread
        # for milliseconds (the precision figures are in benchmarks/ros_dds.py)
        assert want - Fraction(1, 10**6) <= e.time < want + Fraction(1, 10), (e.time, want)


def _drive_straight(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
    # a small test controller: drive along x at 1/2 m/s and stop after x/v seconds
    v = Fraction(1, 2)
    return [(Fraction(0), Polar2D(v, Fraction(0))), (c.x / v, Polar2D(Fraction(0), Fraction(0)))]


def test_live_loop_over_dds_goal_from_another_process(domain: int) -> None:
    """Controller + driver adapter + simulated robot + monitor (the ROS 1 LiveLoop, unchanged) on
    the DDS transport; the goal is published by a separate process; the robot reaches the target
    region and the run is one trace whose assumptions the monitor checked."""
    from roscert.agents import QInterval
    from roscert.physics import VelocityActuator, polar_components
    from roscert.ros._loop import LiveLoop, LoopNames
    from roscert.ros._monitor import MonitorBounds, OdomBox
    from roscert.sim import make_plant

    target_t, vel_t = Topic("TARGETPOS", Cart2D), Topic("VELOCITY", Polar2D)
    agent = SoftwareAgent(PureHandler(target_t, vel_t, _drive_straight), None, (target_t,),
                          (vel_t,), Fraction(1, 1000), Fraction(5, 1000))
    act = VelocityActuator(vel_t, ("linear", "angular"), polar_components, Fraction(1, 20),
                           lambda cmd: (Fraction(0), Fraction(0)), Polar2D(Fraction(0), Fraction(0)))
    names = LoopNames(goal="/d2/goal", velocity="/d2/icreate_vel", cmd_vel="/d2/cmd_vel",
                      odom="/d2/odom", heartbeat="/d2/heartbeat")
    with DdsTransport("live") as tr:
        loop = LiveLoop(tr, agent, target_topic=target_t, velocity_topic=vel_t, actuator=act,
                        plant=make_plant("nominal"), names=names,
                        bounds=MonitorBounds(delivery=QInterval(Fraction(0), Fraction(1, 20)),
                                             odometry=OdomBox(QInterval(-1, 1), QInterval(-1, 1))))
        peer = _roscert("pub", "/d2/goal", "geometry_msgs/PoseStamped",
                        json.dumps({"header": {"frame_id": "map"},
                                    "pose": {"position": {"x": 0.25, "y": 0.0}}}),
                        "--domain", str(domain))
        _, err = peer.communicate(timeout=20)
        assert peer.returncode == 0, err
        assert _wait(lambda: len(loop.trace().at("MOVABLEBASE")) == 2, 5.0)
        time.sleep(0.25)  # past the stop's reaction time (1/20 s) and a few odometry samples
        loop.poll()
        loop.close()
    trace = loop.trace()
    sw = list(trace.at("SWNODE"))
    assert [e.kind for e in sw] == [EventKind.RECEIVE, EventKind.SEND, EventKind.SEND]
    assert sw[0].message.payload == Cart2D(Fraction(1, 4), Fraction(0)) and sw[0].cause is None
    hw = list(trace.at("MOVABLEBASE"))
    assert [e.message.payload for e in hw] == [Polar2D(Fraction(1, 2), 0), Polar2D(0, 0)]
    assert [e.cause for e in hw] == [sw[1].ref, sw[2].ref]  # linked across DDS by identity + seq
    end = loop.odometry[-1][1]
    assert abs(end.x - Fraction(1, 4)) < Fraction(2, 100) and abs(end.y) < Fraction(1, 100)
    assert end.v == 0
    v = loop.verdict()
    assert v.valid, v.breaches
    assert v.checked_receives == 2 and v.checked_sends == 2 and v.checked_odometry > 5
    assert v.unchecked_receives == 1  # the goal from the outside process


def test_icreate_controller_over_dds_reaches_target(domain: int) -> None:
    """The iCreate go-to-point controller (roscert.robots.icreate, ROSCoq ``robotPureProgam``) with
    its ``HwAgent`` spec driving the simulated robot, all over DDS; the goal is published by a
    separate process. Faster program constants than the paper's (2 rad/s, 1/2 m/s, 1/2 s pause)
    keep the run short; ``delayLargeEnough`` still holds (the parameters are validated)."""
    from roscert.agents import QInterval
    from roscert.robots.icreate import DEFAULT_PARAMS, TARGETPOS, VELOCITY, controller, hw_agent
    from roscert.ros._loop import LiveLoop, LoopNames
    from roscert.ros._monitor import MonitorBounds
    from roscert.sim import make_plant

    params = DEFAULT_PARAMS.replace(rotspeed=Fraction(2), linspeed=Fraction(1, 2),
                                    delay=Fraction(1, 2))
    target = Cart2D(Fraction(1, 2), Fraction(1, 2))
    params.check_target(target)
    names = LoopNames(goal="/ic/goal", velocity="/ic/icreate_vel", cmd_vel="/ic/cmd_vel",
                      odom="/ic/odom", heartbeat="/ic/heartbeat")
    with DdsTransport("icreate") as tr:
        loop = LiveLoop(tr, controller(params), target_topic=TARGETPOS, velocity_topic=VELOCITY,
                        actuator=hw_agent(params), plant=make_plant("nominal"), names=names,
                        bounds=MonitorBounds(delivery=QInterval(Fraction(0), Fraction(1, 10))))
        try:
            peer = _roscert("pub", "/ic/goal", "geometry_msgs/PoseStamped",
                            json.dumps({"header": {"frame_id": "map"},
                                        "pose": {"position": {"x": 0.5, "y": 0.5}}}),
                            "--domain", str(domain))
            _, err = peer.communicate(timeout=20)
            assert peer.returncode == 0, err
            # turn π/4 at 2 rad/s, pause 1/2 s, drive √2/2 m at 1/2 m/s: about 2.3 s in all
            assert _wait(lambda: len(loop.trace().at("MOVABLEBASE")) == 4, 10.0)
            time.sleep(float(params.reac_time) + 0.15)  # past the last reaction time
            loop.poll()
        finally:
            loop.close()
    sw = list(loop.trace().at("SWNODE"))
    assert [e.kind for e in sw] == [EventKind.RECEIVE] + [EventKind.SEND] * 4
    assert sw[0].message.payload == target
    cmds = [e.message.payload for e in sw[1:]]
    assert [c.rad for c in cmds] == [0, 0, Fraction(1, 2), 0]
    assert cmds[0].theta == 2 and cmds[1].theta == cmds[2].theta == cmds[3].theta == 0
    hw = list(loop.trace().at("MOVABLEBASE"))
    assert [e.message.payload for e in hw] == cmds and [e.cause for e in hw] == [e.ref for e in sw[1:]]
    end = loop.odometry[-1][1]
    # the nominal plant follows each command after its reaction-time ramp: the robot ends at the
    # target up to the program's own rounding and the live timing jitter of the two stops
    assert abs(end.x - target.x) < Fraction(5, 100) and abs(end.y - target.y) < Fraction(5, 100), \
        (float(end.x), float(end.y))
    assert end.v == 0 and end.omega == 0
    v = loop.verdict()
    assert v.valid, v.breaches
    from roscert.loe import check_event_axioms

    assert check_event_axioms(loop.trace(), Fraction(1, 10**6)) == []


def test_cli_run_icreate_dds_sim_robot(domain: int, tmp_path: Path) -> None:
    """``roscert run icreate --dds --sim-robot`` in its own process with the paper's program
    constants (1/2 rad/s, 1/10 m/s, 1 s pause); this process sends the goal and watches /odom.
    The goal is straight ahead, so the program's first two commands (turn by 0, stop) are due at
    the same instant and reach the driver in one DDS batch: the trace must still satisfy the
    event axioms (distinct times at one location)."""
    from roscert.loe import check_event_axioms, read_jsonl
    from roscert.robots.icreate import TARGETPOS

    trace_file = tmp_path / "run.jsonl"
    # --watchdog 3: a loaded machine stalled runs beyond the default 0.5 s (robot stopped at 0)
    run = subprocess.Popen([sys.executable, "-m", "roscert", "run", "icreate", "--dds",
                            "--sim-robot", "--watchdog", "3", "--duration", "6", "--trace",
                            str(trace_file)],
                           text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           env=dict(os.environ))
    goal = bind(TARGETPOS, "/move_base_simple/goal", pose_stamped_cart2d())
    odom = bind(Topic("ODOM", object), "/odom", odometry_sample())
    seen: list[Any] = []
    try:
        assert run.stdout is not None and "running" in run.stdout.readline()
        with DdsTransport("operator") as tr:
            tr.subscribe(odom, lambda d, i: seen.append(odom.from_ros(d)))
            tr.advertise(goal)
            assert tr.wait_for_subscribers(goal, 1, 10.0)
            tr.publish(goal, goal.to_ros(Cart2D(Fraction(3, 10), Fraction(0))))
            out, err = run.communicate(timeout=30)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    # exit 0 = the monitor saw every assumption hold; on this shared machine a timing assumption
    # (10 ms delivery, 10 ms send accuracy) may break under load, and then it must say which —
    # and the monitor has stopped the robot short of the target (seen twice in loaded full runs)
    assert run.returncode == 0 or (run.returncode == 1 and "CERTIFICATE VOID" in out and
                                   ("accDelDelay" in out or "timingAcc" in out)), out + err
    end = seen[-1]
    assert end.v == 0 and end.omega == 0
    if run.returncode == 0:
        # no turn, pause 1 s, drive 0.3 m at 1/10 m/s (3 s): at rest well before 6 s
        assert abs(end.x - Fraction(3, 10)) < Fraction(3, 100) and \
            abs(end.y) < Fraction(1, 100), (float(end.x), float(end.y))
    trace = read_jsonl(trace_file)
    sw = list(trace.at("SWNODE"))
    assert [e.kind for e in sw] == [EventKind.RECEIVE] + [EventKind.SEND] * 4
    assert sw[0].message.payload == Cart2D(Fraction(3, 10), Fraction(0))
    assert sw[1].time < sw[2].time and sw[2].message.header.delay == 0
    hw = list(trace.at("MOVABLEBASE"))
    assert [e.cause for e in hw] == [e.ref for e in sw[1:]]
    assert check_event_axioms(trace, Fraction(1, 10**6)) == []


def test_run_tunes_for_timing_after_setup_unless_no_tune(
        domain: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """``roscert run`` applies ``tune_for_timing()`` once, after the loop is set up (docs/ros-mapping.md,
    timing section); ``--no-tune`` skips it. Recorded, not applied: both settings are global to
    this test process."""
    import roscert.ros
    from roscert.cli import main

    calls: list[bool] = []
    real_loop = roscert.ros.LiveLoop

    def loop(*args: Any, **kwargs: Any) -> Any:
        calls.append(False)  # set-up happens before tuning
        return real_loop(*args, **kwargs)

    monkeypatch.setattr(roscert.ros, "LiveLoop", loop)
    monkeypatch.setattr(roscert.ros, "tune_for_timing", lambda: calls.append(True))
    # no goal came: exit 3 (goal not reached), never "assumptions held"
    assert main(["run", "icreate", "--dds", "--duration", "0.2"]) == 3
    assert calls == [False, True]
    assert main(["run", "icreate", "--dds", "--duration", "0.2", "--no-tune"]) == 3
    assert calls == [False, True, False]
    out = capsys.readouterr().out
    assert "no goal was run" in out and "assumptions held" not in out
