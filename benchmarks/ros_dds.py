"""Benchmark: roscert's node runner on the ROS 2 wire (Cyclone DDS, loopback) vs plain DDS peers.

Two figures, each measured for roscert and for a peer in the same run, with the node under test in
a **separate process** (so every message crosses the loopback network, not Cyclone's in-process
shortcut) and this process as the outside world:

* **delay honouring** — a handler answers each input with a block of 10 messages whose requested
  delays are 0–4 ms (``≥ 1,000`` sends in all). The error of a send is the instant its write call
  *begins* minus the ``SwSemantics`` due time ``t_recv + procTime + Σ_{j≤i} d_j`` (procTime = 0),
  on ``CLOCK_MONOTONIC`` (shared by both processes); the write call's own duration (begins →
  returns) is a separate figure. roscert: :class:`~roscert.ros._runner.NodeRunner` (exact due
  times, the two-stage :class:`~roscert.ros.Scheduler`, ``SCHED_FIFO`` when permitted). Peer: the
  Haskell shim's ``delayMsgs`` (spec §4.6) — ``sleep(d_i)`` before each write, chained — on plain
  Cyclone DDS. "delivered" adds the wire: arrival here minus due.
* **goal → first cmd_vel** — a ``geometry_msgs/PoseStamped`` goal goes to the controller node,
  whose first output (``geometry_msgs/Vector3`` on ``/icreate_vel``) goes through the driver adapter
  to a ``geometry_msgs/Twist`` on ``/cmd_vel``; latency is goal publish → Twist arrival. roscert:
  the iCreate controller (:func:`roscert.robots.icreate.controller`: ``robotPureProgam`` on
  computable reals) in a NodeRunner + :class:`~roscert.ros._driver.DriverAdapter` on
  :class:`~roscert.ros._dds.DdsTransport` (payload conversions to exact rationals and back, trace
  recording), with program constants scaled (1000 rad/s, 100 m/s, 5 ms pause, procTime 0) so that a
  whole four-command block lasts a few milliseconds; the next goal is sent after it. Peer: two
  plain DDS relays (goal → Vector3 → Twist, turn direction = sign of y) with no program, no
  conversion, no scheduler, no trace.

Usage: ``python benchmarks/ros_dds.py [--blocks 100] [--goals 200] [--stress N] [--no-realtime]``
(``--stress N``: N CPU-burning processes throughout, ``benchmarks/_load.py``; ``--no-realtime``:
the node's schedulers stay ``SCHED_OTHER``); ``dds_figures()`` returns the table for
``benchmarks/run_all``, with the machine load before and after in its notes. Ratio = roscert /
peer (lower is better for roscert).
"""

from __future__ import annotations

import argparse
import json
import os
import select
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from _load import CpuStress, load_text
from _table import Row, Table
from roscert.agents import PureHandler, SoftwareAgent
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Topic
from roscert.robots.icreate import TARGETPOS, VELOCITY
from roscert.ros._convert import Codec, bind, pose_stamped_cart2d, twist_polar2d, vector3_polar2d
from roscert.ros._dds import DOMAIN_ENV, DdsTransport, ensure_loopback_env
from roscert.ros._driver import DriverAdapter
from roscert.ros._runner import NS_PER_S, NodeRunner, ReceiveInfo, RosData, TopicBinding

BLOCK = 10
IN_T, OUT_T = Topic("BENCH_IN", int), Topic("BENCH_OUT", int)
INT64 = Codec("std_msgs/Int64", lambda p: {"data": int(p)}, lambda d: int(d["data"]))
B_IN, B_OUT = bind(IN_T, "/bench_in", INT64), bind(OUT_T, "/bench_out", INT64)
B_GOAL = bind(TARGETPOS, "/bench_goal", pose_stamped_cart2d())
B_VEL = bind(VELOCITY, "/bench_icreate_vel", vector3_polar2d())
CMD_VEL = "/bench_cmd_vel"
B_TWIST = bind(Topic("CMD_VEL", Polar2D), CMD_VEL, twist_polar2d())


def block_delays(b: int) -> list[Fraction]:
    """The requested delays (seconds) of block ``b``: 0–4 ms, deterministic."""
    return [Fraction((b * 7 + i * 3) % 5, 1000) for i in range(BLOCK)]


ROT = Fraction(1000)
"""The scaled turning speed (rad/s): the first command of goal ``g`` is ``(0, ±ROT)``."""


def goal_of(g: int) -> Cart2D[Fraction]:
    """Goal ``g``: the sign of y alternates, so consecutive first commands differ."""
    return Cart2D(Fraction(1, 10), Fraction(1 if g % 2 == 0 else -1, 10) * Fraction(g + 10, 20))


def first_turn(g: int) -> float:
    """The angular velocity (rad/s) of goal ``g``'s first command."""
    return float(ROT if goal_of(g).y > 0 else -ROT)


def _icreate_agent() -> SoftwareAgent[None]:
    from roscert.robots.icreate import DEFAULT_PARAMS, controller

    params = DEFAULT_PARAMS.replace(
        rotspeed=ROT, linspeed=Fraction(100), delay=Fraction(5, 1000), reac_time=Fraction(0),
        proc_time=Fraction(0), send_time_acc=Fraction(1, 1000),
        expected_deliv_delay=Fraction(1, 1000), deliv_delay_var=Fraction(1, 1000))
    return controller(params)


# ---------------------------------------------------------------------------------------------
# the node under test (child process)


def _child_roscert(realtime: bool) -> dict[str, Any]:
    delay_agent = SoftwareAgent(
        PureHandler(IN_T, OUT_T, lambda b: [(d, b * BLOCK + i) for i, d in enumerate(block_delays(b))]),
        None, (IN_T,), (OUT_T,), Fraction(0), Fraction(1, 1000))
    goal_agent = _icreate_agent()
    tr = DdsTransport("bench_node")
    delay_runner = NodeRunner(delay_agent, tr, [B_IN, B_OUT], loc="DELAYNODE", realtime=realtime)
    goal_runner = NodeRunner(goal_agent, tr, [B_GOAL, B_VEL], loc="SWNODE", realtime=realtime)
    driver = DriverAdapter(tr, B_VEL, cmd_vel=CMD_VEL, timeout=None)
    _ready_and_wait(lambda: tr.wait_for_subscribers(B_OUT, 1, 10)
                    and tr.wait_for_subscribers(driver.twist_binding, 1, 10))
    sends = list(delay_runner.sends)
    policy = delay_runner.scheduler.policy
    delay_runner.close()
    goal_runner.close()
    driver.close()
    tr.close()
    return {"requested_ns": [s.requested_ns for s in sends],
            "actual_ns": [s.actual_ns for s in sends],
            "returned_ns": [s.returned_ns for s in sends], "policy": policy}


def _child_peer() -> dict[str, Any]:
    """Plain Cyclone DDS, the same topics and types, no roscert runner."""
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic as DdsTopic

    from roscert.ros._dds import dds_topic_name, open_participant, ros2_qos
    from roscert.ros._dds_types import Int64, Twist, Vector3, idl_type

    dp = open_participant()
    qos = ros2_qos(depth=None)

    def topic(b: TopicBinding) -> Any:
        return DdsTopic(dp, dds_topic_name(b.ros_name), idl_type(b.ros_type), qos=qos)

    r_in, r_goal, r_vel = (DataReader(dp, topic(b), qos=qos) for b in (B_IN, B_GOAL, B_VEL))
    w_out, w_vel, w_twist = (DataWriter(dp, topic(b), qos=qos) for b in (B_OUT, B_VEL, B_TWIST))
    ws = WaitSet(dp)
    mask = SampleState.Any | ViewState.Any | InstanceState.Any
    conds = {r: ReadCondition(r, mask) for r in (r_in, r_goal, r_vel)}
    for c in conds.values():
        ws.attach(c)
    requested: list[int] = []
    actual: list[int] = []
    returned: list[int] = []
    stop = threading.Event()

    def loop() -> None:
        while not stop.is_set():
            ws.wait(50_000_000)
            for r, c in conds.items():
                for s in r.take(N=64, condition=c):
                    t_recv = time.monotonic_ns()
                    if r is r_in:  # Haskell shim: threadDelay before each message, chained
                        due = Fraction(t_recv)
                        for i, d in enumerate(block_delays(s.data)):
                            time.sleep(float(d))
                            sample = Int64(s.data * BLOCK + i)
                            actual.append(time.monotonic_ns())  # the write begins
                            w_out.write(sample)
                            returned.append(time.monotonic_ns())
                            due += d * NS_PER_S
                            requested.append(round(due))
                    elif r is r_goal:
                        w_vel.write(Vector3(0.0, float(ROT) if s.pose.position.y > 0
                                            else -float(ROT), 0.0))
                    else:
                        w_twist.write(Twist(Vector3(s.x, 0.0, 0.0), Vector3(0.0, 0.0, s.y)))

    th = threading.Thread(target=loop, daemon=True)
    th.start()

    def matched() -> bool:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if (w_out.get_publication_matched_status().current_count >= 1
                    and w_twist.get_publication_matched_status().current_count >= 1):
                return True
            time.sleep(0.002)
        return False

    _ready_and_wait(matched)
    stop.set()
    th.join(2)
    return {"requested_ns": requested, "actual_ns": actual, "returned_ns": returned,
            "policy": "SCHED_OTHER"}


def _ready_and_wait(ready: Callable[[], bool]) -> None:
    if not ready():
        raise SystemExit("bench child: the measuring process did not subscribe within 10 s")
    sys.stdout.write("ready\n")
    sys.stdout.flush()
    sys.stdin.read()  # the parent closes our stdin when it is done measuring


# ---------------------------------------------------------------------------------------------
# the measuring process


def _pct(xs: list[int], q: float) -> float:
    s = sorted(xs)
    return float(s[min(len(s) - 1, max(0, round(q * (len(s) - 1))))])


class _Listener:
    def __init__(self, tr: DdsTransport) -> None:
        self.out: list[tuple[int, int]] = []  # (value, arrival_ns)
        self.twists: list[tuple[float, int]] = []  # (angular.z, arrival_ns)
        self.cv = threading.Condition()
        tr.subscribe(B_OUT, self._on_out)
        tr.subscribe(B_TWIST, self._on_twist)

    def _on_out(self, d: RosData, info: ReceiveInfo) -> None:
        with self.cv:
            self.out.append((int(d["data"]), info.arrival_ns))
            self.cv.notify_all()

    def _on_twist(self, d: RosData, info: ReceiveInfo) -> None:
        with self.cv:
            self.twists.append((float(d["angular"]["z"]), info.arrival_ns))
            self.cv.notify_all()

    def wait(self, cond: Callable[[], bool], timeout: float = 10.0) -> None:
        with self.cv:
            if not self.cv.wait_for(cond, timeout):
                raise RuntimeError("benchmark: expected DDS messages did not arrive")


def _measure(kind: str, blocks: int, goals: int, realtime: bool) -> dict[str, Any]:
    child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--child", kind]
                             + ([] if realtime else ["--no-realtime"]),
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    assert child.stdin is not None and child.stdout is not None
    tr = DdsTransport("bench_world")
    try:
        lis = _Listener(tr)
        tr.advertise(B_IN)
        tr.advertise(B_GOAL)
        ready, _, _ = select.select([child.stdout], [], [], 20)
        if not ready or child.stdout.readline() != "ready\n":
            raise RuntimeError(f"benchmark child ({kind}) did not start")
        if not (tr.wait_for_subscribers(B_IN, 1, 10) and tr.wait_for_subscribers(B_GOAL, 1, 10)):
            raise RuntimeError("benchmark child did not subscribe")
        for b in range(blocks):  # one block at a time: errors are the scheduler's, not queueing
            tr.publish(B_IN, {"data": b})
            lis.wait(lambda b=b: len(lis.out) >= (b + 1) * BLOCK)
        latencies: list[int] = []
        for g in range(goals):
            w = first_turn(g)
            start = len(lis.twists)
            t0 = time.monotonic_ns()
            tr.publish(B_GOAL, B_GOAL.to_ros(goal_of(g)))
            lis.wait(lambda w=w, start=start: any(z == w for z, _ in lis.twists[start:]))
            latencies.append(next(t for z, t in lis.twists[start:] if z == w) - t0)
            time.sleep(0.02)  # the rest of the block (< 10 ms): the next goal is not queued
        out, err = child.communicate(timeout=20)  # closing its stdin ends the child
        if child.returncode != 0:
            raise RuntimeError(f"benchmark child ({kind}) failed: {err}")
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        tr.close()
    res = json.loads(out.strip().splitlines()[-1])
    req, act, ret = res["requested_ns"], res["actual_ns"], res["returned_ns"]
    if len(req) != blocks * BLOCK or [v for v, _ in lis.out] != list(range(blocks * BLOCK)):
        raise RuntimeError("benchmark: sends lost or reordered")
    return {"send_err": [a - r for a, r in zip(act, req, strict=True)],
            "write_dur": [e - a for a, e in zip(act, ret, strict=True)],
            "deliv_err": [t - r for (_, t), r in zip(lis.out, req, strict=True)],
            "latency": latencies, "policy": res["policy"]}


def dds_figures(blocks: int = 100, goals: int = 200, stress: int = 0,
                realtime: bool = True) -> Table:
    """Measure the figures for roscert and the plain-DDS peers on loopback (installs the loopback
    Cyclone configuration when ``CYCLONEDDS_URI`` is unset; uses ``ROS_DOMAIN_ID`` or a
    benchmark-specific domain), with ``stress`` CPU-burning processes running throughout and the
    node's schedulers ``SCHED_FIFO`` when ``realtime`` and permitted. Values in milliseconds;
    the notes give the conditions and the load."""
    ensure_loopback_env()
    os.environ.setdefault(DOMAIN_ENV, str(200 + os.getpid() % 30))
    before = load_text()
    with CpuStress(stress):
        ours = _measure("roscert", blocks, goals, realtime)
        peer = _measure("peer", blocks, goals, realtime)
    after = load_text()
    rows: list[Row] = []
    n = blocks * BLOCK
    for key, label, peer_name in (
            ("send_err", f"delay error at send ({n} sends)", "chained sleep, plain DDS"),
            ("write_dur", f"write call duration ({n} sends)", "plain DDS write"),
            ("deliv_err", f"delay error delivered ({n} sends)", "chained sleep, plain DDS"),
            ("latency", f"goal -> first cmd_vel ({goals} goals)", "2 plain DDS relays")):
        for q, qname in ((0.5, "p50"), (0.99, "p99"), (1.0, "max")):
            if key == "latency" and qname == "max":
                continue
            rows.append(Row(f"{label} {qname}", "ms", _pct(ours[key], q) / 1e6,
                            _pct(peer[key], q) / 1e6, peer_name))
    notes = [f"node scheduler {ours['policy']}, stress {stress} processes; {before} before, "
             f"{after} after"]
    return Table("ROS 2 wire (Cyclone DDS loopback) vs plain DDS peers", rows, notes)


def print_table(table: Table, out: Any = sys.stdout) -> None:
    rows = table.rows
    w = max(len(r.figure) for r in rows)
    pw = max(len(r.peer_name) for r in rows)
    for note in table.notes:
        out.write(note + "\n")
    out.write(f"{'figure':<{w}}  {'roscert':>9}  {'peer':>9}  {'ratio':>6}  {'peer is':<{pw}}\n")
    for r in rows:
        ratio = r.ratio
        out.write(f"{r.figure:<{w}}  {r.roscert:>7.3f}ms  {r.peer or 0.0:>7.3f}ms  "
                  f"{'—' if ratio is None else f'{ratio:.2f}':>6}  {r.peer_name:<{pw}}\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("--blocks", type=int, default=100, help="input blocks of 10 delayed sends")
    ap.add_argument("--goals", type=int, default=200, help="goals for the latency figure")
    ap.add_argument("--stress", type=int, default=0, metavar="N",
                    help="run N CPU-burning processes throughout")
    ap.add_argument("--no-realtime", action="store_true",
                    help="keep the node's scheduler threads SCHED_OTHER")
    ap.add_argument("--child", choices=("roscert", "peer"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        res = (_child_roscert(not args.no_realtime) if args.child == "roscert"
               else _child_peer())
        sys.stdout.write(json.dumps(res) + "\n")
        return 0
    if args.blocks * BLOCK < 1000:
        ap.error("--blocks must give at least 1,000 delayed sends (>= 100)")
    t0 = time.monotonic()
    table = dds_figures(args.blocks, args.goals, args.stress, not args.no_realtime)
    print(f"ROS 2 wire (Cyclone DDS {_cyclone_version()}, loopback), "
          f"{time.monotonic() - t0:.1f} s; ratio = roscert / peer")
    print_table(table)
    return 0


def _cyclone_version() -> str:
    from importlib.metadata import version

    return version("cyclonedds")


if __name__ == "__main__":
    sys.exit(main())
