"""``roscert check-cert CERT.json``: is this certificate still the one roscert would issue?

Any certificate ``roscert certify … --json`` writes — an iCreate target or region, the train, the
two-robot pair, a user's ``FILE.py:NAME`` system — is checked by
:func:`roscert.integrity.check_certificate`: the bound items (``roscert_version``, the sha256 of
the program's and the specs' sources, the parameters' sha256) are re-derived from what the
certificate names, the proof is re-run with the certificate's own inputs (a user's file only
from its recorded path and only if it still hashes to the recorded sha256), and every claim is
compared with the re-derived one. ``created``, ``seconds``, ``versions`` and ``files`` are
records, not claims.

Prints ``certificate checked (<kind>): … label <label>`` (exit 0), or one
``INVALID: <field>: <reason>`` line per failed check (exit 1). A file that is not a
well-formed certificate (not JSON, unknown schema, a missing or mistyped field) is one line,
exit 2. How long the re-run takes is set by the certificate's own budgets (a train campaign of
up to 10^4 runs, a region refinement of up to 10^6 sub-box proofs), so for a certificate from
someone else ``--max-seconds S`` gives up after S seconds: ``NOT CHECKED: …`` (exit 3), which
says nothing either way about the certificate.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from roscert.integrity import CertCheck, check_certificate

__all__ = ["CertCheck", "check_certificate", "register", "run"]


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check-cert", help="re-derive a certificate and compare every claim",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("cert", metavar="CERT.json",
                   help="a certificate (roscert certify icreate|train|pair|FILE.py:NAME --json)")
    p.add_argument("--max-seconds", type=int, default=None, metavar="S",
                   help=f"give up after S seconds, 1..{MAX_SECONDS} (exit 3, NOT CHECKED); "
                        "default: as long as the certificate's budgets take")
    p.set_defaults(func=run)


MAX_SECONDS = 86_400
"""Largest ``--max-seconds`` (a day)."""


class _OutOfTime(BaseException):
    """Not an ``Exception``: no ``except Exception`` on the way (a campaign's handler trap)
    may take it for a failure of the code under check."""


def run(args: argparse.Namespace) -> int:
    from roscert._timelimit import time_limit
    from roscert.cli import one_line
    from roscert.cli._args import int_option
    from roscert.integrity import load_json

    limit = (None if args.max_seconds is None
             else int_option(args.max_seconds, "--max-seconds", 1, MAX_SECONDS))
    data = load_json(args.cert)
    try:
        with time_limit(limit, _OutOfTime):
            res = check_certificate(data)
    except _OutOfTime:
        sys.stdout.write(f"NOT CHECKED: the check took longer than --max-seconds {limit}; the "
                         f"certificate is neither confirmed nor refuted\n")
        sys.stderr.write(f"roscert: certificate not checked within {limit} s\n")
        return 3
    for note in res.notes:
        sys.stdout.write(f"note: {note}\n")
    if res.valid:
        sys.stdout.write(f"certificate checked ({res.kind}): program, specs, parameters and "
                         f"roscert version match, and the re-run gives the recorded results; "
                         f"label {one_line(res.label)}\n")
        return 0
    for fld, why in res.failures:  # field paths come from the file's keys: escape them
        sys.stdout.write(f"INVALID: {one_line(fld)}: {one_line(why)}\n")
    sys.stderr.write(f"roscert: certificate INVALID ({len(res.failures)} failed check(s), "
                     f"first: {one_line(res.failures[0][0])})\n")
    return 1
