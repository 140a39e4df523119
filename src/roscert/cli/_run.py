"""``roscert run EXAMPLE --ros1|--dds [--sim-robot] [--record FILE] [--trace FILE] [--no-tune]``: run
a certified controller live on ROS 1 (a running ``roscore`` at ``ROS_MASTER_URI``) or on the ROS 2
wire (``--dds``: Cyclone DDS on loopback, ``ROS_DOMAIN_ID``), all nodes in this process. After
set-up it applies ``roscert.ros.tune_for_timing()`` (process-wide; ``--no-tune`` skips it).

Then drive it from any ROS tool, e.g.::

    rostopic pub -1 /move_base_simple/goal geometry_msgs/PoseStamped \\
        '{header: {frame_id: map}, pose: {position: {x: 1.0, y: 1.0}, orientation: {w: 1.0}}}'

or, with ``--dds``, from a ROS 2 node or ``roscert dds pub``::

    roscert dds pub /move_base_simple/goal geometry_msgs/PoseStamped \\
        '{"header": {"frame_id": "map"}, "pose": {"position": {"x": 1.0, "y": 1.0}}}'
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction
from typing import Any

from roscert._checks import parse_rational
from roscert.errors import InputError

MAX_DURATION = 10**6
"""Longest ``--duration`` in seconds (about 11 days; 0 runs until Ctrl-C)."""
MAX_RATE = Fraction(1000)
"""Highest driver keep-alive ``--rate`` (Hz); the loop itself polls every 50 ms."""
MAX_CALIBRATION = Fraction(10)
"""Largest driver velocity factor ``--calibration`` (a calibration, not a different robot)."""


def register(sub: Any) -> None:
    p = sub.add_parser("run", help="run an example's controller live on ROS 1 or ROS 2 (DDS)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("example", choices=["icreate"], help="the example CPS")
    backend = p.add_mutually_exclusive_group(required=True)
    backend.add_argument("--ros1", action="store_true",
                         help="use ROS 1 (rospy) against ROS_MASTER_URI")
    backend.add_argument("--dds", action="store_true",
                         help="use the ROS 2 wire: Cyclone DDS on loopback only "
                              "(CYCLONEDDS_URI, ROS_DOMAIN_ID; see docs/ros-mapping.md)")
    p.add_argument("--sim-robot", action="store_true",
                   help="also run a simulated robot (/cmd_vel in, /odom out)")
    p.add_argument("--plant", default="nominal", help="simulated robot's plant (nominal, random)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random plant")
    p.add_argument("--params", metavar="FILE.toml",
                   help="the example's parameters (TOML, as `roscert params icreate` prints "
                        "them); run with the certificate's parameters to check-trace the run")
    p.add_argument("--record", metavar="FILE",
                   help="bag: *.bag, *.mcap, or a rosbag2 directory (with the trace on "
                        "/roscert/trace, so `roscert check-trace FILE` can read it)")
    p.add_argument("--trace", metavar="FILE",
                   help="stream the roscert trace to FILE as JSON Lines, and the odometry beside "
                        "it (FILE.odom.jsonl), crash-safely as the run goes")
    p.add_argument("--duration", type=float, default=0.0,
                   help=f"stop after this many seconds, 0..{MAX_DURATION} (0: run until Ctrl-C)")
    p.add_argument("--rate", default="10",
                   help=f"driver keep-alive rate, Hz (rational, 0 < rate <= {MAX_RATE})")
    p.add_argument("--calibration", default="1",
                   help=f"driver velocity factor (rational, 0 < factor <= {MAX_CALIBRATION})")
    p.add_argument("--odom-box", metavar="XLO,XHI,YLO,YHI",
                   help="odometry envelope for the runtime monitor (metres)")
    p.add_argument("--no-tune", action="store_true",
                   help="skip roscert.ros.tune_for_timing() (0.5 ms GIL switch interval, "
                        "gc.freeze()) after setup; see docs/ros-mapping.md, timing section")
    p.set_defaults(func=_run)


def _q(text: str, name: str, high: Fraction | None = None) -> Fraction:
    """``text`` as an exact rational; with ``high``, one in ``(0, high]``."""
    q = parse_rational(text, name, "a rational, e.g. 10, 21/20, 1.05")
    if high is not None and not 0 < q <= high:
        raise InputError(f"{name} = {text} is out of range", field=name,
                         allowed=f"a rational 0 < {name} <= {high}")
    return q


def _odom_box(text: str) -> Any:
    from roscert.agents import QInterval
    from roscert.ros import OdomBox

    parts = text.split(",")
    if len(parts) != 4:
        raise InputError("--odom-box needs 4 numbers", field="--odom-box",
                         allowed="XLO,XHI,YLO,YHI")
    xs = [_q(v, "--odom-box") for v in parts]
    if xs[0] > xs[1] or xs[2] > xs[3]:
        raise InputError(f"--odom-box {text} is empty", field="--odom-box",
                         allowed="XLO <= XHI and YLO <= YHI (metres)")
    return OdomBox(QInterval(xs[0], xs[1]), QInterval(xs[2], xs[3]))


def _ros1_transport() -> Any:
    from roscert.ros import Ros1Transport

    # a malformed ROS_MASTER_URI or no master listening: an InputError from Ros1Transport, at once
    return Ros1Transport("roscert_run")


def _icreate(params_file: str | None) -> Any:
    """The iCreate example's live pieces from :mod:`roscert.robots.icreate`'s public API."""
    import roscert.robots.icreate as ic

    factory = getattr(ic, "ros_example", None)
    if factory is None:
        raise InputError("roscert.robots.icreate does not provide ros_example() yet",
                         field="example", allowed="an example exposing ros_example() -> RosExample")
    return factory(ic.load_params(params_file) if params_file else None)


def _run(args: argparse.Namespace) -> int:
    import math

    import roscert.ros
    from roscert._io import check_output_path
    from roscert.cli._args import check_seed
    from roscert.ros import LiveLoop, MonitorBounds
    from roscert.ros._bag import RecordingTransport
    from roscert.sim import make_plant

    # Every input is checked before connecting: a bad one fails at once, not after the run.
    if not (math.isfinite(args.duration) and 0 <= args.duration <= MAX_DURATION):
        raise InputError(f"--duration = {args.duration} is out of range", field="--duration",
                         allowed=f"seconds 0..{MAX_DURATION} (0: until Ctrl-C)")
    check_seed(args.seed)
    rate, calibration = _q(args.rate, "--rate", MAX_RATE), _q(args.calibration, "--calibration",
                                                               MAX_CALIBRATION)
    box = _odom_box(args.odom_box) if args.odom_box else None
    plant = make_plant(args.plant, seed=args.seed) if args.sim_robot else None
    if args.trace:
        check_output_path(args.trace, "--trace")
    if args.record:
        check_output_path(args.record, "--record", must_not_exist=True)
    ex = _icreate(args.params)
    dds: Any = None
    transport: Any
    if args.dds:
        from roscert.ros._dds import connect

        transport = dds = connect("roscert_run")
    else:
        transport = _ros1_transport()
    if args.record:
        transport = RecordingTransport(transport)
    loop = LiveLoop(transport, ex.agent, target_topic=ex.target_topic,
                    velocity_topic=ex.velocity_topic,
                    actuator=ex.actuator if args.sim_robot else None, plant=plant,
                    bounds=MonitorBounds(delivery=ex.delivery, odometry=box),
                    rate_hz=rate, calibration=calibration, trace_file=args.trace)
    if not args.no_tune:
        # after setup: gc.freeze() then covers every start-up object (nodes, subscriptions)
        roscert.ros.tune_for_timing()
    print("roscert: running; publish a goal on /move_base_simple/goal", flush=True)
    t_end = time.monotonic() + args.duration if args.duration > 0 else None
    try:
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.05)
            loop.poll()
    except KeyboardInterrupt:
        pass
    finally:
        loop.close()
        if dds is not None:
            dds.close()  # deleting the writers waits for the final zero Twist to be acknowledged
    trace = loop.trace()  # read back from the file the loop streamed it to
    if args.trace:
        from roscert.loe import write_jsonl

        # the streamed file (and its odometry beside it) survive a crash; a finished run's trace
        # is rewritten in time order, atomically
        write_jsonl(trace, args.trace)
    if args.record:
        from roscert.ros import trace_bag_messages, wall_epoch_ns, write_bag

        n = write_bag(args.record, [*transport.messages,
                                    *trace_bag_messages(trace, wall_epoch_ns(loop.clock))])
        print(f"roscert: {n} messages recorded to {args.record}")
    v = loop.verdict()
    print(f"roscert: {len(trace)} events; monitor: "
          f"{'assumptions held' if v.valid else 'CERTIFICATE VOID: ' + str(v.first)}")
    if loop.last_odometry is not None:
        s = loop.last_odometry[1]
        print(f"roscert: final odometry x = {float(s.x):.4f} m, y = {float(s.y):.4f} m")
    return 0 if v.valid else 1
