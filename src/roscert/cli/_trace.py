"""``roscert trace check FILE``: check a recorded JSON Lines trace against the corrected event
axioms (spec §1.4), streaming, and print one line per violation."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("trace", help="work with recorded traces (JSON Lines)")
    sub = p.add_subparsers(dest="trace_command", metavar="ACTION", parser_class=type(p))
    c = sub.add_parser("check", help="check the event axioms of a trace file (streaming)")
    c.add_argument("file", help="trace file written by roscert (JSON Lines)")
    c.add_argument("--min-gap", required=True, metavar="Q",
                   help="minGap in seconds, an exact rational such as 1/100")
    c.add_argument("--horizon", metavar="Q", default=None,
                   help="longest cause link in seconds; bounds memory (default: keep all)")
    c.add_argument("--max-report", type=int, default=50, metavar="N",
                   help="print at most N violations (default 50)")
    c.set_defaults(func=_check)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _check(args: argparse.Namespace) -> int:
    from roscert.errors import InputError
    from roscert.loe import check_event_axioms_stream, decode_rational, iter_jsonl

    min_gap = decode_rational(args.min_gap, "--min-gap")
    horizon = None if args.horizon is None else decode_rational(args.horizon, "--horizon")
    if args.max_report < 0:
        raise InputError("--max-report must be >= 0", field="--max-report", allowed="N >= 0")
    try:
        vs = check_event_axioms_stream(iter_jsonl(args.file), min_gap, horizon=horizon)
    except FileNotFoundError:
        raise InputError(f"no such file: {args.file}", field="file",
                         allowed="an existing trace file") from None
    for v in vs[: args.max_report]:
        print(v)
    if len(vs) > args.max_report:
        print(f"... and {len(vs) - args.max_report} more")
    print(f"{len(vs)} violation(s)" if vs else "all event axioms hold")
    return 1 if vs else 0
