"""``roscert check-cert CERT.json``: is this certificate still the one roscert would issue?

A certificate (``roscert certify icreate … --json``, schema ``roscert.icreate-certificate/1``,
``docs/certificate-format.md``) is re-derived from what it names, and every claim compared:

1. ``roscert_version`` is the installed version (a proof from another release is not this one's);
2. ``program_sha256`` is the sha256 of the installed program source (the handler changed?);
3. ``params`` hash to ``params_sha256`` (the parameters were edited after signing?);
4. the proof is **re-run** (:func:`roscert.robots.icreate.certify_target` with the certificate's
   own target and parameters, witness included) and every field of the result — label,
   property, assumptions (the specs the proof relies on), commands, receive-time intervals, the
   boxes with their exact end points, the paper box, the proof method and the witness — must
   equal the certificate's. ``created``, ``seconds`` and ``versions`` (library versions) are
   records, not claims; a different library version is reported but is no failure.

Prints ``certificate valid`` or one ``INVALID: <field>: <reason>`` line per failed check.
Exit code 0 valid, 1 invalid, 2 not a certificate (unreadable, wrong schema, malformed field).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.errors import InputError, RoscertError

#: fields that record how and when a certificate was made, not what it claims
RECORD_FIELDS = ("created", "seconds", "versions")


@dataclass
class CertCheck:
    """The outcome of :func:`check_certificate`: ``failures`` as (field, reason) pairs (empty:
    valid) and ``notes`` (differences that do not invalidate, e.g. library versions)."""

    failures: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return not self.failures


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."


def _diff(path: str, got: Any, want: Any, out: list[tuple[str, str]]) -> None:
    """Field-by-field comparison naming the first differing leaf under each top-level field."""
    if isinstance(got, dict) and isinstance(want, dict):
        for k in sorted(set(got) | set(want)):
            if k not in got:
                out.append((f"{path}.{k}", "missing from the certificate"))
            elif k not in want:
                out.append((f"{path}.{k}", "not a field roscert issues"))
            else:
                _diff(f"{path}.{k}", got[k], want[k], out)
        return
    if isinstance(got, list) and isinstance(want, list) and len(got) == len(want):
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _diff(f"{path}[{i}]", g, w, out)
        return
    if got != want:
        out.append((path, f"certificate says {_short(got)}, re-derived {_short(want)}"))


def check_certificate(data: Any) -> CertCheck:
    """Check an iCreate certificate's JSON object (module docstring). Malformed input raises
    :class:`~roscert.errors.InputError` naming the field."""
    from roscert import __version__
    from roscert.robots.icreate import params_sha256, program_sha256
    from roscert.robots.icreate._certify import SCHEMA
    from roscert.robots.icreate._check_run import params_from_json

    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise InputError(f"certificate schema {_short(got)} is not supported", field="schema",
                         allowed=SCHEMA)
    res = CertCheck()
    if data.get("roscert_version") != __version__:
        res.failures.append(("roscert_version", f"issued by roscert "
                                                f"{_short(data.get('roscert_version'))}, this is "
                                                f"roscert {__version__}"))
    if data.get("program_sha256") != program_sha256():
        res.failures.append(("program_sha256", "the program source changed since the "
                                               "certificate was issued (sha256 mismatch)"))
    raw_params = data.get("params")
    if not isinstance(raw_params, dict):
        raise InputError("certificate params must be an object", field="params",
                         allowed="the params object of roscert certify icreate --json")
    params = params_from_json(raw_params)
    if data.get("params_sha256") != params_sha256(params):
        res.failures.append(("params_sha256", "the parameters do not hash to params_sha256 "
                                              "(edited after the certificate was issued)"))
    target = data.get("target")
    if not (isinstance(target, list) and len(target) == 2 and all(isinstance(v, str)
                                                                   for v in target)):
        raise InputError(f"certificate target must be [\"x\", \"y\"], got {_short(target)}",
                         field="target", allowed='two rational strings "p/q" (metres)')
    try:
        tgt = (Fraction(target[0]), Fraction(target[1]))
    except (ValueError, ZeroDivisionError):
        raise InputError(f"certificate target {_short(target)} is not two rationals",
                         field="target", allowed='"p/q" strings') from None
    try:
        fresh = _rederive(tgt, params)
    except InputError:
        raise
    except RoscertError as exc:  # the proof no longer goes through: the claim is void
        res.failures.append(("proof", f"re-running the proof failed: {exc}"))
        return res
    for k in sorted(set(data) | set(fresh)):
        if k in RECORD_FIELDS or k in ("roscert_version", "program_sha256", "params_sha256"):
            continue
        if k not in data:
            res.failures.append((k, "missing from the certificate"))
        elif k not in fresh:
            res.failures.append((k, "not a field roscert issues"))
        else:
            _diff(k, data[k], fresh[k], res.failures)
    if data.get("versions") != fresh.get("versions"):
        res.notes.append("library versions differ from this installation (the proof was re-run "
                         "here and its numbers compared)")
    return res


_CACHE: dict[tuple[Any, ...], dict[str, Any]] = {}


def _rederive(target: tuple[Fraction, Fraction], params: Any) -> dict[str, Any]:
    from roscert.robots.icreate import certify_target, params_sha256, program_sha256

    key = (target, params_sha256(params), program_sha256())
    out = _CACHE.get(key)
    if out is None:
        out = _CACHE[key] = certify_target(target, params).to_json()
    return out


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check-cert", help="re-derive a certificate and compare every claim",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("cert", metavar="CERT.json", help="a certificate (roscert certify icreate --json)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from roscert.robots.icreate import load_certificate

    res = check_certificate(load_certificate(args.cert))
    for note in res.notes:
        sys.stdout.write(f"note: {note}\n")
    if res.valid:
        sys.stdout.write("certificate valid: hashes match and the re-run proof gives the same "
                         "numbers\n")
        return 0
    from roscert.cli import one_line

    for fld, why in res.failures:  # field paths come from the file's keys: escape them
        sys.stdout.write(f"INVALID: {one_line(fld)}: {one_line(why)}\n")
    sys.stderr.write(f"roscert: certificate INVALID ({len(res.failures)} failed check(s), "
                     f"first: {one_line(res.failures[0][0])})\n")
    return 1
