"""ROS back-end timing on a real roscore (loopback): run ``python benchmarks/ros.py [--sends N]
[--stress N] [--busy-hz HZ] [--no-realtime]``.

Figures, measured in this run (the header line gives the machine load before and after, and the
conditions):

0. where a delay error can come from, measured alone: the wake-up lateness of a plain
   ``threading.Event.wait(d)`` in a normal thread (what a naive shim gets), and of the bare
   :class:`~roscert.ros.Scheduler` the runner uses (same policy as the runner), with no transport;
1. requested-delay honouring error over ≥ 1,000 delayed sends of a NodeRunner (blocks of 10,
   cumulative delays of 0.5–5 ms, a subscriber in this process so every publish really
   serialises and queues), p50/p99/max of *publish call begins − requested due time* (the send
   event's time, :class:`~roscert.ros._runner.SendRecord`), against the peer, the paper's Java
   shim, whose ``java.util.Timer`` truncates each cumulative delay to whole milliseconds: the peer
   figure is that truncation on the same requested delays, computed exactly (timer latency not
   included); and the publish call's own duration (begins → returns), p50/p99/max;
2. end-to-end latency goal → first ``/cmd_vel`` Twist (controller + driver adapter), p50/p99;
3. runtime-monitor overhead per message (µs), target ≤ 50 µs;
4. the raw rospy Twist round trip (the transport's own floor) for comparison, and a raw rospy
   relay with the same three hops as figure 2 (goal, command, Twist: the same topology).

Conditions: ``--stress N`` runs N CPU-burning processes throughout (``benchmarks/_load.py``);
``--busy-hz HZ`` makes rospy busy in this process — a child process publishes
``nav_msgs/Odometry`` at HZ to a topic this process subscribes to, so rospy's receive thread
competes for the GIL; ``--no-realtime`` runs the schedulers ``SCHED_OTHER`` (what an unprivileged
user gets); ``--switch-interval S`` sets ``sys.setswitchinterval``; ``--tune`` calls
:func:`roscert.ros.tune_for_timing` (switch interval 0.5 ms or ``S``, ``gc.freeze()``) once
everything is set up. The header also lists every garbage collection during
the measurements (count and longest pause per generation).

Other transports add themselves to ``TRANSPORTS`` (name → factory returning a Transport); the DDS
back end registers ``"dds"`` when ``roscert.ros._dds`` provides ``benchmark_transport()``.
A roscore is started on a free port unless ``ROS_MASTER_URI`` already answers.
"""

from __future__ import annotations

import argparse
import gc
import os
import random
import select
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from _load import CpuStress, load_text
from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Topic
from roscert.ros import (
    DriverAdapter,
    MonitorBounds,
    NodeRunner,
    ReceiveInfo,
    RosData,
    RosMaster,
    RuntimeMonitor,
    Scheduler,
    Transport,
    bind,
    master_ready,
    odometry_sample,
    tune_for_timing,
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


def start_roscore() -> RosMaster | None:
    """A :class:`~roscert.ros.RosMaster` on a free loopback port (``ROS_*`` exported), unless
    ``ROS_MASTER_URI`` already names a running master (then ``None``)."""
    if os.environ.get("ROS_MASTER_URI") and master_ready(os.environ["ROS_MASTER_URI"]):
        return None
    master = RosMaster(tempfile.mkdtemp(prefix="roscert-bench-"))
    master.start()
    return master


def _delays(n: int) -> list[list[int]]:
    """n requested delays (ns) in blocks of 10, each 0.5–5 ms (µs resolution), deterministic."""
    rng = random.Random(1)
    return [[rng.randrange(500, 5000) * 1000 for _ in range(10)] for _ in range(n // 10)]


def event_wait_lateness(n: int) -> list[float]:
    """Wake-up lateness (µs) of ``threading.Event.wait(d)`` in a plain thread, d as the sends."""
    ev = threading.Event()
    out: list[float] = []
    for block in _delays(n):
        for d in block:
            due = time.monotonic_ns() + d
            ev.wait(d / 1e9)
            out.append((time.monotonic_ns() - due) / 1e3)
    return out


def scheduler_lateness(n: int, realtime: bool) -> tuple[list[float], str, int]:
    """Lateness (µs) of the bare runner Scheduler: blocks of 10 cumulative due times, as the
    runner schedules them; returns (lateness, policy, final margin ns)."""
    sched = Scheduler(realtime=realtime, name="roscert-bench-sched")
    out: list[float] = []
    done = threading.Event()
    for block in _delays(n):
        done.clear()
        due = time.monotonic_ns()
        for i, d in enumerate(block):
            due += d

            def fire(t: int, due: int = due, last: bool = i == 9) -> None:
                out.append((t - due) / 1e3)
                if last:
                    done.set()

            sched.call_at(due, fire)
        done.wait(5)
        time.sleep(0.01)
    sched.stop()
    return out, sched.policy, sched.margin_ns


def delay_error(tr: Transport, n: int, tag: str,
                realtime: bool) -> tuple[list[float], list[float], list[float], str]:
    """n delayed sends (blocks of 10 with random delays of 0.5–5 ms); returns the errors (µs) of
    ours and of the Java peer, our publish call durations (µs) and the scheduler's policy."""
    blocks = [[Fraction(d, 10**9) for d in b] for b in _delays(n)]
    it = iter(blocks)

    def program(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
        ds = next(it)
        return [(d, Polar2D(c.x, Fraction(i))) for i, d in enumerate(ds)]

    agent = SoftwareAgent(PureHandler(TARGET, VEL, program), None, (TARGET,), (VEL,),
                          Fraction(1, 1000), Fraction(1, 1000))
    b_in = bind(TARGET, f"/bench_{tag}/in", vector3_cart2d())
    b_out = bind(VEL, f"/bench_{tag}/out", vector3_polar2d())
    runner = NodeRunner(agent, tr, [b_in, b_out], realtime=realtime)
    received: list[int] = []
    tr.subscribe(b_out, lambda d, info: received.append(info.arrival_ns))
    tr.advertise(b_in)
    if not (tr.wait_for_subscribers(b_in, 1, 10) and runner.wait_for_subscribers(VEL, 1, 10)):
        raise RuntimeError(f"[{tag}] benchmark topics did not connect")
    for _ in blocks:
        tr.publish(b_in, {"x": 1.0, "y": 0.0, "z": 0.0})
        time.sleep(0.06)
    runner.wait_idle(30)
    runner.close()
    if len(runner.sends) != n:
        raise RuntimeError(f"[{tag}] {len(runner.sends)} of {n} sends went out")
    ours = [(s.actual_ns - s.requested_ns) / 1e3 for s in runner.sends]
    dur = [(s.returned_ns - s.actual_ns) / 1e3 for s in runner.sends]
    java = []  # Java shim: Timer at Σ⌊1000·d_j⌋ ms after scheduling: error = truncation loss
    for ds in blocks:
        acc, acc_ms = Fraction(0), 0
        for d in ds:
            acc += d
            acc_ms += int(1000 * d)  # ⌊1000·d⌋ per message, summed (as ROSCoqShim.java)
            java.append(float(Fraction(acc_ms, 1000) - acc) * 1e6)
    return ours, java, dur, runner.scheduler.policy


def goal_to_cmd_vel(tr: Transport, n: int, tag: str, realtime: bool) -> list[float]:
    agent = SoftwareAgent(PureHandler(TARGET, VEL, lambda c: [(Fraction(0), Polar2D(c.x, c.y))]),
                          None, (TARGET,), (VEL,), Fraction(0), Fraction(1, 1000))
    b_in = bind(TARGET, f"/bench_{tag}/goal", vector3_cart2d())
    b_vel = bind(VEL, f"/bench_{tag}/vel", vector3_polar2d())
    drv = DriverAdapter(tr, b_vel, cmd_vel=f"/bench_{tag}/cmd_vel", rate_hz=1, timeout=None)
    runner = NodeRunner(agent, tr, [b_in, b_vel], realtime=realtime)
    got: list[int] = []
    arrived = threading.Event()

    def on_twist(d: RosData, info: ReceiveInfo) -> None:
        if d["linear"]["x"] != 0.0:
            got.append(info.arrival_ns)
            arrived.set()

    tr.subscribe(bind(Topic("T", Polar2D), f"/bench_{tag}/cmd_vel", twist_polar2d()), on_twist)
    tr.advertise(b_in)
    tr.wait_for_subscribers(b_in, 1, 10)
    tr.wait_for_subscribers(drv.twist_binding, 2, 10)
    lat = []
    for i in range(n):
        k = len(got)
        arrived.clear()
        t0 = time.monotonic_ns()
        tr.publish(b_in, {"x": 1.0 + i, "y": 0.0, "z": 0.0})
        # a blocking wait (no polling: this thread must not compete for the GIL meanwhile)
        arrived.wait(1.0)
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
        # the next receive after the previous send (4 ms after its receive): a valid run. A step
        # of 1.23 ms put every receive before the previous send, so each event was a
        # timeIndexConsistent breach and the figure timed breach logging, not the checks
        t += Fraction(5234567, 10**9)
        r = Event("SWNODE", 2 * i, t, EventKind.RECEIVE, mk_imm_mesg(TARGET, None), None,
                  EventRef("X", i))
        s = Event("SWNODE", 2 * i + 1, t + Fraction(1, 1000) + Fraction(3, 1000),
                  EventKind.SEND, mk_delayed_mesg(VEL, None, Fraction(3, 1000)), 0, r.ref)
        evs.append((r, None))
        evs.append((s, SendKey("/me", "/v", i)))
    t0 = time.perf_counter_ns()
    for ev, key in evs:
        mon.on_event(ev, key)
    took = (time.perf_counter_ns() - t0) / len(evs) / 1e3
    assert mon.verdict().valid, mon.verdict().first  # the checks of a valid run, not breaches
    return took


class GcPauses:
    """Every garbage collection while installed (``gc.callbacks``): generation and pause (µs)."""

    def __init__(self) -> None:
        self.pauses: list[tuple[int, float]] = []
        self._t0 = 0

    def __call__(self, phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            self._t0 = time.perf_counter_ns()
        else:
            self.pauses.append((info["generation"], (time.perf_counter_ns() - self._t0) / 1e3))

    def text(self) -> str:
        by_gen = {g: [p for gg, p in self.pauses if gg == g] for g in (0, 1, 2)}
        return "GC pauses " + ", ".join(
            f"gen{g} {len(ps)}× max {max(ps, default=0.0):.0f} µs" for g, ps in by_gen.items())


def busy_child(hz: float) -> int:
    """The ``--busy-hz`` load: publish ``nav_msgs/Odometry`` on ``/bench_busy`` at ``hz`` until
    stdin closes (the parent's exit)."""
    import rospy
    from nav_msgs.msg import Odometry

    rospy.init_node("roscert_bench_busy", anonymous=True, disable_signals=True)
    pub = rospy.Publisher("/bench_busy", Odometry, queue_size=100)
    while pub.get_num_connections() == 0:
        time.sleep(0.01)
    sys.stdout.write("ready\n")
    sys.stdout.flush()
    msg, period, k = Odometry(), 1.0 / hz, 0
    msg.pose.pose.orientation.w = 1.0
    t0 = time.monotonic()
    while not select.select([sys.stdin], [], [], 0)[0]:
        msg.pose.pose.position.x = float(k)
        pub.publish(msg)
        k += 1
        time.sleep(max(0.0, t0 + k * period - time.monotonic()))
    os._exit(0)


def start_busy(tr: Transport, hz: float) -> tuple[subprocess.Popen[str], list[int]]:
    """Subscribe to ``/bench_busy`` through ``tr`` (conversion included, as a real subscriber)
    and start the child that floods it; returns (child, arrival list)."""
    got: list[int] = []
    b_busy = bind(Topic("BUSY", object), "/bench_busy", odometry_sample())

    def on_busy(d: RosData, info: ReceiveInfo) -> None:
        b_busy.from_ros(d)  # the conversion a real odometry subscriber does
        got.append(info.arrival_ns)

    tr.subscribe(b_busy, on_busy)
    child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--busy-child", str(hz)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    ready, _, _ = select.select([child.stdout], [], [], 20)
    if not ready or child.stdout.readline() != "ready\n":
        child.kill()
        raise RuntimeError("busy publisher did not start")
    return child, got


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


def raw_relay(n: int) -> list[float]:
    """The same three hops as ``goal_to_cmd_vel`` in plain rospy — a goal ``Vector3``, a
    callback that publishes a ``Vector3`` command, a callback that publishes the ``Twist`` —
    timed the same way (a blocking wait per goal): the peer with the same topology."""
    import rospy
    from geometry_msgs.msg import Twist, Vector3

    got: list[int] = []
    arrived = threading.Event()

    def on_twist(_m: Any) -> None:
        got.append(time.monotonic_ns())
        arrived.set()

    vel = rospy.Publisher("/bench_relay/vel", Vector3, queue_size=100)
    cmd = rospy.Publisher("/bench_relay/cmd_vel", Twist, queue_size=100)

    def on_goal(m: Any) -> None:
        vel.publish(Vector3(m.x, m.y, 0.0))

    def on_vel(m: Any) -> None:
        t = Twist()
        t.linear.x, t.angular.z = m.x, m.y
        cmd.publish(t)

    subs = [rospy.Subscriber("/bench_relay/goal", Vector3, on_goal),
            rospy.Subscriber("/bench_relay/vel", Vector3, on_vel),
            rospy.Subscriber("/bench_relay/cmd_vel", Twist, on_twist)]
    goal = rospy.Publisher("/bench_relay/goal", Vector3, queue_size=100)
    for p in (goal, vel, cmd):
        while p.get_num_connections() == 0:
            time.sleep(0.01)
    lat = []
    for i in range(n):
        k = len(got)
        arrived.clear()
        t0 = time.monotonic_ns()
        goal.publish(Vector3(1.0 + i, 0.0, 0.0))
        arrived.wait(1.0)
        if len(got) > k:
            lat.append((got[k] - t0) / 1e3)
        time.sleep(0.005)
    for x in (*subs, goal, vel, cmd):
        x.unregister()
    return lat


def _row(label: str, a: float, b: float | None) -> str:
    if b is None:
        return f"{label:58} {a:>10.1f} {'—':>10} {'—':>7}"
    return f"{label:58} {a:>10.1f} {b:>10.1f} {a / b:>7.3f}"


def _spread(label: str, xs: list[float], peer: list[float] | None = None) -> list[str]:
    """p50, p99 and max rows of |xs| (µs) against |peer|."""
    ax = [abs(x) for x in xs]
    ap = [abs(x) for x in peer] if peer is not None else None
    out = [_row(f"{label} p{p}", pct(ax, p), pct(ap, p) if ap else None) for p in (50, 99)]
    out.append(_row(f"{label} max (n={len(xs)})", max(ax), max(ap) if ap else None))
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sends", type=int, default=1000)
    ap.add_argument("--goals", type=int, default=200)
    ap.add_argument("--stress", type=int, default=0, metavar="N",
                    help="run N CPU-burning processes throughout")
    ap.add_argument("--busy-hz", type=float, default=0, metavar="HZ",
                    help="flood a topic this process subscribes to with Odometry at HZ")
    ap.add_argument("--no-realtime", action="store_true",
                    help="keep the scheduler threads SCHED_OTHER (no SCHED_FIFO)")
    ap.add_argument("--transports", default=",".join(TRANSPORTS),
                    help=f"comma-separated subset of {','.join(TRANSPORTS)}")
    ap.add_argument("--switch-interval", type=float, default=None,
                    help="sys.setswitchinterval (s) for the run; Python's default is 0.005")
    ap.add_argument("--tune", action="store_true",
                    help="roscert.ros.tune_for_timing() once set up (switch interval 0.5 ms unless "
                         "--switch-interval is given, gc.freeze())")
    ap.add_argument("--busy-child", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.busy_child is not None:
        return busy_child(args.busy_child)
    if args.sends < 1000:
        print(f"note: {args.sends} sends (the issue's figure needs >= 1000)")
    if args.switch_interval:
        sys.setswitchinterval(args.switch_interval)
    realtime = not args.no_realtime
    names = [n for n in args.transports.split(",") if n]
    before = load_text()
    core = start_roscore()
    busy: subprocess.Popen[str] | None = None
    try:
        with CpuStress(args.stress):
            trs = {name: TRANSPORTS[name]() for name in names}
            busy_got: list[int] = []
            if args.busy_hz:
                busy, busy_got = start_busy(next(iter(trs.values())), args.busy_hz)
            if args.tune:
                tune_for_timing(args.switch_interval or 0.0005)
            t_busy = time.monotonic()
            gcp = GcPauses()
            gc.callbacks.append(gcp)
            waits = event_wait_lateness(args.sends)
            sched, policy, margin = scheduler_lateness(args.sends, realtime)
            rows = []
            for name, tr in trs.items():
                ours, java, dur, _ = delay_error(tr, args.sends, name, realtime)
                lat = goal_to_cmd_vel(tr, args.goals, name, realtime)
                rows.append((name, ours, java, dur, lat))
            busy_rate = len(busy_got) / (time.monotonic() - t_busy) if args.busy_hz else 0.0
            gc.callbacks.remove(gcp)
            mon = monitor_overhead(20000)
            raw = raw_round_trip(args.goals)
            relay = raw_relay(args.goals)
            after = load_text()
        print(f"conditions: scheduler {policy} (margin now {margin / 1e3:.0f} µs), "
              f"stress {args.stress} proc, rospy busy "
              + (f"{busy_rate:.0f} Odometry/s received" if args.busy_hz else "no")
              + f", switch interval {sys.getswitchinterval() * 1e3:g} ms; {gcp.text()}; "
              f"{before} before, {after} after")
        print(f"{'figure (µs)':58} {'roscert':>10} {'peer':>10} {'ratio':>7}")
        for line in _spread("[os] Event.wait(d) lateness (SCHED_OTHER)", waits):
            print(line)
        for line in _spread(f"[sched] bare Scheduler lateness ({policy})", sched):
            print(line)
        for name, ours, java, dur, lat in rows:
            for line in _spread(f"[{name}] |delay error| (peer: Java ms timer)", ours, java):
                print(line)
            for line in _spread(f"[{name}] publish call duration", dur):
                print(line)
            for p in (50, 99):
                print(_row(f"[{name}] goal→/cmd_vel p{p} (peer: raw rospy Twist RTT)",
                           pct(lat, p), pct(raw, p)))
            for p in (50, 99):
                print(_row(f"[{name}] goal→/cmd_vel p{p} (peer: raw rospy 3-hop relay)",
                           pct(lat, p), pct(relay, p)))
        print(_row("monitor overhead per event (target 50)", mon, 50.0))
    finally:
        if busy is not None:
            busy.kill()
            busy.wait(5)
        if core is not None:
            core.stop()
    sys.stdout.flush()
    os._exit(0)  # rospy's threads do not exit on their own


if __name__ == "__main__":
    main()
