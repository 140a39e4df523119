"""Soak: the iCreate controller in a live loop for N minutes, a new target every second.

    python benchmarks/soak.py [--minutes 10] [--seed 0] [--transport memory|ros1|dds]

The whole live stack of ``roscert run icreate`` — :class:`~roscert.ros.LiveLoop` with the
controller of :mod:`roscert.robots.icreate` on a :class:`~roscert.ros.NodeRunner`, the Twist
keep-alive :class:`~roscert.ros.DriverAdapter`, a :class:`~roscert.ros.SimRobot` (nominal plant,
odometry at 20 Hz), the :class:`~roscert.ros.RuntimeMonitor` and a crash-safe
:class:`~roscert.loe.JsonlTraceWriter` — by default on the in-process
:class:`~roscert.ros.MemoryTransport` (no roscore: roscert's own threads, memory and timers, not
rospy's); ``--transport ros1`` runs it on :class:`~roscert.ros.Ros1Transport` against a ``roscore``
this script starts on a free loopback port (``benchmarks/ros.py``'s ``start_roscore``; an answering
``ROS_MASTER_URI`` is used instead) and ``--transport dds`` on the Cyclone DDS loopback transport
(``roscert.ros._dds.connect``; ``ROS_DOMAIN_ID`` or a soak-specific domain), each built as
``roscert run icreate --ros1|--dds --sim-robot`` builds it. There the goals come from a second
transport object (for DDS a second participant), published over the wire as an outside node
would. The trace and the odometry are streamed to
disk as ``roscert run --trace`` does, and ``tune_for_timing()`` applied after set-up as ``roscert
run`` does (``--no-tune`` skips it). Parameters are the defaults with faster
motions (``rotspeed`` 4 rad/s, ``linspeed`` 1 m/s, ``delay`` 1/5 s, ``reacTime`` 1/20 s) so each
target's block of four commands ends within the second; targets are random, within 0.3 m and
±80° of straight ahead.

Reports RSS (start, after the first minute, end; growth per hour after warm-up) and the number
of per-event objects the loop retains, the send-time error ``actual − due`` of every controller
send against ``sendTimeAcc`` (a missed deadline is an error beyond it), what may have delayed the
late ones (garbage-collector pauses measured with ``gc.callbacks``, the scheduler thread's policy),
the monitor's verdict and the files on disk. The peer is ``threading.Timer`` armed for the same due
times in the same run (what a plain Python node would use).
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import random
import resource
import statistics
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

Q = Fraction


def rss_mb() -> float:
    with open(f"/proc/{os.getpid()}/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


TRANSPORTS = ("memory", "ros1", "dds")


def open_transports(kind: str) -> tuple[Any, Any, str, Callable[[], None]]:
    """``(loop transport, goal sender, description, stop)`` for ``--transport kind``; ``stop()``
    closes both after the loop's ``close()`` (and stops the roscore this started)."""
    if kind == "memory":
        from roscert.ros import MemoryTransport

        tr = MemoryTransport("/soak")
        return tr, tr, "in-process MemoryTransport", lambda: None
    if kind == "ros1":
        from ros import start_roscore  # benchmarks/ros.py's: free loopback port, ROS_* exported
        from roscert.ros import Ros1Transport

        core = start_roscore()
        try:
            tr = Ros1Transport("roscert_soak")  # as roscert run --ros1 builds it
            # rospy allows one node per process, so the sender is a second transport object on
            # it; its goals still cross TCPROS on loopback (rospy has no intra-process shortcut)
            sender = Ros1Transport("roscert_soak")
        except BaseException:
            if core is not None:
                core.stop()
            raise

        def stop_ros1() -> None:
            sender.close()
            tr.shutdown("soak done")
            if core is not None:
                core.stop()
        uri = os.environ["ROS_MASTER_URI"]
        return tr, sender, f"Ros1Transport, roscore at {uri}" + (
            "" if core is not None else " (already running)"), stop_ros1
    from roscert.ros._dds import DOMAIN_ENV, connect

    os.environ.setdefault(DOMAIN_ENV, str(200 + os.getpid() % 30))  # as benchmarks/ros_dds.py
    tr = connect("roscert_soak")  # as roscert run --dds builds it
    sender = connect("roscert_soak_goal")  # a second participant: an outside node's goals

    def stop_dds() -> None:
        tr.close()  # deleting the writers waits for the final zero Twist to be acknowledged
        sender.close()
    return tr, sender, f"DdsTransport, Cyclone DDS loopback, domain {tr.domain_id}", stop_dds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="duration (default 10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-tune", action="store_true",
                    help="skip roscert.ros.tune_for_timing() (as roscert run --no-tune)")
    ap.add_argument("--transport", choices=TRANSPORTS, default="memory",
                    help="the loop's transport: in-process (default), ROS 1 on a roscore this "
                         "starts, or Cyclone DDS on loopback")
    args = ap.parse_args(argv)

    from roscert.agents import QInterval
    from roscert.geometry import Cart2D
    from roscert.loe import mk_imm_mesg, recover_jsonl
    from roscert.robots.icreate import DEFAULT_PARAMS, TARGETPOS, VELOCITY, controller, hw_agent
    from roscert.ros import (
        LiveLoop,
        MonitorBounds,
        bind,
        pose_stamped_cart2d,
        recover_odometry_jsonl,
        tune_for_timing,
    )
    from roscert.sim import make_plant

    params = DEFAULT_PARAMS.replace(rotspeed=Q(4), linspeed=Q(1), delay=Q(1, 5),
                                    reac_time=Q(1, 20))
    agent = controller(params)
    tr, sender, described, stop_transports = open_transports(args.transport)
    lo = max(Q(0), params.expected_deliv_delay - params.deliv_delay_var)
    bounds = MonitorBounds(delivery=QInterval(lo, params.expected_deliv_delay
                                              + params.deliv_delay_var))
    out = Path(tempfile.mkdtemp(prefix="roscert-soak-")) / "soak.jsonl"
    loop = LiveLoop(tr, agent, target_topic=TARGETPOS, velocity_topic=VELOCITY,
                    actuator=hw_agent(params), plant=make_plant("nominal"), bounds=bounds,
                    trace_file=out)
    goal = bind(TARGETPOS, "/move_base_simple/goal", pose_stamped_cart2d())
    sender.advertise(goal)
    if not sender.wait_for_subscribers(goal, 1, 10.0):
        raise SystemExit(f"soak: the controller did not subscribe to {goal.ros_name} in 10 s")
    tol = float(params.send_time_acc)
    tol_ns = round(params.send_time_acc * 10**9)

    # every send's error (the loop keeps only the last SENDS_KEPT records), and for a late one
    # the garbage-collector pauses that overlapped it
    errs: list[float] = []
    late: list[tuple[float, float]] = []  # (error s, GC pause overlapping it s)
    pauses: deque[tuple[int, int, int]] = deque(maxlen=4096)  # (start ns, end ns, generation)
    gc_stats = {"n": 0, "n2": 0, "total": 0, "max": 0, "max2": 0}
    gc_start = [0]

    def on_gc(phase: str, info: dict[str, int]) -> None:
        now = time.monotonic_ns()
        if phase == "start":
            gc_start[0] = now
            return
        d = now - gc_start[0]
        gen = info["generation"]
        pauses.append((gc_start[0], now, gen))
        gc_stats["n"] += 1
        gc_stats["total"] += d
        gc_stats["max"] = max(gc_stats["max"], d)
        if gen == 2:
            gc_stats["n2"] += 1
            gc_stats["max2"] = max(gc_stats["max2"], d)

    def on_send(rec: Any) -> None:
        e = rec.actual_ns - rec.requested_ns
        errs.append(e / 1e9)
        if abs(e) > tol_ns:
            lo = rec.requested_ns - loop.runner.scheduler.margin_ns - 1_000_000
            overlap = sum(min(b, rec.actual_ns) - max(a, lo) for a, b, _ in list(pauses)
                          if b > lo and a < rec.actual_ns)
            late.append((e / 1e9, overlap / 1e9))

    loop.runner.add_send_listener(on_send)
    if not args.no_tune:
        tune_for_timing()  # after set-up, as roscert run does
    gc.callbacks.append(on_gc)  # after tune_for_timing's own full collection

    # the peer: a threading.Timer armed for the same due times (relative to the publish)
    peer_err: list[float] = []

    rng = random.Random(args.seed)
    period = 1.0
    n_targets = int(args.minutes * 60 / period)
    rss0 = rss_mb()
    rss1 = None
    rss_half, t_half = rss0, time.monotonic()
    t0 = time.monotonic()
    print(f"soak: {args.minutes} min, {n_targets} targets, {described}, trace {out}", flush=True)
    pending_peer: list[threading.Timer] = []
    kept10 = 0
    for k in range(n_targets):
        ang = rng.uniform(-1.4, 1.4)
        r = rng.uniform(0.05, 0.3)
        tgt = Cart2D(Q(round(r * math.cos(ang) * 1000), 1000), Q(round(r * math.sin(ang) * 1000),
                                                                   1000))
        t_pub = time.monotonic_ns()
        sender.publish(goal, goal.to_ros(tgt))
        # peer: the same block's nominal due times relative to the publish instant
        _, outs = agent.handler.handle(None, mk_imm_mesg(TARGETPOS, tgt))
        acc = Q(0)
        for m in outs:
            acc += m.delay
            due = t_pub + round((params.proc_time + acc) * 10**9)

            def fire(due: int = due) -> None:
                peer_err.append((time.monotonic_ns() - due) / 1e9)
            tm = threading.Timer(max(0.0, (due - time.monotonic_ns()) / 1e9), fire)
            tm.start()
            pending_peer.append(tm)
        pending_peer = [t for t in pending_peer if t.is_alive()]
        next_t = t0 + (k + 1) * period
        while time.monotonic() < next_t:
            loop.poll()
            time.sleep(0.05)
        if k == int(60 / period) - 1:
            rss1 = rss_mb()
        if k == n_targets // 2 - 1:
            rss_half, t_half = rss_mb(), time.monotonic()
        if (k + 1) % 60 == 0:
            v = loop.verdict()
            print(f"  {k + 1:4d} targets  RSS {rss_mb():7.1f} MB  retained {loop.retained():5d}"
                  f"  sends {loop.runner.send_count}  late {len(late)}"
                  f"  monitor {'ok' if v.valid else 'VOID: ' + str(v.first)}", flush=True)
        if k == 9:
            kept10 = loop.retained()
    time.sleep(1.0)
    loop.poll()
    kept_end = loop.retained()
    loop.close()
    stop_transports()
    gc.callbacks.remove(on_gc)
    for t in pending_peer:
        t.join()
    rss2 = rss_mb()
    wall = time.monotonic() - t0
    v = loop.verdict()
    rec = recover_jsonl(out)
    odom = recover_odometry_jsonl(loop.odometry_file)

    def row(name: str, xs: list[float]) -> str:
        xs = sorted(xs)
        p99 = xs[min(len(xs) - 1, int(0.99 * len(xs)))] if xs else float("nan")
        miss = sum(1 for x in xs if abs(x) > tol)
        return (f"{name:<22} {len(xs):>7} {statistics.median(xs) * 1e3:>9.3f} {p99 * 1e3:>9.3f} "
                f"{max(xs) * 1e3:>9.3f} {miss:>8}")

    print()
    print(f"{'send-time error':<22} {'sends':>7} {'p50 ms':>9} {'p99 ms':>9} {'max ms':>9} "
          f"{'missed':>8}   (missed: |error| > sendTimeAcc = {tol * 1e3:.0f} ms)")
    print(row("roscert Scheduler", errs))
    print(row("threading.Timer (peer)", peer_err))
    if errs and peer_err:
        print(f"{'ratio peer/roscert p99':<22} "
              f"{sorted(peer_err)[int(0.99 * len(peer_err))] / max(1e-9, sorted(errs)[int(0.99 * len(errs))]):>27.1f}")
    half = (rss2 - rss_half) / max(1e-9, (time.monotonic() - t_half) / 3600)
    if wall > 120 and rss1:  # a growth rate over less than a minute after warm-up says nothing
        after1 = (f"after 1 min {rss1:.1f} MB, ", f"{(rss2 - rss1) / ((wall - 60) / 3600):+.1f} "
                  "MB/h after the first minute, ")
    else:
        after1 = ("", "")
    print()
    print(f"RSS start {rss0:.1f} MB, {after1[0]}half-way {rss_half:.1f} MB, end {rss2:.1f} MB "
          f"({after1[1]}{half:+.1f} MB/h over the second half); wall {wall:.0f} s")
    print(f"retained per-event objects (recorder, monitor, send records): {kept10} after 10 s, "
          f"{kept_end} at the end")
    print(f"trace: {rec.events} events on disk ({out.stat().st_size / 2**20:.2f} MB), "
          f"recorder {loop.recorder.recorded} events, torn tail {rec.torn_bytes} B; odometry: "
          f"{odom.samples} samples on disk "
          f"({loop.odometry_file.stat().st_size / 2**20:.2f} MB), {loop.odometry_count} received")
    print(f"scheduler thread {loop.runner.scheduler.policy}, margin "
          f"{loop.runner.scheduler.margin_ns / 1e6:.3f} ms; switch interval "
          f"{sys.getswitchinterval() * 1e3:g} ms; gc {'frozen' if gc.get_freeze_count() else 'not frozen'}"
          f" ({gc.get_freeze_count()} objects)")
    print(f"GC: {gc_stats['n']} collections, {gc_stats['total'] / 1e6:.0f} ms in all, longest "
          f"{gc_stats['max'] / 1e6:.3f} ms; {gc_stats['n2']} full, longest "
          f"{gc_stats['max2'] / 1e6:.3f} ms")
    for e, o in late:
        print(f"late send: {e * 1e3:+.3f} ms, GC pauses overlapping it {o * 1e3:.3f} ms")
    print(f"monitor: {'assumptions held' if v.valid else 'VOID: ' + str(v.first)}; "
          f"{v.checked_receives} receives, {v.checked_sends} sends, {v.checked_odometry} odometry "
          f"samples checked; driver twists sent {loop.driver.twists_sent}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
