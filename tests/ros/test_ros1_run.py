"""``roscert run icreate --ros1`` as a user runs it, against a REAL roscore: signals end it
through the stop sequence, bad goals are rejected while the controller lives, warnings reach
stderr and /rosout, and a lost master stops the robot. The test process's own rospy node (fixture
``ros1``) is the outside peer: it publishes the goals and listens to /cmd_vel and /rosout."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from roscert.geometry import Cart2D
from roscert.loe import Topic
from roscert.ros import RosMaster, read_bag
from roscert.ros._convert import Codec, bind, twist_polar2d
from roscert.ros._ros1 import Ros1Transport
from roscert.ros._runner import TopicBinding

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
# raw PoseStamped data, so that NaN and odd frames can be sent
GOAL = bind(Topic("TARGETPOS", Cart2D), "/move_base_simple/goal",
            Codec("geometry_msgs/PoseStamped", dict, dict))


def _goal(x: float, y: float, frame: str = "map") -> dict[str, Any]:
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame},
            "pose": {"position": {"x": x, "y": y, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}


def _wait(cond: Callable[[], bool], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


@pytest.fixture
def env(tmp_path: Path, roscore: str) -> dict[str, str]:
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    return dict(os.environ, PYTHONPATH=str(ROOT / "src"), TMPDIR=str(tmp))


@pytest.fixture(scope="module")
def _peer(ros1: Ros1Transport) -> dict[str, Any]:
    ros1.advertise(GOAL)
    cmds: list[Any] = []
    logs: list[str] = []
    tw = bind(Topic("CMD_VEL_SEEN", object), "/cmd_vel", twist_polar2d())
    ros1.subscribe(tw, lambda d, i: cmds.append(tw.from_ros(d)))
    log_b = TopicBinding(Topic("ROSOUT_SEEN", object), "/rosout", "rosgraph_msgs/Log",
                         dict, dict)
    ros1.subscribe(log_b, lambda d, i: logs.append(str(d.get("msg"))))
    return {"cmds": cmds, "logs": logs}


@pytest.fixture
def peer(_peer: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """The test node's goal publisher and what it hears on /cmd_vel and /rosout (from this test
    on: the subscriptions live for the module, rospy's node for the session)."""
    for v in _peer.values():
        v.clear()
    yield _peer


def _start(env: dict[str, str], *args: str) -> subprocess.Popen[str]:
    # --watchdog 3: a loaded CI machine stalled runs beyond the default 0.5 s
    p = subprocess.Popen([sys.executable, "-m", "roscert", "run", "icreate", "--ros1",
                          "--watchdog", "3", *args],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    first = p.stdout.readline()
    assert first.startswith("roscert: running"), (first, p.stderr.read() if p.stderr else "")
    return p


def _publish_when_connected(ros1: Ros1Transport, *goals: dict[str, Any],
                            gap: float = 0.3) -> None:
    assert ros1.wait_for_subscribers(GOAL, 1, 30)
    time.sleep(0.3)  # the runner's own subscription handshake
    for k, g in enumerate(goals):
        if k:
            time.sleep(gap)
        ros1.publish(GOAL, g)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_the_robot_writes_the_bag_and_removes_spools(
        sig: signal.Signals, env: dict[str, str], ros1: Ros1Transport, peer: dict[str, Any],
        tmp_path: Path, run_params: Path) -> None:
    bag = tmp_path / "run.bag"
    run = _start(env, "--sim-robot", "--params", str(run_params), "--record", str(bag))
    try:
        _publish_when_connected(ros1, _goal(1.0, 1.0))
        assert _wait(lambda: any(c.theta != 0 for c in peer["cmds"]), 30), peer["cmds"][-3:]
        time.sleep(0.5)
        run.send_signal(sig)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 128 + sig, (run.returncode, out, err)
    time.sleep(0.3)
    last = peer["cmds"][-1]
    assert last.rad == 0 and last.theta == 0, peer["cmds"][-5:]
    assert "not reached" in out.strip().splitlines()[-1] and "assumptions held" not in out
    cmd = [m for m in read_bag(bag) if m.ros_name == "/cmd_vel"]
    assert cmd and cmd[-1].data["angular"]["z"] == 0.0 and cmd[-1].data["linear"]["x"] == 0.0
    assert not list(Path(env["TMPDIR"]).iterdir())


def test_bad_goals_are_rejected_on_stderr_and_rosout_and_the_certified_goal_runs(
        env: dict[str, str], ros1: Ros1Transport, peer: dict[str, Any], cert_file: Path) -> None:
    run = _start(env, "--sim-robot", "--cert", str(cert_file), "--duration", "60")
    try:
        _publish_when_connected(ros1, _goal(math.nan, 0.0), _goal(0.2, 0.2, "base_link"),
                                _goal(100.0, 0.0), _goal(0.2, 0.2))
        out, err = run.communicate(timeout=90)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, (out, err)
    rejected = [ln for ln in err.splitlines() if "goal rejected" in ln]
    assert len(rejected) == 3, err
    assert "must be finite" in rejected[0] and "base_link" in rejected[1]
    assert "not the certificate's target" in rejected[2]
    assert sum("goal rejected" in m for m in peer["logs"]) == 3, peer["logs"]
    assert "reached" in out.strip().splitlines()[-1], out


def test_losing_the_master_stops_the_robot_and_exits_69(
        tmp_path: Path, ros1: Ros1Transport, run_params: Path) -> None:
    """A roscore of its own (not the session's): killed mid-run, the runner notices within its
    probe period, stops the robot (the last /cmd_vel in its bag is zero) and exits 69."""
    bag = tmp_path / "run.bag"
    saved = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME",
                                            "ROS_LOG_DIR")}
    master = RosMaster(tmp_path / "home")
    try:
        master.start()
        env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    finally:  # the test process's own node stays on the session master
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        run = _start(env, "--sim-robot", "--params", str(run_params), "--record", str(bag),
                     "--duration", "60")
        try:
            time.sleep(1.0)
            master.stop()
            t0 = time.monotonic()
            out, err = run.communicate(timeout=60)
            took = time.monotonic() - t0
        finally:
            if run.poll() is None:
                run.kill()
    finally:
        master.stop()
    assert run.returncode == 69, (run.returncode, out, err)
    assert "ROS master" in err and "does not answer" in err, err
    assert took < 20, took  # probe every 1 s, 0.5 s timeout; generous for a loaded machine
    cmd = [m for m in read_bag(bag) if m.ros_name == "/cmd_vel"]
    assert cmd and cmd[-1].data["linear"]["x"] == 0.0 and cmd[-1].data["angular"]["z"] == 0.0
    assert "assumptions held" not in out


def test_goal_check_value_is_exact(cert_file: Path) -> None:
    """The certificate's target is admitted exactly, its neighbours 1e-6 m away are not."""
    from roscert.cli._run import RunCertificate

    c = RunCertificate(str(cert_file))
    assert c.goal_check(Cart2D(Fraction(1, 5), Fraction(1, 5))) is None
    reason = c.goal_check(Cart2D(Fraction(200001, 1000000), Fraction(1, 5)))
    assert reason is not None and "not the certificate's target" in reason


def test_check_trace_reads_a_rosbag_record_bag(
        env: dict[str, str], ros1: Ros1Transport, peer: dict[str, Any], cert_file: Path,
        tmp_path: Path) -> None:
    """``rosbag record`` (no /roscert/trace) of a certified run: check-trace checks the target,
    HwAgent and the property from /move_base_simple/goal, /cmd_vel and /odom, names the checks
    that need the trace, exits 4; a bag with /odom outside the rest box fails (exit 1)."""
    raw = tmp_path / "raw.bag"
    rec = subprocess.Popen(["rosbag", "record", "-O", str(raw), "/move_base_simple/goal",
                            "/cmd_vel", "/odom", "/icreate_vel"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.5)  # rosbag subscribes once it has started
        run = _start(env, "--sim-robot", "--cert", str(cert_file), "--duration", "60")
        try:
            _publish_when_connected(ros1, _goal(0.2, 0.2))
            out, err = run.communicate(timeout=90)
        finally:
            if run.poll() is None:
                run.kill()
        assert run.returncode == 0, (out, err)
    finally:
        rec.send_signal(signal.SIGINT)
        rec.communicate(timeout=30)
    assert raw.exists(), rec.stderr
    chk = subprocess.run([sys.executable, "-m", "roscert", "check-trace", str(raw), "--cert",
                          str(cert_file), "--time-tolerance", "1/5"], env=env,
                         capture_output=True, text=True, timeout=120)
    assert chk.returncode == 4, chk.stdout + chk.stderr
    lines = chk.stdout.splitlines()
    for name in ("programHash", "target", "HwAgent", "property"):
        assert any(ln.split()[:2] == [name, "ok"] for ln in lines), chk.stdout
    assert "partially checked" in lines[-2]
    assert lines[-1].startswith("not checked, they need /roscert/trace") and \
        "accDelDelay" in lines[-1] and "sendTimeAcc" in lines[-1], lines[-1]
    # the same run against a certificate for another target: target and property fail
    from roscert.robots.icreate import certify_target

    other = tmp_path / "other.json"
    other.write_text(json.dumps(
        certify_target((Fraction(3, 10), Fraction(1, 5))).to_json(digits=9)))
    bad = subprocess.run([sys.executable, "-m", "roscert", "check-trace", str(raw), "--cert",
                          str(other)], env=env, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1, bad.stdout + bad.stderr
    failed = bad.stdout.splitlines()[-2]
    assert failed.startswith("failed: ") and "target" in failed and "property" in failed, \
        bad.stdout


def test_region_goal_check(region_cert_file: Path) -> None:
    """A region certificate covers the goals of its region outside min_radius, nothing else."""
    from roscert.cli._run import RunCertificate

    c = RunCertificate(str(region_cert_file))
    assert c.goal_check(Cart2D(Fraction(27, 100), Fraction(17, 100))) is None
    assert c.goal_check(Cart2D(Fraction(1, 4), Fraction(1, 5))) is None  # a corner, closed
    outside = c.goal_check(Cart2D(Fraction(31, 100), Fraction(17, 100)))
    assert outside is not None and "outside the certificate's region" in outside
    assert c.reached(Cart2D(Fraction(27, 100), Fraction(17, 100)), Fraction(27, 100),
                     Fraction(17, 100))
    assert not c.reached(Cart2D(Fraction(27, 100), Fraction(17, 100)), Fraction(1), Fraction(1))
