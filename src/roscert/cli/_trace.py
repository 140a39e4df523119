"""``roscert check-trace FILE [--cert CERT.json]``: check a recorded run.

``FILE`` is a roscert JSON Lines trace (``roscert run --trace FILE``, its odometry beside it in
``FILE.odom.jsonl`` or given with ``--odometry``), a trace written from a simulation, or a bag
recorded with ``roscert run --record`` (``.bag``, ``.mcap`` or a rosbag2 directory; converted to
the same trace, odometry from ``/odom``).

* With ``--cert``: check the run against the certificate — its assumptions (program hash,
  handler outputs, send timing, delivery delays, the robot spec on odometry), the event axioms and
  its property (the pose at rest inside the proved ``final_box``). Prints one line per check and
  **checked**, or names what failed (which assumption, which events, by how much).
* Without ``--cert``: the event axioms only, with ``--min-gap Q``, streaming for a JSON Lines
  file (``--horizon`` bounds memory).

A bag recorded by ``rosbag record`` or ``ros2 bag record`` has no ``/roscert/trace``: with
``--cert`` it is checked on what its topics allow — the goal (target), ``/cmd_vel`` (the commands
the robot received) and ``/odom`` (HwAgent, sampled; the property at rest) — only those topics
are read, and the output names the checks that need the trace topic (handler outputs, send
timing, delivery delays, the event axioms). Exit 4 when those that ran passed.

Exit 0 checked (or all axioms hold), 1 failed, 2 bad input, 4 partially checked. ``roscert trace check`` is the same
command under its older name.
"""

from __future__ import annotations

import argparse
from typing import Any

from roscert.cli._args import print_json


def _add_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("file", help="trace (.jsonl) or bag (.bag, .mcap, rosbag2 directory)")
    c.add_argument("--cert", metavar="CERT.json",
                   help="certificate to check the run against (roscert certify … --json)")
    c.add_argument("--min-gap", metavar="Q", default=None,
                   help="without --cert: minGap in seconds, an exact rational such as 1/100 "
                        "(with --cert the certificate's minGap is used)")
    c.add_argument("--horizon", metavar="Q", default=None,
                   help="without --cert: longest cause link in seconds; bounds memory "
                        "(default: keep all)")
    c.add_argument("--odometry", metavar="FILE",
                   help="odometry of a .jsonl trace (default: FILE.odom.jsonl beside it)")
    c.add_argument("--odom-tolerance", metavar="Q", default="0",
                   help="absolute odometry tolerance in each quantity's unit (m, rad, m/s, "
                        "rad/s), an exact rational (default 0)")
    c.add_argument("--time-tolerance", metavar="Q", default="1/100",
                   help="how far an odometry sample's time may be from the instant it "
                        "describes, seconds (default 1/100)")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("--max-report", type=int, default=50, metavar="N",
                   help="print at most N findings per check (default 50)")
    c.set_defaults(func=_check)
    from roscert.cli._icreate import allow_negative_values

    allow_negative_values(c)  # "--min-gap -1/2" is a value (refused as one), not an option


def _rational(text: str, name: str, *, positive: bool) -> Any:
    """A rational option (``1/100``, ``0.001``, ``1e-3``: :func:`roscert._checks.parse_rational`),
    greater than 0 when ``positive``, else at least 0."""
    from roscert._checks import parse_rational
    from roscert.errors import InputError

    allowed = "an exact rational such as 1/100 or 0.01 (seconds)" if name != \
        "--odom-tolerance" else "an exact rational such as 1/100 (m, rad, m/s, rad/s)"
    q = parse_rational(text, name, allowed)
    if q < 0 or (positive and q == 0):
        raise InputError(f"{name} = {text} must be {'> 0' if positive else '>= 0'}", field=name,
                         allowed=allowed)
    return q


def register(subparsers: Any) -> None:
    c = subparsers.add_parser("check-trace", help="check a recorded run (trace or bag) against "
                                                  "a certificate, or its event axioms",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(c)
    p = subparsers.add_parser("trace", help="work with recorded traces (alias: trace check = "
                                            "check-trace)")
    sub = p.add_subparsers(dest="trace_command", metavar="ACTION", required=True,
                           parser_class=type(p))
    _add_arguments(sub.add_parser("check", help="the same as `roscert check-trace`",
                                  description=__doc__,
                                  formatter_class=argparse.RawDescriptionHelpFormatter))
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _check(args: argparse.Namespace) -> int:
    from roscert.errors import InputError

    if args.max_report < 0:
        raise InputError("--max-report must be >= 0", field="--max-report", allowed="N >= 0")
    if args.cert is None:
        return _axioms_only(args)
    for opt in ("min_gap", "horizon"):
        if getattr(args, opt) is not None:
            name = "--" + opt.replace("_", "-")
            raise InputError(f"{name} is taken from the certificate", field=name,
                             allowed="only without --cert")
    from roscert.integrity import check_certificate, kind_of, load_json
    from roscert.robots.icreate import check_icreate_run
    from roscert.ros import read_run

    cert = load_json(args.cert, "--cert")
    if kind_of(cert) != "icreate":
        raise InputError(f"{args.cert}: a run is checked against an iCreate target "
                         f"certificate", field="--cert",
                         allowed="roscert certify icreate --target X,Y --json")
    # checked exactly as roscert check-cert does, before a single number of it is used
    verdict = check_certificate(cert)
    if not verdict.valid:
        return _print(args, _rejected(args.cert, verdict))
    if _raw_bag(args.file):
        return _topics_only(args, cert)
    run = read_run(args.file, odometry=args.odometry)
    if not run.odometry:
        raise InputError(f"{args.file}: the run has no odometry, so its property cannot be "
                         "checked", field="--odometry",
                         allowed="a trace with FILE.odom.jsonl beside it (roscert run --trace), "
                                 "--odometry FILE, or a bag with /odom")
    res = check_icreate_run(cert, run.trace, run.odometry,
                            odom_tolerance=_rational(args.odom_tolerance, "--odom-tolerance",
                                                     positive=False),
                            time_tolerance=_rational(args.time_tolerance, "--time-tolerance",
                                                     positive=False),
                            source=run.source)
    return _print(args, res)


def _rejected(path: str, verdict: Any) -> Any:
    """The run check of a run whose certificate ``roscert check-cert`` does not confirm: one
    failed check, ``certificate``, with check-cert's findings."""
    from roscert.verify import CheckResult, Finding, RunCheck

    findings = tuple(Finding((), f"{fld}: {why}") for fld, why in verdict.failures) or \
        (Finding((), f"not checked: {verdict.not_checked}"),)
    return RunCheck(f"run against {path}", (CheckResult(
        "certificate", "the certificate is the one roscert issues (roscert check-cert)", 1,
        findings),))


def _print(args: argparse.Namespace, res: Any) -> int:
    from roscert.cli import one_line

    if args.json:
        print_json(res.to_json())
    else:  # names in the text come from the files: no terminal escapes get through
        print("\n".join(one_line(line) for line in res.text(args.max_report).split("\n")))
    return 0 if res.label == "checked" else 1


def _raw_bag(file: str) -> bool:
    """A bag without roscert's trace topic (recorded by ``rosbag record`` or ``ros2 bag``)."""
    from pathlib import Path

    from roscert.ros import has_trace_topic

    p = Path(file)
    return (p.is_dir() or p.name.endswith((".bag", ".mcap"))) and p.exists() \
        and not has_trace_topic(p)


def _topics_only(args: argparse.Namespace, cert: Any) -> int:
    """--cert on a bag of ROS topics: the checks they allow, and which need the trace."""
    from roscert.errors import InputError
    from roscert.loe import decode_rational
    from roscert.robots.icreate import TARGETPOS, VELOCITY, check_icreate_topics
    from roscert.ros import TRACE_TOPIC, topics_run

    if args.odometry is not None:
        raise InputError("a bag carries its own odometry", field="--odometry",
                         allowed="only with a JSON Lines trace")
    run = topics_run(args.file, target_topic=TARGETPOS, velocity_topic=VELOCITY)
    if not run.odometry:
        raise InputError(f"{args.file}: the bag has no /odom, so its property cannot be checked",
                         field="file", allowed="a bag with /odom (nav_msgs/Odometry)")
    res = check_icreate_topics(
        cert, run.trace, run.odometry,
        odom_tolerance=decode_rational(args.odom_tolerance, "--odom-tolerance"),
        time_tolerance=decode_rational(args.time_tolerance, "--time-tolerance"),
        source=run.source)
    missing = ", ".join(res.info["not_checked"])
    if args.json:
        out = res.to_json()
        out["label"] = "partially checked" if res.label == "checked" else res.label
        print_json(out, ensure_ascii=False)
    else:
        text = res.text(args.max_report).splitlines()
        if res.label == "checked":
            text[-1] = ("partially checked: every check the recorded topics allow passed "
                        "(programHash, target, HwAgent, property)")
        print("\n".join(text))
        print(f"not checked, they need {TRACE_TOPIC} (record with `roscert run --record`): "
              f"{missing}")
    return EXIT_PARTIAL if res.label == "checked" else 1


EXIT_PARTIAL = 4
"""Exit status of ``check-trace --cert`` on a bag without the trace topic whose checks passed."""


def _axioms_only(args: argparse.Namespace) -> int:
    from pathlib import Path

    from roscert.errors import InputError
    from roscert.loe import (
        check_event_axioms_stream,
        iter_jsonl,
        iter_trace_by_time,
    )

    if args.min_gap is None:
        raise InputError("give --cert CERT.json, or --min-gap Q for the event axioms alone",
                         field="--min-gap", allowed="an exact rational such as 1/100 (seconds)")
    min_gap = _rational(args.min_gap, "--min-gap", positive=True)
    horizon = None if args.horizon is None else _rational(args.horizon, "--horizon",
                                                          positive=True)
    p = Path(args.file)
    if not p.exists():
        raise InputError(f"no such file: {args.file}", field="file",
                         allowed="an existing trace file or bag")
    if p.is_dir() or p.name.endswith((".bag", ".mcap")):
        from roscert.ros import read_run

        events: Any = iter_trace_by_time(read_run(p).trace)
    else:
        events = iter_jsonl(p)
    vs = check_event_axioms_stream(events, min_gap, horizon=horizon)
    if args.json:
        print_json({"axioms_hold": not vs, "min_gap": args.min_gap,
                    "violations": [str(v) for v in vs]})
        return 1 if vs else 0
    from roscert.cli import one_line

    for v in vs[: args.max_report]:
        print(one_line(str(v)))
    if len(vs) > args.max_report:
        print(f"... and {len(vs) - args.max_report} more")
    print(f"{len(vs)} violation(s)" if vs else "all event axioms hold")
    return 1 if vs else 0
