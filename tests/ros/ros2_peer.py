"""An independent ROS 2 node for the tests (plain rclpy, nothing from roscert): it waits until the
goal topic has a subscriber, publishes the goals it is given, and listens to ``cmd_vel`` and
``odom``; at the end it prints one JSON object (what it saw) on stdout.

Run with the ROS 2 Python (``ROSCERT_ROS2_PYTHON``)::

    python ros2_peer.py --goal 0.2,0.2 [--goal nan,0] [--goal 1,1,base_link] [--frame map]
        [--topic /goal_pose] [--ns /robot1] [--cmd-vel cmd_vel] [--gap 0.5] [--listen 8]
        [--publish-odom SECONDS]

``--publish-odom S``: act as the robot's driver too — publish a still ``odom`` at 20 Hz until S
seconds after the goal topic matched, then stop (a robot that went away).

It listens ``--listen`` seconds after the last goal, or until SIGTERM (then it prints too).
"""

from __future__ import annotations

import argparse
import json
import signal
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Log
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--goal", action="append", default=[])
    ap.add_argument("--frame", default="map")
    ap.add_argument("--topic", default="/goal_pose")
    ap.add_argument("--ns", default="")
    ap.add_argument("--cmd-vel", default="cmd_vel")
    ap.add_argument("--odom", default="odom")
    ap.add_argument("--gap", type=float, default=0.5)
    ap.add_argument("--listen", type=float, default=8.0)
    ap.add_argument("--wait", type=float, default=60.0)
    ap.add_argument("--publish-odom", type=float, default=None)
    a = ap.parse_args()
    stop: list[int] = []
    signal.signal(signal.SIGTERM, lambda n, _f: stop.append(n))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # SIGTERM: print, then end
    node = Node("test_peer", namespace=a.ns or None)
    cmds: list[tuple[float, float, float]] = []
    odom: list[dict[str, object]] = []
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)

    def on_cmd(m: Twist) -> None:
        cmds.append((time.monotonic(), m.linear.x, m.angular.z))

    def on_odom(m: Odometry) -> None:
        odom.append({"t": time.monotonic(), "x": m.pose.pose.position.x,
                     "y": m.pose.pose.position.y, "cov": [float(c) for c in m.pose.covariance]})

    node.create_subscription(Twist, a.cmd_vel, on_cmd, qos)
    rosout: list[str] = []
    node.create_subscription(Log, "/rosout", lambda m: rosout.append(m.msg)
                             if m.level >= Log.WARN else None, qos)
    node.create_subscription(Odometry, a.odom, on_odom, qos)
    pub = node.create_publisher(PoseStamped, a.topic, qos)
    if a.publish_odom is not None:
        odom_pub = node.create_publisher(Odometry, a.odom, qos)
        odom_end = [time.monotonic() + a.wait]  # counted from the match on, below

        def tick() -> None:
            if time.monotonic() < odom_end[0]:
                m = Odometry()
                m.header.frame_id = "odom"
                m.pose.pose.orientation.w = 1.0
                odom_pub.publish(m)
        node.create_timer(0.05, tick)
    out: dict[str, object] = {"matched": False}
    nodes: set[str] = set()
    deadline = time.monotonic() + a.wait
    # a volatile subscriber gets only what is published after the match: wait for it
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    if pub.get_subscription_count() >= 1:
        out["matched"] = True
        if a.publish_odom is not None:
            odom_end[0] = time.monotonic() + a.publish_odom
        for k, g in enumerate(a.goal):
            if k:
                end = time.monotonic() + a.gap
                while time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.02)
            x_s, y_s, *frame = g.split(",")
            msg = PoseStamped()
            msg.header.frame_id = frame[0] if frame else a.frame
            x, y = float(x_s), float(y_s)
            msg.pose.position.x, msg.pose.position.y = x, y
            msg.pose.orientation.w = 1.0
            pub.publish(msg)
        end = time.monotonic() + a.listen
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            # the graph while the runner is up (it may have left by the end)
            nodes.update(f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces())
            if stop:
                break
    out.update(nodes=sorted(nodes), rosout=rosout, cmds=len(cmds), moved=any(c[1] != 0 or c[2] != 0 for c in cmds),
               last_cmd=list(cmds[-1][1:]) if cmds else None, odom=len(odom),
               last_odom=odom[-1] if odom else None,
               max_speed=max((abs(c[1]) for c in cmds), default=0.0))
    print(json.dumps(out, allow_nan=True))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
