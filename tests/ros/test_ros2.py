"""``roscert run icreate --ros2``: a real rclpy node, driven by an independent rclpy node
(``ros2_peer.py``) in a separate process, on a ROS 2 graph of their own (a ROS_DOMAIN_ID per test,
discovery on this machine only). Both run with the ROS 2 Python (``ROSCERT_ROS2_PYTHON``, set by
scripts/test; its packages shadow Debian's ROS 1 ones, so it is not this test's Python). Nothing
is mocked: the runner is the command line a user types."""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
PEER = Path(__file__).with_name("ros2_peer.py")
# the watchdog (controller heartbeat, odometry): 0.5 s by default; a 2-core machine shared by
# several test runs stalled this process for longer (no heartbeat: the robot stopped)
LOADED_TIMEOUT = "3"
_DOMAINS = itertools.count((os.getpid() % 50) * 2 + 120)  # 120..219, two per session spread


def _ros2_python() -> str:
    exe = os.environ.get("ROSCERT_ROS2_PYTHON") or str(ROOT / ".venv-ros2" / "bin" / "python")
    if not Path(exe).exists():
        pytest.fail(f"no ROS 2 Python at {exe}: run scripts/test (it builds .venv-ros2 with "
                    "roscert[ros2]) or set ROSCERT_ROS2_PYTHON")
    return exe


@pytest.fixture
def ros2_env(tmp_path: Path) -> dict[str, str]:
    """Environment of one test's ROS 2 graph: its own domain, localhost discovery, this tree's
    roscert, and its own temporary directory (to see that no spool is left behind)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(os.environ, ROS_DOMAIN_ID=str(next(_DOMAINS) % 230),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONPATH=str(ROOT / "src"),
               TMPDIR=str(tmp), ROS_LOG_DIR=str(tmp_path / "roslog"))
    env.pop("FASTDDS_DEFAULT_PROFILES_FILE", None)
    return env


def _start_run(env: dict[str, str], *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([_ros2_python(), "-m", "roscert", "run", "icreate", "--ros2",
                             "--watchdog", LOADED_TIMEOUT, *args],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _start_peer(env: dict[str, str], *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([_ros2_python(), str(PEER), *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _peer_result(peer: subprocess.Popen[str], timeout: float = 90) -> dict[str, Any]:
    out, err = peer.communicate(timeout=timeout)
    assert peer.returncode == 0, err
    data: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return data


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[str]]]:
    """Processes a test starts; any still running at the end are killed (by their own PID)."""
    started: list[subprocess.Popen[str]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.kill()
            p.communicate()


def test_goal_pose_from_an_rclpy_node_ends_in_the_rest_box(
        ros2_env: dict[str, str], cert_file: Path, rest_box: dict[str, Any], tmp_path: Path,
        procs: list[subprocess.Popen[str]]) -> None:
    """The done-when test of issue 13: goal on /goal_pose from an independent rclpy node,
    /cmd_vel and /odom received by it, the final /odom pose in the certificate's rest box; the
    run ends by itself, exit 0, and check-trace on its trace says checked."""
    trace = tmp_path / "run.jsonl"
    run = _start_run(ros2_env, "--sim-robot", "--cert", str(cert_file), "--duration", "60",
                     "--trace", str(trace))
    procs.append(run)
    peer = _start_peer(ros2_env, "--goal", "0.2,0.2", "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=90)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 0, (out, err)
    last = out.strip().splitlines()[-1]
    assert "goal (0.2, 0.2) reached" in last and "monitor: assumptions held" in last, out
    assert seen["matched"] and seen["moved"] and seen["last_cmd"] == [0.0, 0.0], seen
    assert seen["max_speed"] == pytest.approx(0.1), seen
    box = rest_box
    final = seen["last_odom"]
    assert box["x"][0] <= Fraction(final["x"]) <= box["x"][1], (final, box)
    assert box["y"][0] <= Fraction(final["y"]) <= box["y"][1], (final, box)
    # the pose covariance is the rest box's half-widths squared (x, y, yaw on the diagonal)
    cov = final["cov"]
    assert cov[0] == pytest.approx(float(((box["x"][1] - box["x"][0]) / 2) ** 2))
    assert cov[7] == pytest.approx(float(((box["y"][1] - box["y"][0]) / 2) ** 2))
    assert cov[35] > 0 and cov[14] == 0.0
    assert "/roscert_run" in seen["nodes"], seen["nodes"]
    # the live verdict and check-trace agree on the same recording. Time tolerance 1/5 s:
    # odometry is timed at its arrival, two rclpy deliveries (Twist to the simulated robot, its
    # /odom back) after the command's receive; on this loaded 2-core machine 1/100 s (the
    # default) was exceeded by 4 ms, 1/20 s by 14 ms
    chk = subprocess.run([sys.executable, "-m", "roscert", "check-trace", str(trace), "--cert",
                          str(cert_file), "--time-tolerance", "1/5"],
                         capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT / "src")))
    assert chk.returncode == 0 and "checked" in chk.stdout, chk.stdout + chk.stderr
    assert not list(Path(ros2_env["TMPDIR"]).iterdir())


def test_ros_args_namespace_remap_node_name_and_parameters(
        ros2_env: dict[str, str], cert_file: Path, procs: list[subprocess.Popen[str]]) -> None:
    """Standard --ros-args: node name, namespace, a remapped cmd_vel, and the certificate and goal
    policy as -p parameters."""
    run = _start_run(ros2_env, "--sim-robot", "--duration", "60", "--ros-args",
                     "-r", "__node:=ctl", "-r", "__ns:=/robot1", "-r", "cmd_vel:=wheels",
                     "-p", f"cert:={cert_file}", "-p", "goal_policy:=preempt")
    procs.append(run)
    peer = _start_peer(ros2_env, "--ns", "/robot1", "--topic", "move_base_simple/goal",
                       "--cmd-vel", "wheels", "--goal", "0.2,0.2", "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=90)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 0, (out, err)
    assert "/robot1/goal_pose" in out and "/robot1/move_base_simple/goal" in out, out
    assert "reached" in out.strip().splitlines()[-1], out
    assert "/robot1/ctl" in seen["nodes"], seen["nodes"]
    assert seen["moved"] and seen["odom"] > 0, seen


def test_malformed_and_uncertified_goals_are_rejected_and_the_controller_lives(
        ros2_env: dict[str, str], cert_file: Path, procs: list[subprocess.Popen[str]]) -> None:
    """NaN, inf, an unknown frame, a goal the certificate does not cover: one logged line each
    (stderr and /rosout); the certified goal after them still runs to the rest box."""
    run = _start_run(ros2_env, "--sim-robot", "--cert", str(cert_file), "--duration", "60")
    procs.append(run)
    peer = _start_peer(ros2_env, "--gap", "0.3", "--goal", "nan,0", "--goal", "inf,1",
                       "--goal", "0.2,0.2,base_link", "--goal", "100,0", "--goal", "0.2,0.2",
                       "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=90)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 0, (out, err)
    assert sum("goal rejected" in m for m in seen["rosout"]) == 4, seen["rosout"]
    rejected = [ln for ln in err.splitlines() if "goal rejected" in ln]
    assert len(rejected) == 4, err
    assert "position.x must be finite" in rejected[0] and "nan" in rejected[0]
    assert "position.x must be finite" in rejected[1] and "inf" in rejected[1]
    assert "frame 'base_link'" in rejected[2]
    assert "not the certificate's target" in rejected[3]
    assert all("goal rejected from ros2:" in ln for ln in rejected), rejected
    assert "reached" in out.strip().splitlines()[-1], out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_stops_the_robot_then_writes_the_bag_and_removes_spools(
        sig: signal.Signals, ros2_env: dict[str, str], tmp_path: Path, run_params: Path,
        procs: list[subprocess.Popen[str]]) -> None:
    """A signal mid-program: zero velocity reaches the peer, the bag and trace are written,
    no temporary file is left, exit 128 + N, and the line says the goal was not reached."""
    bag, trace = tmp_path / "run.mcap", tmp_path / "run.jsonl"
    run = _start_run(ros2_env, "--sim-robot", "--params", str(run_params), "--record", str(bag),
                     "--trace", str(trace))
    procs.append(run)
    peer = _start_peer(ros2_env, "--goal", "1,1", "--listen", "60")
    procs.append(peer)
    assert run.stdout is not None
    first = run.stdout.readline()
    assert first.startswith("roscert: running"), first
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and "MOVABLEBASE" not in _text(trace):
        time.sleep(0.1)  # until the driver has the first command: the robot moves
    time.sleep(0.5)
    run.send_signal(sig)
    out, err = run.communicate(timeout=60)
    out = first + out
    time.sleep(0.5)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 128 + sig, (run.returncode, out, err)
    assert seen["moved"] and seen["last_cmd"] == [0.0, 0.0], seen
    last = out.strip().splitlines()[-1]
    assert "not reached" in last and f"signal {sig.name}" in last, out
    assert "assumptions held" not in last
    from roscert.ros import read_bag

    msgs = read_bag(bag)
    cmd = [m for m in msgs if m.ros_name == "/cmd_vel"]
    assert cmd and cmd[-1].data["linear"]["x"] == 0.0 and cmd[-1].data["angular"]["z"] == 0.0
    assert any(m.ros_name == "/roscert/trace" for m in msgs)
    assert trace.exists() and not list(Path(ros2_env["TMPDIR"]).iterdir())


def _text(path: Path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        return ""


def test_goal_while_busy_is_rejected_by_default(
        ros2_env: dict[str, str], run_params: Path, procs: list[subprocess.Popen[str]]) -> None:
    """Policy reject: the second goal is refused in one line, the first program goes on; a run cut
    short by --duration says not reached and exits 3, never 'assumptions held'."""
    run = _start_run(ros2_env, "--sim-robot", "--params", str(run_params), "--duration", "6")
    procs.append(run)
    peer = _start_peer(ros2_env, "--goal", "1,1", "--goal", "0.5,0", "--gap", "1",
                       "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=60)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 3, (out, err)
    assert sum("goal rejected" in ln and "still running" in ln for ln in err.splitlines()) == 1
    last = out.strip().splitlines()[-1]
    assert "goal (1, 1) not reached" in last and "--duration" in last, last
    assert "assumptions held" not in last
    assert seen["last_cmd"] == [0.0, 0.0], seen


def test_goal_while_busy_preempts_with_policy_preempt(
        ros2_env: dict[str, str], run_params: Path, procs: list[subprocess.Popen[str]]) -> None:
    """Policy preempt: stop, then the program for the new goal runs to its end."""
    run = _start_run(ros2_env, "--sim-robot", "--params", str(run_params), "--duration", "12",
                     "--goal-policy", "preempt")
    procs.append(run)
    peer = _start_peer(ros2_env, "--goal", "1,1", "--goal", "0.3,0", "--gap", "1",
                       "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=60)
    peer.send_signal(signal.SIGTERM)
    _peer_result(peer)
    assert run.returncode == 0, (out, err)
    assert "preempts the running program" in err, err
    assert "halts the robot" in err, err
    last = out.strip().splitlines()[-1]
    assert "goal (0.3, 0): program completed" in last, last


def test_a_run_without_goals_is_not_a_success(ros2_env: dict[str, str],
                                              run_params: Path) -> None:
    r = subprocess.run([_ros2_python(), "-m", "roscert", "run", "icreate", "--ros2",
                        "--watchdog", LOADED_TIMEOUT, "--sim-robot", "--params",
                        str(run_params), "--duration", "1"], env=ros2_env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 3, (r.stdout, r.stderr)
    last = r.stdout.strip().splitlines()[-1]
    assert "no goal was run" in last and "0 events" in last and "assumptions held" not in last


def test_a_lost_robot_stops_the_run(ros2_env: dict[str, str], run_params: Path,
                                    procs: list[subprocess.Popen[str]]) -> None:
    """No --sim-robot: the peer is the robot's driver and stops publishing /odom after 3 s. The
    runner stops the robot (zero velocity), reports it and exits 69."""
    run = _start_run(ros2_env, "--params", str(run_params), "--duration", "60")
    procs.append(run)
    peer = _start_peer(ros2_env, "--publish-odom", "3", "--goal", "1,1", "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=60)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 69, (run.returncode, out, err)
    assert "no odometry for" in err, err
    assert seen["last_cmd"] == [0.0, 0.0], seen
    assert "assumptions held" not in out


def test_a_region_certificate_admits_goals_in_its_region_only(
        ros2_env: dict[str, str], region_cert_file: Path,
        procs: list[subprocess.Popen[str]]) -> None:
    """--cert with a region certificate: a goal outside the region is rejected, one inside runs
    and the final pose is within the certificate's distance bound of it."""
    run = _start_run(ros2_env, "--sim-robot", "--cert", str(region_cert_file), "--duration", "60")
    procs.append(run)
    peer = _start_peer(ros2_env, "--goal", "0.5,0.5", "--goal", "0.27,0.17", "--listen", "60")
    procs.append(peer)
    out, err = run.communicate(timeout=90)
    peer.send_signal(signal.SIGTERM)
    seen = _peer_result(peer)
    assert run.returncode == 0, (out, err)
    assert sum("outside the certificate's region" in ln for ln in err.splitlines()) == 1, err
    last = out.strip().splitlines()[-1]
    assert "goal (0.27, 0.17) reached" in last and "of the goal" in last, last
    d = Fraction(json.loads(region_cert_file.read_text())["distance_m"]["exact"])
    fx, fy = Fraction(seen["last_odom"]["x"]), Fraction(seen["last_odom"]["y"])
    assert (fx - Fraction(27, 100)) ** 2 + (fy - Fraction(17, 100)) ** 2 <= d * d, (fx, fy, d)
