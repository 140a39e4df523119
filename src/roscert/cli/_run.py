"""``roscert run EXAMPLE --ros2|--ros1|--dds [--sim-robot] [--cert CERT.json] [--record FILE]
[--trace FILE] [--ros-args …]``: run a certified controller live, all its nodes in this process —
on ROS 2 (``--ros2``: an rclpy node; ``ROS_DOMAIN_ID``; on this machine only unless
``ROS_AUTOMATIC_DISCOVERY_RANGE`` or a Fast DDS profile says otherwise), on ROS 1 (``--ros1``: a
running ``roscore`` at ``ROS_MASTER_URI``) or on the hand-made Cyclone DDS wire (``--dds``; it does
not exchange nav_msgs/Odometry with rclpy nodes, see docs/ros-mapping.md).

Goals come on ``/goal_pose`` (RViz2's "2D Goal Pose") and ``/move_base_simple/goal``, e.g.::

    ros2 topic pub -1 /goal_pose geometry_msgs/msg/PoseStamped \\
        '{header: {frame_id: map}, pose: {position: {x: 1.0, y: 1.0}}}'

A goal that does not convert (NaN, inf, a frame other than map/odom), that the certificate does
not cover (a target certificate: its target; a region certificate: its region, outside
min_radius and its excluded sub-boxes), or that arrives while the program for the previous one runs (``--goal-policy
reject``; ``preempt`` stops the robot and starts the program for the new goal) is rejected in one
line; the controller stays alive. With ``--cert`` one goal is run — the certificate covers one goal
from the start pose — and the run ends by itself once the robot is at rest.

SIGINT, SIGTERM, SIGHUP, an internal error or a lost peer (the ROS master, the robot's odometry)
all end the run the same way: zero velocity first, then the trace and bag are written and the
temporary files removed. The run ends in one line (goal reached or not, the monitor's verdict, the
number of events). Exit status: 0 goal reached (with --cert: the final pose in the certificate's
rest box, or for a region certificate within its distance bound of the goal) and the assumptions
held; 1 certificate void (an assumption broke); 3 goal not reached
(none run, cut short, or outside the rest box); 69 a peer was lost; 70 internal error; 128+N ended
by signal N (SIGINT 130, SIGTERM 143, SIGHUP 129) with the goal not reached.

ROS 2 parameters (``--ros-args -p NAME:=VALUE``): ``cert`` (the certificate file, as --cert) and
``goal_policy`` (reject, preempt).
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
MAX_TIMEOUT = Fraction(60)
"""Longest ``--watchdog`` (s): a watchdog that waits longer is not a safety stop."""

EXIT_OK = 0
EXIT_VOID = 1
EXIT_NOT_REACHED = 3
EXIT_PEER_LOST = 69   # sysexits EX_UNAVAILABLE
EXIT_INTERNAL = 70    # sysexits EX_SOFTWARE
MASTER_PROBE_PERIOD = 1.0
"""Seconds between two ROS master liveness probes of a ``--ros1`` run."""
SETTLE = Fraction(1, 4)
"""Seconds after the rest instant a ``--cert`` run waits for odometry before it ends."""


def register(sub: Any) -> None:
    p = sub.add_parser("run", help="run an example's controller live on ROS 2, ROS 1 or the "
                                   "Cyclone DDS wire",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("example", choices=["icreate"], help="the example CPS")
    backend = p.add_mutually_exclusive_group(required=True)
    backend.add_argument("--ros2", action="store_true",
                         help="a ROS 2 node (rclpy from PyPI, roscert[ros2]); ROS_DOMAIN_ID")
    backend.add_argument("--ros1", action="store_true",
                         help="use ROS 1 (rospy) against ROS_MASTER_URI")
    backend.add_argument("--dds", action="store_true",
                         help="the hand-made ROS 2 wire: Cyclone DDS on loopback only "
                              "(CYCLONEDDS_URI, ROS_DOMAIN_ID; no /odom to rclpy nodes, see "
                              "docs/ros-mapping.md)")
    p.add_argument("--sim-robot", action="store_true",
                   help="also run a simulated robot (/cmd_vel in, /odom out)")
    p.add_argument("--plant", default="nominal", help="simulated robot's plant (nominal, random)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random plant")
    p.add_argument("--params", metavar="FILE.toml",
                   help="the example's parameters (TOML, as `roscert params icreate` prints "
                        "them); run with the certificate's parameters to check-trace the run")
    p.add_argument("--cert", metavar="CERT.json",
                   help="run under this certificate (roscert certify icreate --target X,Y "
                        "--json, or --region …): its parameters, only goals it covers accepted, "
                        "/odom covariance from its claim, goal reached = final pose as claimed")
    p.add_argument("--goal-policy", choices=["reject", "preempt"], default=None,
                   help="a goal while the previous program runs: reject it (default) or "
                        "preempt (stop, then run the program for the new goal)")
    p.add_argument("--record", metavar="FILE",
                   help="bag: *.bag, *.mcap, or a rosbag2 directory (with the trace on "
                        "/roscert/trace, so `roscert check-trace FILE` can read it)")
    p.add_argument("--trace", metavar="FILE",
                   help="stream the roscert trace to FILE as JSON Lines, and the odometry beside "
                        "it (FILE.odom.jsonl), crash-safely as the run goes")
    p.add_argument("--duration", type=float, default=0.0,
                   help=f"stop after this many seconds, 0..{MAX_DURATION} (0: run until Ctrl-C, "
                        "or with --cert until the goal is done)")
    p.add_argument("--rate", default="10",
                   help=f"driver keep-alive rate, Hz (rational, 0 < rate <= {MAX_RATE})")
    p.add_argument("--calibration", default="1",
                   help=f"driver velocity factor (rational, 0 < factor <= {MAX_CALIBRATION})")
    p.add_argument("--watchdog", default="1/2", metavar="S",
                   help="stop the robot when the controller (no command, no heartbeat) or the "
                        "robot (no /odom, from the first goal on) is silent for more than S "
                        f"seconds (rational, 0 < S <= {MAX_TIMEOUT}; default 1/2)")
    p.add_argument("--odom-box", metavar="XLO,XHI,YLO,YHI",
                   help="odometry envelope for the runtime monitor (metres)")
    p.add_argument("--no-tune", action="store_true",
                   help="skip roscert.ros.tune_for_timing() (0.5 ms GIL switch interval, "
                        "gc.freeze()) after setup; see docs/ros-mapping.md, timing section")
    p.add_argument("--ros-args", nargs=argparse.REMAINDER, dest="ros_args", default=None,
                   metavar="ARG",
                   help="--ros2: the standard ROS 2 arguments, last on the line: -r __node:=NAME, "
                        "-r __ns:=/NS, -r cmd_vel:=TOPIC, -p cert:=FILE, -p goal_policy:=preempt")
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


def _icreate(params: Any) -> Any:
    """The iCreate example's live pieces from :mod:`roscert.robots.icreate`'s public API."""
    import roscert.robots.icreate as ic

    factory = getattr(ic, "ros_example", None)
    if factory is None:
        raise InputError("roscert.robots.icreate does not provide ros_example() yet",
                         field="example", allowed="an example exposing ros_example() -> RosExample")
    return factory(params)


class RunCertificate:
    """What a live run takes from an iCreate certificate — a target certificate
    (``roscert.icreate-certificate/1``) or a region certificate
    (``roscert.icreate-region-certificate/1``): its parameters, which goals it covers
    (:meth:`goal_check`), the claim at rest (:meth:`reached`) and the ``/odom`` covariance.
    Refused with an :class:`InputError` when the installed program or the certificate's
    parameters differ from what it was made for (the ``programHash`` check of check-trace)."""

    def __init__(self, path: str) -> None:
        import json

        from roscert._io import read_input_text
        from roscert.geometry import Cart2D
        from roscert.robots.icreate import params_from_json
        from roscert.robots.icreate._certify import SCHEMA, params_sha256, program_sha256
        from roscert.robots.icreate._check_run import _box, _program_check, _rat
        from roscert.robots.icreate._region import SCHEMA as REGION_SCHEMA

        allowed = f"a {SCHEMA} or {REGION_SCHEMA} certificate JSON file"
        try:
            data = json.loads(read_input_text(path, field="--cert", allowed=allowed))
        except (ValueError, RecursionError) as exc:
            raise InputError(f"{path}: not JSON ({exc})", field="--cert",
                             allowed=allowed) from None
        schema = data.get("schema") if isinstance(data, dict) else type(data).__name__
        if schema not in (SCHEMA, REGION_SCHEMA):
            raise InputError(f"{path}: certificate schema {schema!r} is not supported",
                             field="schema", allowed=f"{SCHEMA}, {REGION_SCHEMA}")
        self.path = path
        self.data = data
        self.params = params_from_json(data.get("params", {}))
        self.region = schema == REGION_SCHEMA
        if self.region:
            bad = []
            if data.get("program_sha256") != program_sha256():
                bad.append("installed program sha256 differs from the certificate's: the "
                           "certificate is for another program")
            if data.get("params_sha256") != params_sha256(self.params):
                bad.append("the certificate's params do not hash to its params_sha256")
            if data.get("label") != "proved":
                bad.append(f"the certificate's label is {data.get('label')!r}, not 'proved'")
            reg = data.get("region", {})
            self.xs = (_rat(reg.get("x", [None])[0], "region.x"),
                       _rat(reg.get("x", [None, None])[1], "region.x"))
            self.ys = (_rat(reg.get("y", [None])[0], "region.y"),
                       _rat(reg.get("y", [None, None])[1], "region.y"))
            self.min_radius = _rat(data.get("min_radius"), "min_radius")
            self.distance = _rat((data.get("distance_m") or {}).get("exact"), "distance_m.exact")
            # goals in an excluded or a failed sub-box are not covered (closed boxes: a goal
            # on an edge is refused, the safe side)
            self.holes = [((_rat(b["x"][0], "excluded.x"), _rat(b["x"][1], "excluded.x")),
                           (_rat(b["y"][0], "excluded.y"), _rat(b["y"][1], "excluded.y")))
                          for b in [*(data.get("excluded") or {}).get("boxes", []),
                                    *(data.get("failures") or [])]]
            self.what = (f"a goal in the certified region x [{self.xs[0]}, {self.xs[1]}], "
                         f"y [{self.ys[0]}, {self.ys[1]}] m, |goal| >= {self.min_radius} m")
            self.claim = (f"within {float(self.distance):.4f} m of the goal (the region "
                          "certificate's bound at rest)")
        else:
            tgt = data.get("target")
            if not isinstance(tgt, list) or len(tgt) != 2:
                raise InputError(f"{path}: certificate target must be [x, y]", field="target",
                                 allowed="two rationals")
            self.target = Cart2D(_rat(tgt[0], "target"), _rat(tgt[1], "target"))
            self.box = _box(data)
            bad = [f.reason for f in _program_check(data, self.params, self.target).findings]
            self.what = f"the certified target ({self.target.x}, {self.target.y})"
            self.claim = "in the certificate's rest box"
        if bad:
            raise InputError(f"{path}: {bad[0]}", field="--cert",
                             allowed="a proved certificate made for the installed program")

    def goal_check(self, goal: Any) -> str | None:
        """``None`` for a goal the certificate covers, else why the goal is refused."""
        at = f"goal ({float(goal.x):g}, {float(goal.y):g})"
        if not self.region:
            if goal == self.target:
                return None
            return (f"{at} is not the certificate's target ({float(self.target.x):g}, "
                    f"{float(self.target.y):g})")
        if not (self.xs[0] <= goal.x <= self.xs[1] and self.ys[0] <= goal.y <= self.ys[1]):
            return (f"{at} is outside the certificate's region x [{float(self.xs[0]):g}, "
                    f"{float(self.xs[1]):g}], y [{float(self.ys[0]):g}, {float(self.ys[1]):g}]")
        if goal.x * goal.x + goal.y * goal.y < self.min_radius * self.min_radius:
            return f"{at} is nearer the start than the certificate's min_radius {self.min_radius}"
        for (xlo, xhi), (ylo, yhi) in self.holes:
            if xlo <= goal.x <= xhi and ylo <= goal.y <= yhi:
                return f"{at} is in a sub-box the certificate excludes"
        return None

    def covariance(self) -> list[float]:
        from roscert.ros._convert import box_covariance

        if self.region:  # the rest pose is within `distance` of the goal: a disc, boxed
            return box_covariance((-self.distance, self.distance),
                                  (-self.distance, self.distance))
        return box_covariance(self.box["x"], self.box["y"], self.box["theta"])

    def reached(self, goal: Any, x: Fraction, y: Fraction) -> bool:
        """Whether a pose (x, y) at rest satisfies the certificate's claim for ``goal``."""
        if self.region:
            dx, dy = x - goal.x, y - goal.y
            return bool(dx * dx + dy * dy <= self.distance * self.distance)
        (xlo, xhi), (ylo, yhi) = self.box["x"], self.box["y"]
        return xlo <= x <= xhi and ylo <= y <= yhi


def _ros_log_handler(ros: Any = None) -> Any:
    """A logging handler for roscert's warnings and errors during a run: to stderr and to the ROS
    log (``/rosout``). ``ros`` is a callable ``(levelno, text)`` that logs through the
    middleware's own logger, which prints to stderr itself (rclpy, rospy); without one the line
    goes to stderr here. (Defined on use: ``logging`` stays out of the CLI's start-up.)"""
    import logging
    import sys

    class RosLog(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            try:
                text = record.getMessage().splitlines()[0] if record.getMessage() else record.msg
                if ros is not None:
                    ros(record.levelno, str(text))
                else:
                    level = "error" if record.levelno >= logging.ERROR else "warning"
                    sys.stderr.write(f"roscert: {level}: {text}\n")
                    sys.stderr.flush()
            except Exception:  # noqa: BLE001 — logging must never break the run
                self.handleError(record)

    return RosLog(logging.WARNING)


def _ros2_logger(transport: Any) -> Any:
    import logging

    logger = transport.logger

    def log(level: int, text: str) -> None:
        # two call sites: rclpy fixes a call site's severity at its first call
        if level >= logging.ERROR:
            logger.error(text)
        else:
            logger.warning(text)
    return log


def _ros1_logger() -> Any:
    import logging

    import rospy

    def log(level: int, text: str) -> None:
        (rospy.logerr if level >= logging.ERROR else rospy.logwarn)(text)
    return log


class _Signals:
    """SIGINT, SIGTERM and SIGHUP set :attr:`received` instead of killing the process, so the
    run ends through its stop sequence; :meth:`restore` puts the previous handlers back."""

    def __init__(self) -> None:
        import signal

        self.received: int | None = None
        self._old: dict[int, Any] = {}
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            self._old[sig] = signal.signal(sig, self._on)

    def _on(self, signum: int, _frame: Any) -> None:
        if self.received is None:
            self.received = signum

    def restore(self) -> None:
        import signal

        for sig, old in self._old.items():
            signal.signal(sig, old)


def _run(args: argparse.Namespace) -> int:
    import math

    from roscert._io import check_output_path
    from roscert.cli._args import check_seed
    from roscert.sim import make_plant

    # Every input is checked before connecting: a bad one fails at once, not after the run.
    if not (math.isfinite(args.duration) and 0 <= args.duration <= MAX_DURATION):
        raise InputError(f"--duration = {args.duration} is out of range", field="--duration",
                         allowed=f"seconds 0..{MAX_DURATION} (0: until Ctrl-C)")
    if args.ros_args is not None and not args.ros2:
        raise InputError("--ros-args is for a ROS 2 node", field="--ros-args",
                         allowed="only with --ros2")
    check_seed(args.seed)
    rate, calibration = _q(args.rate, "--rate", MAX_RATE), _q(args.calibration, "--calibration",
                                                               MAX_CALIBRATION)
    timeout = _q(args.watchdog, "--watchdog", MAX_TIMEOUT)
    box = _odom_box(args.odom_box) if args.odom_box else None
    plant = make_plant(args.plant, seed=args.seed) if args.sim_robot else None
    if args.trace:
        check_output_path(args.trace, "--trace")
    if args.record:
        check_output_path(args.record, "--record", must_not_exist=True)
    cert = RunCertificate(args.cert) if args.cert else None
    if cert is not None and args.params:
        raise InputError("--params is taken from the certificate", field="--params",
                         allowed="only without --cert")
    inner: Any
    ros_log: Any = None
    if args.ros2:
        from roscert.ros._ros2 import Ros2Transport

        inner = Ros2Transport("roscert_run", args=["--ros-args", *(args.ros_args or [])])
        ros_log = _ros2_logger(inner)
    elif args.dds:
        from roscert.ros._dds import connect

        inner = connect("roscert_run")
    else:
        inner = _ros1_transport()
        ros_log = _ros1_logger()
    try:
        return _run_on(args, inner, ros_log, cert, plant, box, rate, calibration, timeout)
    finally:
        inner.close()


def _run_on(args: argparse.Namespace, inner: Any, ros_log: Any, cert: RunCertificate | None,
            plant: Any, box: Any, rate: Fraction, calibration: Fraction,
            timeout: Fraction) -> int:
    import logging.handlers
    import queue
    import sys

    import roscert.ros
    from roscert.ros import LiveLoop, MonitorBounds
    from roscert.ros._bag import RecordingTransport

    # the middleware's logger is slow (rclpy: 1-5 ms a line, 50 ms the first): the control
    # threads only queue a record, one thread of the listener's writes them out
    records: queue.SimpleQueue[logging.LogRecord] = queue.SimpleQueue()
    handler = logging.handlers.QueueHandler(records)
    handler.setLevel(logging.WARNING)
    listener = logging.handlers.QueueListener(records, _ros_log_handler(ros_log))
    listener.start()
    rlog = logging.getLogger("roscert")
    rlog.addHandler(handler)
    log = logging.getLogger("roscert.run")
    signals = _Signals()
    loop: Any = None
    transport: Any = inner
    try:
        policy = args.goal_policy
        if args.ros2:
            p_cert, p_policy = inner.parameter("cert"), inner.parameter("goal_policy")
            if p_cert is not None:
                if cert is not None and str(p_cert) != args.cert:
                    raise InputError(f"--cert {args.cert} and -p cert:={p_cert} differ",
                                     field="cert", allowed="one certificate")
                cert = cert or RunCertificate(str(p_cert))
            if p_policy is not None:
                if policy is not None and str(p_policy) != policy:
                    raise InputError(f"--goal-policy {policy} and -p goal_policy:={p_policy} "
                                     "differ", field="goal_policy", allowed="one policy")
                policy = str(p_policy)
        params = cert.params if cert is not None else None
        if params is None and args.params:
            from roscert.robots.icreate import load_params

            params = load_params(args.params)
        ex = _icreate(params)
        if args.record:
            transport = RecordingTransport(inner)
        loop = LiveLoop(transport, ex.agent, target_topic=ex.target_topic,
                        velocity_topic=ex.velocity_topic,
                        actuator=ex.actuator if args.sim_robot else None, plant=plant,
                        bounds=MonitorBounds(delivery=ex.delivery, odometry=box),
                        rate_hz=rate, calibration=calibration, timeout=timeout,
                        odom_timeout=timeout, trace_file=args.trace,
                        goal_check=cert.goal_check if cert is not None else None,
                        goal_policy=policy or "reject", one_goal=cert is not None,
                        odom_covariance=cert.covariance() if cert is not None else None)
        if not args.no_tune:
            # after setup: gc.freeze() then covers every start-up object (nodes, subscriptions)
            roscert.ros.tune_for_timing()
        resolve = getattr(inner, "resolved_name", None)
        goal_topics = " or ".join(resolve(b) if resolve else b.ros_name
                                  for b in loop.goal_bindings)
        what = cert.what if cert is not None else "a goal"
        print(f"roscert: running; publish {what} on {goal_topics}", flush=True)
        from roscert._progress import progress

        # the live status line: on a terminal only (stderr), as the other long commands do
        with progress(None, "roscert run", unit="events") as bar:
            ended, internal = _watch(args, loop, inner, cert, signals, bar)
    except InputError:
        signals.restore()
        if loop is not None:
            loop.discard()
        if isinstance(transport, RecordingTransport):
            transport.discard()
        rlog.removeHandler(handler)
        listener.stop()
        raise
    except Exception as exc:  # noqa: BLE001 — the robot is stopped before anything else
        log.error("internal error: %s: %s", type(exc).__name__, exc)
        ended, internal = "internal error", exc
    finally:
        signals.restore()
        if loop is not None:
            loop.close()  # zero velocity first
    try:
        return _finish(args, loop, transport, cert, ended, internal, signals.received)
    finally:
        if loop is not None:
            loop.discard()
        if isinstance(transport, RecordingTransport):
            transport.discard()
        rlog.removeHandler(handler)
        listener.stop()  # writes out what is queued
        sys.stdout.flush()


def _watch(args: argparse.Namespace, loop: Any, inner: Any, cert: RunCertificate | None,
           signals: _Signals, bar: Any) -> tuple[str, BaseException | None]:
    """Poll the loop until the run ends; returns why it ended (and the internal error, if any).
    ``bar`` (a :class:`roscert._progress.Progress`) shows :meth:`LiveLoop.status` twice a
    second."""
    t_end = time.monotonic() + args.duration if args.duration > 0 else None
    probe = getattr(inner, "master_lost", None)
    next_probe = time.monotonic() + MASTER_PROBE_PERIOD
    next_status = 0.0
    while True:
        if bar.enabled and time.monotonic() >= next_status:
            next_status = time.monotonic() + 0.5
            bar.update(loop.recorder.event_count, None)
            bar.describe(loop.status())
        if signals.received is not None:
            import signal

            return f"signal {signal.Signals(signals.received).name}", None
        if t_end is not None and time.monotonic() >= t_end:
            return "--duration", None
        time.sleep(0.05)
        loop.poll()
        if loop.lost is not None:
            return "peer lost", None
        if probe is not None and time.monotonic() >= next_probe:
            next_probe = time.monotonic() + MASTER_PROBE_PERIOD
            why = probe()
            if why is not None:
                loop.robot_lost(why)
                return "peer lost", None
        if loop.runner.failed is not None:
            return "controller failed", None
        if cert is not None and _at_rest(loop, cert):
            return "goal done", None


def _rest_time(loop: Any, cert: RunCertificate) -> Fraction | None:
    """Event time after which the robot is at rest: the controller's last send, plus the
    delivery bound, plus ``reacTime``; ``None`` while its program runs."""
    if not loop.goal_done:
        return None
    last = loop.last_send_time()
    if last is None:
        return None
    d = loop.monitor.bounds.delivery
    return Fraction(last + (d.hi if d is not None else 0) + cert.params.reac_time)


def _at_rest(loop: Any, cert: RunCertificate) -> bool:
    rest = _rest_time(loop, cert)
    odo = loop.last_odometry
    return rest is not None and odo is not None and odo[0] >= rest + SETTLE


def _finish(args: argparse.Namespace, loop: Any, transport: Any, cert: RunCertificate | None,
            ended: str, internal: BaseException | None, signum: int | None) -> int:
    """Write the outputs and print the one-line outcome; returns the exit status."""
    if loop is None:
        print(f"roscert: run not started ({ended}); 0 events", flush=True)
        return EXIT_INTERNAL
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
    odo = loop.last_odometry
    goal = loop.goals[-1].goal if loop.goals else None
    reached = False
    if goal is None:
        outcome = f"no goal was run ({loop.goals_rejected} rejected)"
    elif not loop.goal_done:
        outcome = f"goal ({float(goal.x):g}, {float(goal.y):g}) not reached: the program was " \
                  f"cut short ({ended})"
    elif cert is not None:
        rest = _rest_time(loop, cert)
        if odo is None or rest is None or odo[0] < rest:
            outcome = f"goal ({float(goal.x):g}, {float(goal.y):g}) not reached: the run ended " \
                      f"({ended}) before the robot was at rest"
        elif cert.reached(goal, odo[1].x, odo[1].y):
            reached = True
            outcome = f"goal ({float(goal.x):g}, {float(goal.y):g}) reached: final pose " \
                      f"({float(odo[1].x):.4f}, {float(odo[1].y):.4f}) m {cert.claim}"
        else:
            outcome = f"goal ({float(goal.x):g}, {float(goal.y):g}) NOT reached: final pose " \
                      f"({float(odo[1].x):.4f}, {float(odo[1].y):.4f}) m not {cert.claim}"
    else:
        reached = True
        where = (f"final pose ({float(odo[1].x):.4f}, {float(odo[1].y):.4f}) m"
                 if odo is not None else "no odometry")
        outcome = f"goal ({float(goal.x):g}, {float(goal.y):g}): program completed, {where} " \
                  "(no --cert: not checked against a rest box)"
    if not v.valid:
        monitor = f"CERTIFICATE VOID: {v.first}"
    elif not reached or not trace:
        monitor = "no breach seen, but the run is incomplete"
    else:
        monitor = "assumptions held"
    print(f"roscert: {outcome}; monitor: {monitor}; {len(trace)} events", flush=True)
    if internal is not None:
        return EXIT_INTERNAL
    if loop.lost is not None:
        return EXIT_PEER_LOST
    if not v.valid:
        return EXIT_VOID
    if reached:
        return EXIT_OK
    return 128 + signum if signum is not None else EXIT_NOT_REACHED
