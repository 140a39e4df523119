"""``roscert check-cert CERT.json``: is this certificate still the one roscert would issue?

Any certificate ``roscert certify … --json`` writes — an iCreate target or region, the train, the
two-robot pair, a user's ``FILE.py:NAME`` system — is checked by
:func:`roscert.integrity.check_certificate`: the file is read strictly (no duplicate keys, no
unknown fields, no NaN, bounded numbers), the bound items (``roscert_version``, the sha256 of the
program's and the specs' sources, the parameters' sha256) are re-derived from what the
certificate names, the proof is re-run with the certificate's own inputs, and every claim is
compared with the re-derived one. ``created``, ``seconds``, ``versions`` and ``files`` are
records, not claims.

Checking a user's certificate runs that user's code. A certificate of a user's CPS
(``FILE.py:NAME``) names files relative to their folder; check-cert opens and runs none of them
unless you say where that code is and that you trust it: ``--trust-source DIR``. Then only files
under DIR that hash as the certificate records are read, and the user's code runs in a child
process whose wall clock (``--max-seconds``) and memory (``--max-memory``, default
4096 MiB) this process enforces; the code cannot switch them off. Without ``--trust-source`` such
a certificate is NOT CHECKED (exit 3).

Prints ``certificate checked (<kind>): … label <label>`` (exit 0), or one
``INVALID: <field>: <reason>`` line per failed check (exit 1). A file that is not a
well-formed certificate (not JSON, unknown schema, a missing, unknown or mistyped field) is one
line, exit 2. How long the re-run takes is set by the certificate's own budgets (a train campaign
of up to 10^4 runs, a region refinement of up to 10^6 sub-box proofs), so for a certificate from
someone else ``--max-seconds S`` gives up after S seconds: ``NOT CHECKED: …`` (exit 3), which
says nothing either way about the certificate.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from roscert.integrity import CertCheck

__all__ = ["print_check", "register", "run"]

MAX_SECONDS = 86_400
"""Largest ``--max-seconds`` (a day)."""
MAX_MEMORY_MB = 1 << 20
"""Largest ``--max-memory`` (MiB: a TiB)."""


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check-cert", help="re-derive a certificate and compare every claim",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("cert", metavar="CERT.json",
                   help="a certificate (roscert certify icreate|train|pair|FILE.py:NAME --json)")
    p.add_argument("--trust-source", metavar="DIR", default=None,
                   help="the folder holding the code of a user's CPS certificate; giving it "
                        "RUNS THAT CODE (only files under DIR that hash as recorded)")
    p.add_argument("--max-seconds", type=int, default=None, metavar="S",
                   help=f"give up after S seconds, 1..{MAX_SECONDS} (exit 3, NOT CHECKED); the "
                        "re-run is a child process killed at the limit. Default: as long as "
                        "the certificate's budgets take")
    p.add_argument("--max-memory", type=int, default=None, metavar="MB",
                   help=f"address space of the re-run's child process, MiB, 64..{MAX_MEMORY_MB} "
                        "(exit 3, NOT CHECKED, if it needs more); default 4096 when the re-run "
                        "is a child (a user's code, or --max-seconds given)")
    p.add_argument("--all", action="store_true",
                   help=f"print every failed check (default: the first {SHOWN_FAILURES}, then "
                        "the others' names on one line)")
    p.set_defaults(func=run)


SHOWN_FAILURES = 8
"""Failed checks printed one per line; the rest are counted and named on one line."""


def print_check(res: CertCheck, *, every: bool = False) -> int:
    """Print a :class:`CertCheck` as ``roscert check-cert`` does (every line escaped: field paths
    and reasons come from the file) and return its exit code: 0 checked, 1 INVALID, 3 NOT
    CHECKED."""
    from roscert.cli import one_line

    for note in res.notes:
        sys.stdout.write(f"note: {note}\n")
    if res.failures:
        shown = len(res.failures) if every else SHOWN_FAILURES
        for fld, why in res.failures[:shown]:
            sys.stdout.write(f"INVALID: {one_line(fld)}: {one_line(why)}\n")
        if len(res.failures) > shown:
            rest = res.failures[shown:]
            names = ", ".join(one_line(f) for f, _ in rest[:6])
            sys.stdout.write(f"INVALID: … and {len(rest)} more ({names}{', …' if len(rest) > 6 else ''}"
                             f"; --all lists every one)\n")
        sys.stderr.write(f"roscert: certificate INVALID ({len(res.failures)} failed check(s), "
                         f"first: {one_line(res.failures[0][0])})\n")
        return 1
    if res.not_checked:
        sys.stdout.write(f"NOT CHECKED: {one_line(res.not_checked)}; the certificate is neither "
                         f"confirmed nor refuted\n")
        sys.stderr.write("roscert: certificate not checked\n")
        return 3
    sys.stdout.write(f"certificate checked ({res.kind}): program, specs, parameters and "
                     f"roscert version match, and the re-run gives the recorded results; "
                     f"label {one_line(res.label)}\n")
    return 0


def run(args: argparse.Namespace) -> int:
    from roscert.cli._args import int_option
    from roscert.integrity import check_certificate, load_json

    limit = (None if args.max_seconds is None
             else int_option(args.max_seconds, "--max-seconds", 1, MAX_SECONDS))
    memory = (None if args.max_memory is None
              else int_option(args.max_memory, "--max-memory", 64, MAX_MEMORY_MB))
    data = load_json(args.cert)
    return print_check(check_certificate(data, trust_source=args.trust_source,
                                         max_seconds=limit, max_memory_mb=memory),
                       every=args.all)
