"""ROS 2 back end timing (rclpy, Fast DDS, this machine only): run ``python benchmarks/ros2.py
[--goals N] [--monitor-events N]``. It needs the ROS 2 Python (``roscert[ros2]``, its own venv):
when rclpy is not importable here it runs itself again with ``ROSCERT_ROS2_PYTHON`` (or
``.venv-ros2/bin/python``).

Figures, measured in one run in one process, each on a ROS 2 domain of its own choosing
(``ROS_DOMAIN_ID``, default 0 + the process id mod 100 + 100) with localhost discovery:

1. goal → first ``/cmd_vel`` Twist, p50/p99: roscert's controller (a ``NodeRunner`` on
   :class:`~roscert.ros._ros2.Ros2Transport`) publishing its command, the driver adapter turning
   it into a Twist, a subscriber in this process timing its arrival — the same three hops
   (goal, command, Twist) as ``benchmarks/ros.py``'s ROS 1 figure;
2. the peer: a raw rclpy relay with the same hops — plain nodes, a subscription callback that
   publishes a Vector3, a second that publishes a Twist, default QoS — timed the same way;
3. one raw rclpy hop (publish → callback), the middleware's floor;
4. runtime-monitor overhead per event (``benchmarks/ros.py``'s ``monitor_overhead``).

``tune_for_timing()`` is applied first (``--no-tune`` skips it), as ``roscert run`` does.
Goals are sent one at a time (the next after the previous Twist arrived, then 5 ms), so each
figure is a latency, not a queueing time.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _reexec_with_ros2_python() -> None:
    try:
        import rclpy  # noqa: F401
        return
    except ImportError:
        pass
    exe = os.environ.get("ROSCERT_ROS2_PYTHON") or str(ROOT / ".venv-ros2" / "bin" / "python")
    if not Path(exe).exists() or os.environ.get("_ROSCERT_BENCH_REEXEC"):
        sys.exit(f"benchmarks/ros2.py: rclpy is not importable and there is no ROS 2 Python at "
                 f"{exe} (run scripts/test once, or set ROSCERT_ROS2_PYTHON)")
    env = dict(os.environ, _ROSCERT_BENCH_REEXEC="1",
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), str(ROOT / "benchmarks")]))
    os.execve(exe, [exe, __file__, *sys.argv[1:]], env)


def roscert_goal_to_cmd_vel(n: int) -> list[float]:
    from ros import goal_to_cmd_vel
    from roscert.ros._ros2 import Ros2Transport

    tr = Ros2Transport("roscert_bench")
    try:
        return goal_to_cmd_vel(tr, n, "r2", realtime=True)
    finally:
        tr.close()


class _RawNode:
    """A plain rclpy node in a context of its own, spun by one executor thread (as roscert's
    transport is)."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = Node(name, context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop and self.ctx.ok():
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop = True
        self.thread.join(2)
        self.ex.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


def _timed(pub: Any, msg: Any, got: list[int], arrived: threading.Event, n: int,
           ready: Any) -> list[float]:
    """Publish ``msg`` ``n`` times, one at a time, timing the arrival the last callback
    records in ``got`` (waiting on ``arrived``, as ``benchmarks/ros.py`` waits)."""
    deadline = time.monotonic() + 10
    while not ready() and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    lat = []
    for _ in range(n):
        k = len(got)
        arrived.clear()
        t0 = time.monotonic_ns()
        pub.publish(msg)
        arrived.wait(1.0)
        if len(got) > k:
            lat.append((got[k] - t0) / 1e3)
        time.sleep(0.005)
    return lat


def raw_relay(n: int, hops: int) -> list[float]:
    """A goal (``PoseStamped``) → relay → Vector3 → relay → Twist chain of plain rclpy
    callbacks (``hops`` = 3), or one publish → callback hop (``hops`` = 1)."""
    from geometry_msgs.msg import PoseStamped, Twist, Vector3

    raw = _RawNode("raw_relay")
    node = raw.node
    got: list[int] = []
    arrived = threading.Event()

    def on_out(_m: Any) -> None:
        got.append(time.monotonic_ns())
        arrived.set()

    try:
        if hops == 1:
            node.create_subscription(Twist, "raw_hop", on_out, 10)
            pub = node.create_publisher(Twist, "raw_hop", 10)
            msg: Any = Twist()
        else:
            vel = node.create_publisher(Vector3, "raw_vel", 10)
            twist = node.create_publisher(Twist, "raw_cmd_vel", 10)

            def on_goal(m: PoseStamped) -> None:
                vel.publish(Vector3(x=m.pose.position.x, y=m.pose.position.y))

            def on_vel(m: Vector3) -> None:
                t = Twist()
                t.linear.x, t.angular.z = m.x, m.y
                twist.publish(t)

            node.create_subscription(PoseStamped, "raw_goal", on_goal, 10)
            node.create_subscription(Vector3, "raw_vel", on_vel, 10)
            node.create_subscription(Twist, "raw_cmd_vel", on_out, 10)
            pub = node.create_publisher(PoseStamped, "raw_goal", 10)
            msg = PoseStamped()
            msg.header.frame_id = "map"
            msg.pose.position.x = 1.0
        return _timed(pub, msg, got, arrived, n, lambda: pub.get_subscription_count() >= 1)
    finally:
        raw.close()


def pct(xs: list[float], p: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(p / 100 * len(s)))] if s else float("nan")


def main() -> int:
    # the options first: --help (and run_all's flag check) answers without the ROS 2 Python
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--goals", type=int, default=200, help="goals sent (default 200)")
    ap.add_argument("--monitor-events", type=int, default=20000,
                    help="events fed to the monitor (default 20000)")
    ap.add_argument("--no-tune", action="store_true",
                    help="keep Python's 5 ms GIL switch interval (no tune_for_timing())")
    args = ap.parse_args()
    _reexec_with_ros2_python()
    os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
    from roscert.ros._ros2 import ensure_localhost_env

    ensure_localhost_env()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _load import load_text
    from ros import monitor_overhead

    if not args.no_tune:
        # what `roscert run` does after set-up (0.5 ms GIL switch interval, gc.freeze()); the
        # relay runs in the same process, so under the same setting
        from roscert.ros import tune_for_timing

        tune_for_timing()
    before = load_text()
    ours = roscert_goal_to_cmd_vel(args.goals)
    relay = raw_relay(args.goals, hops=3)
    hop = raw_relay(args.goals, hops=1)
    mon = monitor_overhead(args.monitor_events)
    after = load_text()
    print(f"# ROS 2 (rclpy {_version('ros-rclpy')}, rmw_fastrtps_cpp), domain "
          f"{os.environ['ROS_DOMAIN_ID']}, {os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}, "
          f"switch interval {sys.getswitchinterval() * 1e3:g} ms; "
          f"load before {before}, after {after}")
    print(f"{'figure (µs)':58} {'roscert':>10} {'peer':>10} {'ratio':>7}")
    for p in (50, 99):
        print(f"{f'goal -> /cmd_vel p{p} vs raw rclpy 3-hop relay':58} {pct(ours, p):>10.1f} "
              f"{pct(relay, p):>10.1f} {pct(ours, p) / pct(relay, p):>7.2f}")
    print(f"{'raw rclpy one hop p50 (the middleware floor)':58} {pct(hop, 50):>10.1f}")
    print(f"{'runtime monitor per event (target 50)':58} {mon:>10.1f} {50.0:>10.1f} "
          f"{mon / 50:>7.2f}")
    print(f"# samples: roscert {len(ours)}/{args.goals}, relay {len(relay)}/{args.goals}, "
          f"hop {len(hop)}/{args.goals}")
    return 0 if ours and relay else 1


def _version(dist: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
