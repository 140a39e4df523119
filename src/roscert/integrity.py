"""Certificate integrity (``roscert check-cert CERT.json``): is this certificate still the one
roscert would issue?

Every certificate binds four items (:func:`roscert.verify.binding`,
``docs/certificate-format.md`` §1): the program's source (``program_modules`` /
``program_sha256``), the specs' source (``specs_modules`` / ``specs_sha256``), the parameters
(``params`` / ``params_sha256``) and ``roscert_version``. :func:`check_certificate`

0. reads the file strictly (:func:`load_json`): no duplicate keys, no ``NaN``/``Infinity``, no
   number out of range, bounded size and depth;
1. re-derives the bound items from what the certificate names, **before anything runs**: the
   version against the installed one, each hash from the listed source files (roscert's modules
   found with :func:`importlib.util.find_spec`; a user's file by its path *relative to the
   source folder*, read only from the folder given as ``trust_source`` — without one, no file of
   the user's is opened and the certificate is *not checked*), the parameters against their
   hash;
2. re-runs the proof for the certificate's kind (:data:`KINDS`) with the certificate's own inputs
   and settings — a target or region of the iCreate program, the train (reachability and the
   z3/cvc5 inductive invariant, witness, campaign), the two-robot pair, or a user's CPS
   (imported only from ``trust_source``, only if the file still hashes to the recorded
   ``origin.sha256`` and the program and specs hashes held, loaded from exactly the bytes that
   were hashed, in a child process whose time and memory the parent limits:
   :mod:`roscert._rerun`). **Checking a user's certificate runs that user's code.**
3. compares every field of the re-derived certificate with the recorded one, numbers as the
   exact strings recorded (rationals ``"p/q"``, outward decimals). ``created``, ``seconds``,
   ``versions`` and ``files`` are records, not claims, and only at the top level; any other
   field roscert does not write, at any depth, is malformed. A different library version is a
   note.

A failed check is a :class:`CertCheck` failure ``(field, reason)``; a certificate that is not
well-formed (not JSON, unknown schema, a missing field, a field of the wrong type — a box that is
not a box, an interval end that is not a rational) is an :class:`~roscert.errors.InputError`
naming the field.
"""

from __future__ import annotations

import base64
import dataclasses
import importlib.util
import json
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert._checks import MAX_DECIMAL_EXPONENT, echo, parse_rational
from roscert.errors import InputError, RoscertError

#: fields that record how and when a certificate was made, not what it claims (``files``: the
#: pictures ``--out`` wrote); records only at the top level of a certificate
RECORD_FIELDS = frozenset({"created", "seconds", "versions", "files"})
#: the one nested place of a record: a train counterexample's pictures (``--out``)
_NESTED_RECORDS = frozenset({"counterexample.files"})

MAX_CERT_BYTES = 64 << 20
"""Largest certificate file read (64 MiB; a region certificate with every leaf is a few MB)."""
MAX_SOURCE_BYTES = 16 << 20
"""Largest source file of a user's that a certificate may bind (16 MiB)."""

#: roscert's modules are named by dotted module name (ASCII identifiers)
_MODULE_NAME = re.compile(r"roscert(?:\.[A-Za-z_][A-Za-z0-9_]*)*", re.ASCII)
#: a user's file: a relative POSIX path inside the source folder, no ``.``/``..`` parts
_SOURCE_LABEL = re.compile(r"(?!.*(?:^|/)\.\.?(?:/|$))[A-Za-z0-9_.-]{1,128}(?:/[A-Za-z0-9_.-]{1,128}){0,15}"
                           r"\.py", re.ASCII)
_SOURCE_RULE = ("a roscert module name, or a .py path relative to the source folder (ASCII "
                "letters, digits, _ . -; no .. part; never an absolute path)")

#: the bound items checked in step 1 (re-derived from the certificate itself, not from a re-run)
HASHED_FIELDS = ("roscert_version", "program_sha256", "specs_sha256", "params_sha256")

_HEX64 = re.compile(r"[0-9a-f]{64}")


@dataclass
class CertCheck:
    """The outcome of :func:`check_certificate`: the certificate's ``kind`` and ``label``,
    ``failures`` as (field, reason) pairs (empty: the certificate holds) and ``notes``
    (differences that do not invalidate, e.g. library versions)."""

    kind: str = ""
    label: str = ""
    failures: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    not_checked: str = ""
    """Why the check could not be completed (no failure found, nothing confirmed): the
    certificate runs a user's code and no ``trust_source`` was given, or the re-run ran out of
    time or memory."""

    @property
    def valid(self) -> bool:
        """The certificate was re-derived and every claim matched."""
        return not self.failures and not self.not_checked


def _short(v: Any) -> str:
    return echo(v, 100)


def _printable(text: str) -> str:
    """``text`` with non-printable characters escaped: field paths come from the file's keys."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _bad(path: str, what: str, allowed: str) -> InputError:
    path = _printable(path)
    return InputError(f"certificate field {path}: {_printable(what)}", field=path,
                      allowed=allowed)


def _get(data: Mapping[str, Any], key: str, typ: type | tuple[type, ...], allowed: str,
         prefix: str = "") -> Any:
    """``data[key]`` of type ``typ`` (booleans are not integers), else an :class:`InputError`."""
    path = prefix + key
    if key not in data:
        raise _bad(path, "missing", allowed)
    v = data[key]
    if isinstance(v, bool) and bool not in (typ if isinstance(typ, tuple) else (typ,)) or \
            not isinstance(v, typ):
        raise _bad(path, f"is {_short(v)}", allowed)
    return v


#: a decimal exponent beyond this is refused unevaluated (``Fraction("1e99999999")`` runs minutes)
_EXPONENT_RULE = f"decimal exponent at most ±{MAX_DECIMAL_EXPONENT}"


def _parse(v: str) -> Fraction | None:
    """``v`` as a rational (:func:`roscert._checks.parse_rational`), ``None`` if it is not one."""
    try:
        return parse_rational(v, "value", '"p/q"')
    except InputError:
        return None


def _rational(v: Any, path: str) -> Fraction:
    if not isinstance(v, str):
        raise _bad(path, f"is {_short(v)}, not a rational string", '"p/q"')
    q = _parse(v)
    if q is None:
        raise _bad(path, f"{_short(v)} is not a rational", f'"p/q" ({_EXPONENT_RULE})')
    return q


class _Pairs(dict):  # type: ignore[type-arg]
    """A JSON object that had a duplicate key (``dup``): found by :func:`_find_duplicate`."""

    dup: str = ""


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            d = _Pairs(out)
            d.dup = k
            return d
        out[k] = v
    return out


MAX_DEPTH = 64
"""Deepest nesting of objects and lists a certificate may have (roscert writes at most 8; a
child process re-reading a certificate near the interpreter's limit would fail)."""


def _find_duplicate(v: Any, path: str) -> None:
    stack = [(v, path, 0)]
    while stack:  # iterative: a deep certificate must not exhaust the stack here
        v, path, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise _bad(path, f"nested deeper than {MAX_DEPTH} levels", "a certificate roscert "
                                                                       "wrote")
        if isinstance(v, _Pairs):
            where = f"{path}.{v.dup}" if path else v.dup
            raise _bad(where, "appears twice (a JSON reader keeping the first would read "
                              "another claim from the same bytes)", "each key once per object")
        if isinstance(v, dict):
            stack.extend((x, f"{path}.{k}" if path else k, depth + 1) for k, x in v.items())
        elif isinstance(v, list):
            stack.extend((x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v))


def _float(text: str) -> float:
    x = float(text)
    if x in (float("inf"), float("-inf")) or (x == 0 and any(c in "123456789" for c in
                                                             text.lower().partition("e")[0])):
        raise ValueError(f"number {echo(text, 30)} is out of range of a JSON number here")
    return x


def parse_json(text: str, where: str, field: str = "CERT.json") -> Any:
    """A certificate's JSON text, read strictly: a duplicate key (at any depth), ``NaN`` or
    ``Infinity``, a number out of range (``1e999999`` is not infinity; ``1e-999999`` not 0),
    an integer of more than 4,300 digits or nesting deeper than :data:`MAX_DEPTH` is an
    :class:`InputError` naming the JSON path where it can be named."""
    def no_constant(name: str) -> Any:
        raise ValueError(f"{name} is not a JSON number")

    try:
        data = json.loads(text, parse_constant=no_constant, parse_float=_float,
                          object_pairs_hook=_object)
    except (ValueError, RecursionError) as exc:
        why = "nested too deeply" if isinstance(exc, RecursionError) else echo(str(exc), 200)
        raise InputError(f"{where}: not JSON ({why})", field=field,
                         allowed="a certificate JSON file (roscert certify … --json)") from None
    _find_duplicate(data, "")
    return data


def load_json(path: str, field: str = "CERT.json") -> Any:
    """Read a certificate file (at most :data:`MAX_CERT_BYTES`) with :func:`parse_json`;
    anything else is an :class:`InputError`."""
    from roscert._io import read_input_text

    text = read_input_text(path, field=field, allowed="a certificate JSON file",
                           max_bytes=MAX_CERT_BYTES)
    return parse_json(text, path, field)


# -- step 1: the bound items ------------------------------------------------------------------

def label_path(label: str, source: Path | None = None) -> Path | None:
    """The source file a certificate's module label names (``None``: no such file). roscert's
    modules by name (their file found without running them, except for importing the packages
    above them, which are roscert's); a user's file by its path relative to ``source`` (the
    trusted source folder), and only if it resolves inside that folder (``None`` without one)."""
    if _MODULE_NAME.fullmatch(label):
        try:
            spec = importlib.util.find_spec(label)
        except (ImportError, ValueError):
            return None
        return Path(spec.origin) if spec is not None and spec.origin else None
    if source is None or not _SOURCE_LABEL.fullmatch(label):
        return None
    root = Path(os.path.realpath(source))
    p = Path(os.path.realpath(root / label))
    return p if p.is_relative_to(root) else None  # a symbolic link out of the folder: refused


def _check_label(lab: Any, where: str) -> str:
    if not isinstance(lab, str) or not (_MODULE_NAME.fullmatch(lab) or
                                        _SOURCE_LABEL.fullmatch(lab)):
        what = ("is an absolute path: a certificate names a user's files relative to their "
                "folder (re-issue it with this roscert)"
                if isinstance(lab, str) and lab.startswith("/") else f"is {_short(lab)}")
        raise _bad(where, what, _SOURCE_RULE)
    return lab


def is_source_label(label: str) -> bool:
    """Whether ``label`` may name a user's file in a certificate: a ``.py`` path relative to the
    source folder (ASCII letters, digits, ``_ . -``; no ``.``/``..`` part; not absolute)."""
    return bool(_SOURCE_LABEL.fullmatch(label)) and not _MODULE_NAME.fullmatch(label)


def is_user_label(label: str) -> bool:
    """Whether a module label names a user's file (not one of roscert's modules)."""
    return not _MODULE_NAME.fullmatch(label)


def _read_source(source: Path, label: str, where: str) -> bytes:
    """The bytes of the user's file ``label`` under the trusted folder ``source``;
    :class:`InputError` naming ``where`` if it is not a regular file there (what it is is not
    said beyond that: no hash, no content)."""
    from roscert._io import read_input_bytes

    p = label_path(label, source)
    if p is None:
        raise InputError(f"{label} resolves outside --trust-source {source}", field=where,
                         allowed="a file inside the trusted source folder")
    return read_input_bytes(p, field=where, allowed="a regular file in the trusted source "
                                                    "folder", max_bytes=MAX_SOURCE_BYTES)


def _check_binding(data: Mapping[str, Any], res: CertCheck, source: Path | None,
                   user_files: bool) -> list[str]:
    """Step 1; returns the re-derived source hashes (program, specs). A user's file is opened
    only under ``source``; without it the hash that needs one is not re-derived (and the
    certificate is not checked); ``user_files`` — whether this kind may name any (a user's CPS)."""
    from roscert import __version__
    from roscert.verify import files_sha256, json_sha256

    derived: list[str] = []
    version = _get(data, "roscert_version", str, "the version string roscert wrote")
    if version != __version__:
        res.failures.append(("roscert_version", f"issued by roscert {_short(version)}, this is "
                                                f"roscert {__version__}"))
    for part, what in (("program", "the program source"), ("specs", "the specs' source")):
        labels = _get(data, f"{part}_modules", list, _SOURCE_RULE + " (a list)")
        digest = _get(data, f"{part}_sha256", str, "64 lowercase hex digits")
        if not _HEX64.fullmatch(digest):
            raise _bad(f"{part}_sha256", f"{_short(digest)} is not a sha256", "64 hex digits")
        checked = [_check_label(lab, f"{part}_modules[{i}]") for i, lab in enumerate(labels)]
        for i, lab in enumerate(checked):
            if not user_files and is_user_label(lab):
                raise _bad(f"{part}_modules[{i}]", f"is {_short(lab)}",
                           "a roscert module name (this kind of certificate names no user file)")
        derived.append("")
        if source is None and any(is_user_label(lab) for lab in checked):
            res.not_checked = res.not_checked or _NEEDS_SOURCE
            continue
        contents: list[bytes] = []
        for i, lab in enumerate(checked):
            where = f"{part}_modules[{i}]"
            if not is_user_label(lab):
                p = label_path(lab)
                if p is None or not p.is_file():
                    res.failures.append((where, f"{lab} is not installed here"))
                    break
                try:
                    contents.append(p.read_bytes())
                except OSError as exc:
                    res.failures.append((where, f"cannot read {lab}: {exc.strerror}"))
                    break
                continue
            assert source is not None
            try:
                contents.append(_read_source(source, lab, where))
            except InputError as exc:
                res.failures.append((where, str(exc).removeprefix(f"{where}: ")))
                break
        else:
            fresh = files_sha256(checked, contents=contents)
            derived[-1] = fresh
            if fresh != digest:  # no hash is printed: it would tell which bytes a file holds
                res.failures.append((f"{part}_sha256", f"{what} changed since the certificate "
                                     f"was issued (the files of {part}_modules do not hash to "
                                     f"{part}_sha256)"))
    params = _get(data, "params", dict, "the params object roscert wrote")
    digest = _get(data, "params_sha256", str, "64 lowercase hex digits")
    if json_sha256(params) != digest:
        res.failures.append(("params_sha256", "the parameters do not hash to params_sha256 "
                                              "(edited after the certificate was issued)"))
    return derived


_NEEDS_SOURCE = ("checking this certificate runs its author's code (a user's CPS); nothing of "
                 "it was opened or run. To check it, give the folder holding that code: "
                 "--trust-source DIR")


# -- step 2: the kinds --------------------------------------------------------------------------

@dataclass(frozen=True)
class Kind:
    """One kind of certificate: ``inputs(data)`` parses what the re-run needs (malformed:
    :class:`InputError`), ``rerun(inputs)`` re-issues the certificate as JSON (a
    :class:`~roscert.errors.RoscertError` there means the proof no longer goes through),
    ``label`` is the field holding its overall label; ``runs_user_code`` — re-running executes
    the file the certificate names (only after step 1 held)."""

    name: str
    inputs: Callable[[Mapping[str, Any]], Any]
    rerun: Callable[[Any], dict[str, Any]]
    label: str = "label"
    runs_user_code: bool = False
    #: (input fields, fields the program derives from them directly): when one of the latter
    #: differs, the inputs are named first as the root cause (an edited ``target`` changes the
    #: commands, and every box follows from those)
    derives: tuple[tuple[str, ...], tuple[str, ...]] = ((), ())


def _icreate_params(data: Mapping[str, Any]) -> Any:
    from roscert.robots.icreate import params_from_json

    return params_from_json(_get(data, "params", dict, "the params object roscert wrote"))


def _target_inputs(data: Mapping[str, Any]) -> Any:
    target = data.get("target")
    if not (isinstance(target, list) and len(target) == 2):
        raise _bad("target", f"is {_short(target)}", 'two rational strings ["x", "y"] (metres)')
    return ((_rational(target[0], "target[0]"), _rational(target[1], "target[1]")),
            _icreate_params(data))


def _target_rerun(inputs: Any) -> dict[str, Any]:
    from roscert.robots.icreate import certify_target

    target, params = inputs
    return certify_target(target, params).to_json()


def _interval(data: Mapping[str, Any], key: str, prefix: str) -> tuple[Fraction, Fraction]:
    iv = _get(data, key, list, "[lo, hi] rational strings", prefix)
    if len(iv) != 2:
        raise _bad(prefix + key, f"is {_short(iv)}", "[lo, hi] rational strings")
    return _rational(iv[0], f"{prefix}{key}[0]"), _rational(iv[1], f"{prefix}{key}[1]")


def _count(data: Mapping[str, Any], key: str, prefix: str) -> int:
    v = _get(data, key, int, "an integer >= 1", prefix)
    if v < 1 or v > 10**6:
        raise _bad(prefix + key, f"is {v}", "an integer in [1, 10^6]")
    return int(v)


def _region_inputs(data: Mapping[str, Any]) -> Any:
    region = _get(data, "region", dict, "{x: [lo, hi], y: [lo, hi]}")
    ref = _get(data, "refinement", dict, "{status, tolerance_m, splits, budget, batch}")
    (x0, x1), (y0, y1) = _interval(region, "x", "region."), _interval(region, "y", "region.")
    settings = {"min_radius": _rational(_get(data, "min_radius", str, '"p/q"'), "min_radius"),
                "tolerance": _rational(_get(ref, "tolerance_m", str, '"p/q"', "refinement."),
                                       "refinement.tolerance_m"),
                **{k: _count(ref, k, "refinement.") for k in ("splits", "budget", "batch")}}
    # the leaves are listed unless the certificate was written without them
    return (x0, x1, y0, y1), _icreate_params(data), settings, "leaves" in data


def _region_rerun(inputs: Any) -> dict[str, Any]:
    from roscert.robots.icreate import certify_region

    (x0, x1, y0, y1), params, settings, leaves = inputs
    return certify_region(x0, x1, y0, y1, params, **settings).to_json(leaves=leaves)


def _train_inputs(data: Mapping[str, Any]) -> Any:
    from roscert.robots.train import params_from_mapping

    params = params_from_mapping(dict(_get(data, "params", dict, "the train params object")))
    s = _get(data, "settings", dict, "{campaign_runs, seed, cross_check, shrink_budget}")
    runs = _get(s, "campaign_runs", int, "an integer in [0, 10^4]", "settings.")
    seed = _get(s, "seed", int, "an integer >= 0", "settings.")
    if not 0 <= runs <= 10**4 or seed < 0:
        raise _bad("settings", f"campaign_runs {runs}, seed {seed}",
                   "campaign_runs in [0, 10^4], seed >= 0")
    return params, {"campaign_runs": runs, "seed": seed,
                    "cross_check": _get(s, "cross_check", bool, "true or false", "settings."),
                    "shrink_budget": _count(s, "shrink_budget", "settings.")}


def _train_rerun(inputs: Any) -> dict[str, Any]:
    from roscert.robots.train import certify

    params, settings = inputs
    return certify(params, **settings).to_json()


def _origin(data: Mapping[str, Any]) -> dict[str, Any]:
    return dict(_get(data, "origin", dict, '{"kind": "pair" | "file", …}'))


def _pair_inputs(data: Mapping[str, Any]) -> Any:
    return _get(_origin(data), "mutant", bool, "true or false", "origin.")


def _pair_rerun(mutant: Any) -> dict[str, Any]:
    from roscert.robots.pair import mutant_system, pair_system

    system = mutant_system() if mutant else pair_system()
    system.validate()
    cert = dataclasses.replace(system.certify(), origin={"kind": "pair", "mutant": mutant})
    return cert.to_json()


def _file_inputs(data: Mapping[str, Any]) -> Any:
    o = _origin(data)
    for k in sorted(set(o) - {"kind", "path", "name", "sha256"}):
        raise _bad(f"origin.{k}", "not a field roscert writes", "kind, path, name, sha256")
    path = _check_label(_get(o, "path", str, "the .py file relative to the source folder",
                             "origin."), "origin.path")
    if not is_user_label(path):
        raise _bad("origin.path", f"is {_short(path)}", _SOURCE_RULE)
    name = _get(o, "name", str, "the name of its CertifiableSystem", "origin.")
    digest = _get(o, "sha256", str, "64 lowercase hex digits", "origin.")
    if not (name.isascii() and name.isidentifier()):
        raise _bad("origin.name", f"is {_short(name)}", "a Python identifier (ASCII)")
    if not _HEX64.fullmatch(digest):
        raise _bad("origin.sha256", f"is {_short(digest)}", "64 lowercase hex digits")
    return path, name, digest


def _file_gate(inputs: Any, res: CertCheck, source: Path) -> bytes | None:
    """The bytes of the user's file (under the trusted folder ``source``) if it still hashes to
    ``origin.sha256`` (else a failure: it is not run)."""
    from roscert.verify import files_sha256

    path, _, digest = inputs
    try:
        data = _read_source(source, path, "origin.path")
    except InputError as exc:
        res.failures.append(("origin.path", f"{str(exc).removeprefix('origin.path: ')}; not run"))
        return None
    if files_sha256([path], contents=[data]) != digest:
        res.failures.append(("origin.sha256", f"{path} changed since the certificate was "
                                              f"issued (sha256 mismatch); not run"))
        return None
    return data


def _file_rerun(inputs: Any) -> dict[str, Any]:
    from roscert.cli._user_cps import rerun_user

    path, name, digest, data, source_dir = inputs
    cert = rerun_user(Path(source_dir) / path, name, data, Path(source_dir))
    cert = dataclasses.replace(cert, origin={"kind": "file", "path": path, "name": name,
                                             "sha256": digest})
    out: dict[str, Any] = cert.to_json()
    return out


KINDS: dict[str, Kind] = {
    "icreate": Kind("icreate target", _target_inputs, _target_rerun,
                    derives=(("target", "params"), ("commands",))),
    "icreate-region": Kind("icreate region", _region_inputs, _region_rerun),
    "train": Kind("train", _train_inputs, _train_rerun, label="verdict"),
    "pair": Kind("pair", _pair_inputs, _pair_rerun),
    "file": Kind("user CPS", _file_inputs, _file_rerun, runs_user_code=True),
}
"""The kinds ``check-cert`` knows: key → :class:`Kind`."""

_SCHEMAS = {"roscert.icreate-certificate/1": "icreate",
            "roscert.icreate-region-certificate/1": "icreate-region",
            "roscert.train-certificate/2": "train",
            "roscert.system-certificate/1": "system"}


def kind_of(data: Any) -> str:
    """The :data:`KINDS` key of a certificate (by ``schema``, and ``origin.kind`` for a system
    certificate); :class:`InputError` for anything else."""
    if not isinstance(data, dict):
        raise InputError(f"a certificate is a JSON object, not a {type(data).__name__}",
                         field="schema", allowed=", ".join(_SCHEMAS))
    schema = data.get("schema")
    kind = _SCHEMAS.get(schema) if isinstance(schema, str) else None
    if kind is None:
        raise InputError(f"certificate schema {_short(schema)} is not supported", field="schema",
                         allowed=", ".join(_SCHEMAS))
    if kind == "system":
        k = _get(_origin(data), "kind", str, '"pair" or "file"', "origin.")
        if k not in ("pair", "file"):
            raise _bad("origin.kind", f"is {_short(k)}", '"pair" or "file"')
        kind = k
    return kind


# -- step 3: comparison -----------------------------------------------------------------------

def _is_rational(v: Any) -> bool:
    return isinstance(v, str) and _parse(v) is not None


def _compare(path: str, got: Any, want: Any, out: list[tuple[str, str]]) -> None:
    """Compare a recorded value with the re-derived one: a value of another JSON type (other
    than ``null``), a missing field, a field roscert does not write (records such as
    ``created`` included: they belong at the top level only) or a non-rational where roscert
    writes a rational is malformed (:class:`InputError`); a different value is a failure naming
    the field."""
    if got is None or want is None:
        if got != want:
            out.append((path, f"certificate says {_short(got)}, re-derived {_short(want)}"))
        return
    if isinstance(want, dict):
        if not isinstance(got, dict):
            raise _bad(path, f"is {_short(got)}", "an object")
        for k in sorted(set(want) - set(got)):
            raise _bad(f"{path}.{k}", "missing", "the field roscert writes")
        for k in sorted(set(got) - set(want)):
            if f"{path}.{k}" in _NESTED_RECORDS and isinstance(got[k], list) and \
                    all(isinstance(x, str) and len(x) <= 256 for x in got[k]):
                continue
            raise _bad(f"{path}.{k}", "not a field roscert writes here",
                       "the fields of " + (", ".join(sorted(want)) or "an empty object"))
        for k in sorted(want):
            _compare(f"{path}.{k}", got[k], want[k], out)
        return
    if isinstance(want, list):
        if not isinstance(got, list):
            raise _bad(path, f"is {_short(got)}", "a list")
        if len(got) != len(want):
            if len(want) == 2 and all(_is_rational(w) for w in want):
                raise _bad(path, f"is {_short(got)}", "[lo, hi]")
            out.append((path, f"certificate has {len(got)} items, re-derived {len(want)}"))
            return
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _compare(f"{path}[{i}]", g, w, out)
        return
    if type(got) is not type(want) and not (isinstance(want, (int, float)) and
                                            not isinstance(want, bool) and
                                            isinstance(got, (int, float)) and
                                            not isinstance(got, bool)):
        raise _bad(path, f"is {_short(got)}", f"a JSON {type(want).__name__}")
    if _is_rational(want) and not _is_rational(got):
        raise _bad(path, f"{_short(got)} is not a rational",
                   f"a rational or decimal string ({_EXPONENT_RULE})")
    if got != want:
        out.append((path, f"certificate says {_short(got)}, re-derived {_short(want)}"))


_CACHE: dict[str, dict[str, Any]] = {}


def _key(kind: str, data: Mapping[str, Any], inputs: Any, derived: list[str]) -> str:
    """What determines a re-run in this process: the kind, its inputs and the sources as
    re-derived now (their hashes and module lists)."""
    return json.dumps([kind, repr(inputs), derived, data.get("program_modules"),
                       data.get("specs_modules")], sort_keys=True, default=str)


#: every field of :func:`roscert.verify.binding`; a certificate issued before the binding lacks
#: at least the module lists and ``specs_sha256`` (:data:`_BINDING_ONLY`)
BINDING_FIELDS = ("roscert_version", "program_modules", "program_sha256", "specs_modules",
                  "specs_sha256", "params", "params_sha256")
_BINDING_ONLY = ("program_modules", "specs_modules", "specs_sha256")


def _check_issued_with_binding(data: Any) -> None:
    """A certificate of a known schema made before the binding existed (no module lists, no
    ``specs_sha256``; pair and user-CPS ones had no ``origin`` either) cannot be checked: an
    :class:`InputError` naming the first missing binding field and saying it must be re-issued
    (rather than the ``missing`` of whichever field a re-run would need first)."""
    if not isinstance(data, dict) or not isinstance(data.get("schema"), str) or \
            data["schema"] not in _SCHEMAS or all(f in data for f in _BINDING_ONLY):
        return
    missing = [f for f in BINDING_FIELDS if f not in data]
    also = f" (also {', '.join(missing[1:])})" if len(missing) > 1 else ""
    raise _bad(missing[0], f"missing{also}: the certificate predates the binding of program, "
                           f"specs and parameters and cannot be checked; re-issue it with "
                           f"roscert certify … --json",
               "a certificate with every binding field: " + ", ".join(BINDING_FIELDS))


def _check_records(data: Mapping[str, Any]) -> None:
    """The record fields hold what roscert writes there (they are not compared, so they must not
    carry anything else): ``created`` an ISO time, ``seconds`` numbers by step, ``versions``
    strings by library, ``files`` file names."""
    def short_str(v: Any) -> bool:
        return isinstance(v, str) and len(v) <= 256

    def number(v: Any) -> bool:
        return (isinstance(v, (int, float)) and not isinstance(v, bool)) or \
            (isinstance(v, str) and len(v) <= 64)

    checks: tuple[tuple[str, Callable[[Any], bool], str], ...] = (
        ("seconds", number, "an object of numbers (seconds by step)"),
        ("versions", short_str, "an object of version strings by library"))
    if "created" in data and not (short_str(data["created"]) and data["created"]):
        raise _bad("created", f"is {_short(data['created'])}", "an ISO 8601 time string")
    for key, ok, allowed in checks:
        if key not in data:
            continue
        v = data[key]
        if key == "seconds" and ok(v):  # one total (an iCreate target)
            continue
        if not isinstance(v, dict) or len(v) > 64:
            raise _bad(key, f"is {_short(v)}", allowed)
        for k, x in v.items():
            if len(k) > 64 or not ok(x):
                raise _bad(f"{key}.{k}", f"is {_short(x)}", allowed)
    if "files" in data:
        v = data["files"]
        if not isinstance(v, list) or len(v) > 1024 or not all(map(short_str, v)):
            raise _bad("files", f"is {_short(v)}", "a list of file names")


def check_certificate(data: Any, *, trust_source: str | os.PathLike[str] | None = None,
                      max_seconds: float | None = None,
                      max_memory_mb: int | None = None) -> CertCheck:
    """Check a certificate's JSON object (module docstring). Malformed input raises
    :class:`~roscert.errors.InputError` naming the field; a certificate issued before the
    binding (:data:`BINDING_FIELDS`) is one too, saying it must be re-issued.

    ``trust_source`` — the folder holding a user's code that the certificate binds: only files
    under it that hash as recorded are read and run (without it, a certificate of a user's CPS
    is not checked: :attr:`CertCheck.not_checked`). The re-run happens in a child process
    (:mod:`roscert._rerun`) when it runs a user's code or when ``max_seconds`` (wall clock) or
    ``max_memory_mb`` (MiB of address space, default
    :data:`~roscert._rerun.DEFAULT_MAX_MEMORY_MB` in a child) is given; running out of either
    is :attr:`CertCheck.not_checked`, never a verdict."""
    from roscert._rerun import DEFAULT_MAX_MEMORY_MB, rerun_in_child

    _check_issued_with_binding(data)
    kind = kind_of(data)
    k = KINDS[kind]
    res = CertCheck(k.name)
    _check_records(data)
    source = None if trust_source is None else Path(trust_source)
    if source is not None and not source.is_dir():
        raise InputError(f"--trust-source {echo(str(source))} is not a directory",
                         field="--trust-source", allowed="the folder holding the user's code")
    inputs = k.inputs(data)
    derived = _check_binding(data, res, source, k.runs_user_code)
    lab = data.get(k.label)
    res.label = lab if isinstance(lab, str) else ""
    if k.runs_user_code and source is None:
        res.not_checked = _NEEDS_SOURCE
    # a user's code runs only once everything it is bound by held; roscert's own re-run goes on
    # (it names the results that changed, too)
    if res.not_checked or (k.runs_user_code and res.failures):
        return res
    request: dict[str, Any] = {"kind": kind, "data": data}
    if k.runs_user_code:
        assert source is not None
        code = _file_gate(inputs, res, source)
        if code is None:
            return res
        request.update(source=base64.b64encode(code).decode("ascii"),
                       source_dir=str(Path(os.path.realpath(source))))
    key = _key(kind, data, inputs, derived)
    fresh = _CACHE.get(key)
    if k.runs_user_code or max_seconds is not None or max_memory_mb is not None:
        outcome = rerun_in_child(request, max_seconds=max_seconds,
                                 max_memory_mb=max_memory_mb or DEFAULT_MAX_MEMORY_MB)
        if outcome.not_checked:
            res.not_checked = outcome.not_checked
            return res
        if outcome.error:
            res.failures.append(("proof", f"re-running the proof failed: {outcome.error}"))
            return res
        fresh = outcome.fresh
    elif fresh is None:
        try:
            fresh = k.rerun(inputs)
        except RoscertError as exc:  # the proof no longer goes through: the claim is void
            res.failures.append(("proof", f"re-running the proof failed: {exc}"))
            return res
        _CACHE[key] = fresh
    assert fresh is not None
    skip = RECORD_FIELDS | set(HASHED_FIELDS)
    for f in sorted(set(fresh) - set(data) - skip):
        raise _bad(f, "missing", "the field roscert writes")
    for f in sorted(set(data) - set(fresh) - RECORD_FIELDS):
        raise _bad(f, "not a field roscert writes in this certificate",
                   "the fields of a " + k.name + " certificate")
    for f in sorted(set(fresh) - skip):
        _compare(f, data[f], fresh[f], res.failures)
    _name_root_cause(k, data, res)
    if "versions" in fresh and data.get("versions") != fresh.get("versions"):
        res.notes.append("library versions differ from this installation (the proof was re-run "
                         "here and its results compared)")
    return res


def _name_root_cause(k: Kind, data: Mapping[str, Any], res: CertCheck) -> None:
    """Put the inputs first when what the program derives from them directly differs: the other
    differences follow from that one (the re-run is computed from the recorded inputs)."""
    given, direct = k.derives
    if not given or not any(f.split("[")[0].split(".")[0] in direct for f, _ in res.failures):
        return
    shown = ", ".join(f"{g} = {_short(data.get(g))}" if not isinstance(data.get(g), dict)
                      else g for g in given)
    n = len(res.failures)
    res.failures.insert(0, (
        " or ".join(given),
        f"the recorded results do not follow from the inputs ({shown}): the program on them "
        f"sends other {' and '.join(direct)}, so the {n} differences below follow from an "
        f"edited input (or the {' and '.join(direct)} were edited)"))


class CertificateNotAccepted(RoscertError):
    """A certificate that :func:`checked_certificate` did not confirm; ``check`` holds why."""

    def __init__(self, check: CertCheck) -> None:
        first = check.failures[0] if check.failures else ("", check.not_checked)
        super().__init__(f"certificate {'INVALID' if check.failures else 'NOT CHECKED'}: "
                         f"{first[0] + ': ' if first[0] else ''}{first[1]}", field=first[0] or
                         "CERT.json", allowed="a certificate that roscert check-cert confirms")
        self.check = check


def checked_certificate(path: str, *, field: str = "--cert",
                        trust_source: str | os.PathLike[str] | None = None,
                        max_seconds: float | None = None,
                        max_memory_mb: int | None = None) -> dict[str, Any]:
    """The certificate at ``path`` — read and checked exactly as ``roscert check-cert`` does
    (:func:`load_json`, :func:`check_certificate`) — for a consumer about to use its numbers
    (``check-trace --cert``, ``run --cert``). Malformed: :class:`InputError` naming ``field``
    or the certificate's field; not confirmed (a failed check, or not checked):
    :class:`CertificateNotAccepted` carrying the :class:`CertCheck`."""
    data = load_json(path, field)
    res = check_certificate(data, trust_source=trust_source, max_seconds=max_seconds,
                            max_memory_mb=max_memory_mb)
    if not res.valid:
        raise CertificateNotAccepted(res)
    assert isinstance(data, dict)
    return data


__all__ = ["BINDING_FIELDS", "HASHED_FIELDS", "KINDS", "MAX_CERT_BYTES", "MAX_DEPTH",
           "MAX_SOURCE_BYTES", "RECORD_FIELDS", "CertCheck", "CertificateNotAccepted", "Kind",
           "check_certificate", "checked_certificate", "is_source_label", "is_user_label",
           "kind_of", "label_path", "load_json", "parse_json"]
