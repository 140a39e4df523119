"""``roscert dds pub|echo``: an outside peer on the ROS 2 wire (like ``ros2 topic pub/echo``).

These talk plain Cyclone DDS with ROS 2's default QoS (reliable, keep-last 10, volatile unless
``--latched``), not roscert's runner, so they stand in for a foreign ROS 2 node: a goal sender
(the paper's ``ExternalAgent``), a listener for ``cmd_vel``. Messages are JSON objects with the
ROS field names (``{"linear": {"x": 0.1}, "angular": {"z": 0.5}}``); ``echo`` prints ``ready``
once its reader exists (a publisher started after that line is matched), then one JSON object
per message. Both refuse to run unless Cyclone DDS is configured for loopback only; when
``CYCLONEDDS_URI`` is unset they install roscert's loopback configuration first.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from roscert.errors import InputError, ParseError

MAX_TIMEOUT = 10**6
"""Longest ``--timeout`` in seconds (Cyclone DDS durations overflow near 10^10 s)."""
MAX_RATE = 10_000.0
"""Highest ``--rate`` in Hz; the lowest is ``1/MAX_TIMEOUT`` (one message per timeout)."""
MAX_COUNT = 1_000_000
"""Most messages one ``pub``/``echo`` may send or wait for."""


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("dds", help="publish or echo a ROS 2 topic over Cyclone DDS (loopback)")
    sub = p.add_subparsers(dest="dds_command", metavar="ACTION", required=True,
                           parser_class=type(p))

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("topic", help="ROS topic, e.g. /cmd_vel (DDS topic rt/cmd_vel)")
    common.add_argument("type", help="ROS type, e.g. geometry_msgs/Twist")
    common.add_argument("--domain", type=int, default=None,
                        help="DDS domain id (default: ROS_DOMAIN_ID, else 0)")
    common.add_argument("--latched", action="store_true",
                        help="transient-local durability (ROS 1 latching)")
    common.add_argument("--timeout", type=float, default=10.0,
                        help=f"seconds to wait for peers / messages, 0 < T <= {MAX_TIMEOUT} "
                             "(default 10)")

    pub = sub.add_parser("pub", parents=[common], help="publish a message")
    pub.add_argument("data", help="the message as JSON with ROS field names")
    pub.add_argument("--count", type=int, default=1,
                     help=f"how many times, 1..{MAX_COUNT} (default 1)")
    pub.add_argument("--rate", type=float, default=10.0,
                     help=f"Hz between repeats, {1 / MAX_TIMEOUT:g}..{MAX_RATE:g} (default 10)")
    pub.add_argument("--wait-subscribers", type=int, default=1, metavar="N",
                     help="wait for N matched readers before the first message (default 1)")
    pub.set_defaults(func=_pub)

    echo = sub.add_parser("echo", parents=[common],
                          help="print 'ready', then each received message as a JSON line")
    echo.add_argument("--count", type=int, default=1,
                      help=f"stop after this many, 1..{MAX_COUNT} (default 1)")
    echo.set_defaults(func=_echo)


def _in_range(value: float, name: str, low: float, high: float) -> None:
    """``low < value <= high`` (``low`` itself when it is > 0), NaN and infinities refused."""
    if not (low < value <= high or value == low > 0):
        lo = f"{low:g} <=" if low > 0 else "0 <"
        raise InputError(f"{name} = {value} is out of range", field=name,
                         allowed=f"a number {lo} {name} <= {high:.0f}")


def _finite_json(text: str) -> Any:
    """``json.loads`` that refuses NaN, Infinity and numbers too large for a float64 (1e999):
    a message field must be a number a robot can act on."""
    def bad(token: str) -> float:
        raise InputError(f"data holds {token}, which is not a finite number", field="data",
                         allowed="JSON numbers (finite)")

    def number(token: str) -> float:
        value = float(token)
        return value if value not in (float("inf"), float("-inf")) else bad(token)

    return json.loads(text, parse_constant=bad, parse_float=number)


def _setup(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    from roscert.cli._args import int_option
    from roscert.ros._dds import dds_topic_name, ensure_loopback_env, open_participant, ros2_qos
    from roscert.ros._dds_types import idl_type

    _in_range(args.timeout, "--timeout", 0, MAX_TIMEOUT)
    int_option(args.count, "--count", 1, MAX_COUNT)
    cls = idl_type(args.type)
    name = dds_topic_name(args.topic)
    ensure_loopback_env()
    from cyclonedds.topic import Topic

    participant = open_participant(args.domain)
    qos = ros2_qos(latched=args.latched)
    return participant, Topic(participant, name, cls, qos=qos), qos


def _pub(args: argparse.Namespace) -> int:
    from roscert.ros._dds_types import to_idl

    try:
        data = _finite_json(args.data)
    except json.JSONDecodeError as exc:
        raise ParseError(f"data is not JSON: {exc.msg}", position=exc.pos, field="data",
                         allowed="a JSON object with the message's field names") from None
    if not isinstance(data, dict):
        raise InputError("data must be a JSON object", field="data", allowed="a JSON object")
    sample = to_idl(args.type, data)  # validate before touching the network
    _in_range(args.rate, "--rate", 1 / MAX_TIMEOUT, MAX_RATE)
    if args.wait_subscribers < 0:
        raise InputError(f"--wait-subscribers must be >= 0, got {args.wait_subscribers}",
                         field="--wait-subscribers", allowed="integer >= 0")
    from cyclonedds.pub import DataWriter
    from cyclonedds.util import duration

    participant, topic, qos = _setup(args)
    writer: Any = DataWriter(participant, topic, qos=qos)
    deadline = time.monotonic() + args.timeout
    while writer.get_publication_matched_status().current_count < args.wait_subscribers:
        if time.monotonic() > deadline:
            sys.stderr.write(f"roscert dds pub: no {args.wait_subscribers} subscriber(s) on "
                             f"{topic.name} within {args.timeout} s\n")
            return 1
        time.sleep(0.005)
    for i in range(args.count):
        if i:
            time.sleep(1.0 / args.rate)
        writer.write(sample)
    # reliable delivery: return only once every matched reader has acknowledged
    writer.wait_for_acks(duration(seconds=args.timeout))
    return 0


def _echo(args: argparse.Namespace) -> int:
    from cyclonedds.sub import DataReader
    from cyclonedds.util import duration

    from roscert.ros._dds_types import from_idl

    participant, topic, qos = _setup(args)
    reader = DataReader(participant, topic, qos=qos)
    sys.stdout.write("ready\n")  # readers exist: a publisher started now will match them
    sys.stdout.flush()
    seen = 0
    deadline = time.monotonic() + args.timeout
    while seen < args.count:
        left = deadline - time.monotonic()
        if left <= 0:
            sys.stderr.write(f"roscert dds echo: {seen} of {args.count} message(s) on "
                             f"{topic.name} within {args.timeout} s\n")
            return 1
        for sample in reader.take_iter(timeout=duration(seconds=min(left, 0.5))):
            if not sample.sample_info.valid_data:
                continue
            sys.stdout.write(json.dumps(from_idl(sample)) + "\n")
            sys.stdout.flush()
            seen += 1
            if seen >= args.count:
                break
    return 0
