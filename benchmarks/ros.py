"""ROS back-end timing on a real roscore (loopback): run ``python benchmarks/ros.py [--sends N]``.

Figures, measured in this run:

1. requested-delay honouring error (actual publish time − requested due time) over ≥ 1,000 delayed
   sends of a NodeRunner, p50/p99/max — against the peer, the paper's Java shim, whose
   ``java.util.Timer`` truncates each cumulative delay to whole milliseconds (error up to 1 ms
   by construction, plus timer latency): the peer figure is that truncation on the same requested
   delays, computed exactly;
2. end-to-end latency goal → first ``/cmd_vel`` Twist (controller + driver adapter), p50/p99;
3. runtime-monitor overhead per message (µs), target ≤ 50 µs;
4. the raw rospy Twist round trip (the transport's own floor) for comparison.

Other transports add themselves to ``TRANSPORTS`` (name → factory returning a Transport); the DDS
back end registers ``"dds"`` when ``roscert.ros._dds`` provides ``benchmark_transport()``.
A roscore is started on a free port unless ``ROS_MASTER_URI`` already answers.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
import xmlrpc.client
from collections.abc import Callable
from fractions import Fraction

from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Topic
from roscert.ros import (
    DriverAdapter,
    MonitorBounds,
    NodeRunner,
    ReceiveInfo,
    RosData,
    RuntimeMonitor,
    Transport,
    bind,
    twist_polar2d,
    vector3_cart2d,
    vector3_polar2d,
)

TARGET = Topic("TARGETPOS", Cart2D)
VEL = Topic("VELOCITY", Polar2D)


def _ros1() -> Transport:
    from roscert.ros import Ros1Transport

    return Ros1Transport("roscert_bench")


TRANSPORTS: dict[str, Callable[[], Transport]] = {"ros1": _ros1}
try:  # the DDS helper's hook, if present
    from roscert.ros import _dds

    if hasattr(_dds, "benchmark_transport"):
        TRANSPORTS["dds"] = _dds.benchmark_transport
except ImportError:
    pass


def pct(xs: list[float], p: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(p / 100 * len(s)))]


def _up(uri: str) -> bool:
    try:
        code, _, state = xmlrpc.client.ServerProxy(uri).getSystemState("/bench")
        return code == 1 and any(n == "/rosout" for n, _ in state[1])
    except OSError:
        return False


def start_roscore() -> subprocess.Popen[bytes] | None:
    if os.environ.get("ROS_MASTER_URI") and _up(os.environ["ROS_MASTER_URI"]):
        return None
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    home = tempfile.mkdtemp(prefix="roscert-bench-")
    os.environ.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
                      ROS_HOME=home, ROS_LOG_DIR=f"{home}/log")
    proc = subprocess.Popen(["roscore", "-p", str(port)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    while not _up(os.environ["ROS_MASTER_URI"]):
        time.sleep(0.05)
    return proc


def delay_error(tr: Transport, n: int, tag: str) -> tuple[list[float], list[float]]:
    """n delayed sends (blocks of 10 with random delays of 0.5–5 ms); returns (ours, java) errors, µs."""
    rng = random.Random(1)
    blocks = [[Fraction(rng.randrange(500, 5000), 10**6) for _ in range(10)]
              for _ in range(n // 10)]
    it = iter(blocks)

    def program(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
        ds = next(it)
        return [(d, Polar2D(c.x, Fraction(i))) for i, d in enumerate(ds)]

    agent = SoftwareAgent(PureHandler(TARGET, VEL, program), None, (TARGET,), (VEL,),
                          Fraction(1, 1000), Fraction(1, 1000))
    b_in = bind(TARGET, f"/bench_{tag}/in", vector3_cart2d())
    b_out = bind(VEL, f"/bench_{tag}/out", vector3_polar2d())
    runner = NodeRunner(agent, tr, [b_in, b_out])
    tr.advertise(b_in)
    tr.wait_for_subscribers(b_in, 1, 10)
    for _ in blocks:
        tr.publish(b_in, {"x": 1.0, "y": 0.0, "z": 0.0})
        time.sleep(0.06)
    runner.wait_idle(30)
    runner.close()
    ours = [(s.actual_ns - s.requested_ns) / 1e3 for s in runner.sends]
    java = []  # Java shim: Timer at Σ⌊1000·d_j⌋ ms after scheduling: error = truncation loss
    for ds in blocks:
        acc, acc_ms = Fraction(0), 0
        for d in ds:
            acc += d
            acc_ms += int(1000 * d)  # ⌊1000·d⌋ per message, summed (as ROSCoqShim.java)
            java.append(float(Fraction(acc_ms, 1000) - acc) * 1e6)
    return ours, java


def goal_to_cmd_vel(tr: Transport, n: int, tag: str) -> list[float]:
    agent = SoftwareAgent(PureHandler(TARGET, VEL, lambda c: [(Fraction(0), Polar2D(c.x, c.y))]),
                          None, (TARGET,), (VEL,), Fraction(0), Fraction(1, 1000))
    b_in = bind(TARGET, f"/bench_{tag}/goal", vector3_cart2d())
    b_vel = bind(VEL, f"/bench_{tag}/vel", vector3_polar2d())
    drv = DriverAdapter(tr, b_vel, cmd_vel=f"/bench_{tag}/cmd_vel", rate_hz=1, timeout=None)
    runner = NodeRunner(agent, tr, [b_in, b_vel])
    got: list[int] = []

    def on_twist(d: RosData, info: ReceiveInfo) -> None:
        if d["linear"]["x"] != 0.0:
            got.append(info.arrival_ns)

    tr.subscribe(bind(Topic("T", Polar2D), f"/bench_{tag}/cmd_vel", twist_polar2d()), on_twist)
    tr.advertise(b_in)
    tr.wait_for_subscribers(b_in, 1, 10)
    tr.wait_for_subscribers(drv.twist_binding, 2, 10)
    lat = []
    for i in range(n):
        k = len(got)
        t0 = time.monotonic_ns()
        tr.publish(b_in, {"x": 1.0 + i, "y": 0.0, "z": 0.0})
        deadline = time.monotonic() + 1
        while len(got) == k and time.monotonic() < deadline:
            time.sleep(0.0001)
        if len(got) > k:
            lat.append((got[k] - t0) / 1e3)
        time.sleep(0.005)
    runner.close()
    drv.close()
    return lat


def monitor_overhead(n: int) -> float:
    """µs per event for the monitor's exact checks (receive + send pairs, recorded times)."""
    from roscert.loe import Event, EventKind, EventRef, mk_delayed_mesg, mk_imm_mesg
    from roscert.ros._runner import SendKey

    agent = SoftwareAgent(PureHandler(TARGET, VEL, lambda c: []), None, (TARGET,), (VEL,),
                          Fraction(1, 1000), Fraction(1, 1000))
    mon = RuntimeMonitor(MonitorBounds(delivery=QInterval(Fraction(0), Fraction(1, 10))),
                         agents={"SWNODE": agent})
    evs = []
    t = Fraction(0)
    for i in range(n):
        t += Fraction(1234567, 10**9)
        r = Event("SWNODE", 2 * i, t, EventKind.RECEIVE, mk_imm_mesg(TARGET, None), None,
                  EventRef("X", i))
        s = Event("SWNODE", 2 * i + 1, t + Fraction(1, 1000) + Fraction(3, 1000),
                  EventKind.SEND, mk_delayed_mesg(VEL, None, Fraction(3, 1000)), 0, r.ref)
        evs.append((r, None))
        evs.append((s, SendKey("/me", "/v", i)))
    t0 = time.perf_counter_ns()
    for ev, key in evs:
        mon.on_event(ev, key)
    return (time.perf_counter_ns() - t0) / len(evs) / 1e3


def raw_round_trip(n: int) -> list[float]:
    import rospy
    from geometry_msgs.msg import Twist

    got: list[int] = []
    sub = rospy.Subscriber("/bench_raw", Twist, lambda m: got.append(time.monotonic_ns()))
    pub = rospy.Publisher("/bench_raw", Twist, queue_size=100)
    while pub.get_num_connections() == 0:
        time.sleep(0.01)
    lat = []
    for _ in range(n):
        k = len(got)
        t0 = time.monotonic_ns()
        pub.publish(Twist())
        while len(got) == k:
            time.sleep(0.0001)
        lat.append((got[k] - t0) / 1e3)
    sub.unregister()
    pub.unregister()
    return lat


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sends", type=int, default=1000)
    ap.add_argument("--goals", type=int, default=200)
    ap.add_argument("--switch-interval", type=float, default=None,
                    help="sys.setswitchinterval (s) for the run; Python's default is 0.005")
    args = ap.parse_args()
    if args.switch_interval:
        sys.setswitchinterval(args.switch_interval)
    core = start_roscore()
    try:
        rows = []
        for name, factory in TRANSPORTS.items():
            tr = factory()
            ours, java = delay_error(tr, args.sends, name)
            lat = goal_to_cmd_vel(tr, args.goals, name)
            rows.append((name, ours, java, lat))
        mon = monitor_overhead(20000)
        raw = raw_round_trip(args.goals)
        print(f"{'figure':52} {'roscert':>10} {'peer':>10} {'ratio':>7}")
        for name, ours, java, lat in rows:
            for p in (50, 99):
                a, b = pct([abs(x) for x in ours], p), pct([abs(x) for x in java], p)
                print(f"[{name}] |delay error| p{p} µs (peer: Java ms timer) "
                      f"{a:>10.1f} {b:>10.1f} {a / b:>7.3f}")
            a, b = max(abs(x) for x in ours), max(abs(x) for x in java)
            print(f"[{name}] |delay error| max µs (n={len(ours)})".ljust(52)
                  + f" {a:>10.1f} {b:>10.1f} {a / b:>7.3f}")
            for p in (50, 99):
                a, b = pct(lat, p), pct(raw, p)
                print(f"[{name}] goal→/cmd_vel p{p} µs (peer: raw rospy Twist RTT)".ljust(52)
                      + f" {a:>10.1f} {b:>10.1f} {a / b:>7.3f}")
        print(f"{'monitor overhead per event µs (target 50)':52} {mon:>10.2f} {50.0:>10.1f} "
              f"{mon / 50:>7.3f}")
    finally:
        if core is not None:
            os.killpg(core.pid, signal.SIGINT)
            core.wait(15)
    sys.stdout.flush()
    os._exit(0)  # rospy's threads do not exit on their own


if __name__ == "__main__":
    main()
