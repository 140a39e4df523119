"""Certificate integrity (``roscert check-cert CERT.json``): is this certificate still the one
roscert would issue?

Every certificate binds four items (:func:`roscert.verify.binding`,
``docs/certificate-format.md`` §1): the program's source (``program_modules`` /
``program_sha256``), the specs' source (``specs_modules`` / ``specs_sha256``), the parameters
(``params`` / ``params_sha256``) and ``roscert_version``. :func:`check_certificate`

1. re-derives the bound items from what the certificate names, **before anything runs**: the
   version against the installed one, each hash from the listed source files (roscert's modules
   found with :func:`importlib.util.find_spec`, a user's file by its recorded absolute path),
   the parameters against their hash;
2. re-runs the proof for the certificate's kind (:data:`KINDS`) with the certificate's own inputs
   and settings — a target or region of the iCreate program, the train (reachability and the
   z3/cvc5 inductive invariant, witness, campaign), the two-robot pair, or a user's CPS
   (re-imported only from the recorded path, only if the file still hashes to the recorded
   ``origin.sha256`` and the program and specs hashes held, and loaded from exactly the bytes
   that were hashed);
3. compares every field of the re-derived certificate with the recorded one, numbers as the
   exact strings recorded (rationals ``"p/q"``, outward decimals). ``created``, ``seconds``,
   ``versions`` and ``files`` are records, not claims; a different library version is a note.

A failed check is a :class:`CertCheck` failure ``(field, reason)``; a certificate that is not
well-formed (not JSON, unknown schema, a missing field, a field of the wrong type — a box that is
not a box, an interval end that is not a rational) is an :class:`~roscert.errors.InputError`
naming the field.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert._checks import MAX_DECIMAL_EXPONENT, parse_rational
from roscert.errors import InputError, RoscertError

#: fields that record how and when a certificate was made, not what it claims (``files``: the
#: pictures ``--out`` wrote)
RECORD_FIELDS = frozenset({"created", "seconds", "versions", "files"})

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

    @property
    def valid(self) -> bool:
        return not self.failures


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."


def _bad(path: str, what: str, allowed: str) -> InputError:
    return InputError(f"certificate field {path}: {what}", field=path, allowed=allowed)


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


def load_json(path: str) -> Any:
    """Read a certificate file: JSON without ``NaN``/``Infinity``; anything else is an
    :class:`InputError`."""
    def no_constant(name: str) -> Any:
        raise ValueError(f"{name} is not a JSON number")

    from roscert._io import read_input_text

    text = read_input_text(path, field="CERT.json", allowed="a certificate JSON file")
    try:
        return json.loads(text, parse_constant=no_constant)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{path}: not JSON ({exc})", field="CERT.json",
                         allowed="a certificate JSON file (roscert certify … --json)") from None


# -- step 1: the bound items ------------------------------------------------------------------

def label_path(label: str) -> Path | None:
    """The source file a certificate's module label names (``None``: roscert has no such
    module). roscert's modules by name (their file found without running them, except for
    importing the packages above them, which are roscert's), any other by absolute path."""
    from roscert.verify import is_roscert_module_name

    if is_roscert_module_name(label):
        try:
            spec = importlib.util.find_spec(label)
        except (ImportError, ValueError):
            return None
        return Path(spec.origin) if spec is not None and spec.origin else None
    return Path(label)


def _check_binding(data: Mapping[str, Any], res: CertCheck) -> list[str]:
    """Step 1; returns the re-derived source hashes (program, specs)."""
    from roscert import __version__
    from roscert.verify import files_sha256, is_roscert_module_name, json_sha256

    derived: list[str] = []
    version = _get(data, "roscert_version", str, "the version string roscert wrote")
    if version != __version__:
        res.failures.append(("roscert_version", f"issued by roscert {_short(version)}, this is "
                                                f"roscert {__version__}"))
    for part, what in (("program", "the program source"), ("specs", "the specs' source")):
        labels = _get(data, f"{part}_modules", list, "a list of module names / absolute paths")
        digest = _get(data, f"{part}_sha256", str, "64 lowercase hex digits")
        if not _HEX64.fullmatch(digest):
            raise _bad(f"{part}_sha256", f"{_short(digest)} is not a sha256", "64 hex digits")
        paths: list[Path] = []
        derived.append("")
        for i, lab in enumerate(labels):
            where = f"{part}_modules[{i}]"
            if not isinstance(lab, str) or not (is_roscert_module_name(lab)
                                                or Path(lab).is_absolute()):
                raise _bad(where, f"is {_short(lab)}",
                           "a roscert module name or an absolute file path")
            p = label_path(lab)
            if p is None or not p.is_file():
                res.failures.append((where, f"{lab} is not installed / not a file here"))
                break
            paths.append(p)
        else:
            try:
                fresh = files_sha256(paths)
            except OSError as exc:
                res.failures.append((f"{part}_modules", f"cannot read a source: {exc.strerror}"))
                continue
            derived[-1] = fresh
            if fresh != digest:
                res.failures.append((f"{part}_sha256", f"{what} changed since the certificate "
                                     f"was issued (sha256 of {part}_modules is {fresh[:12]}…, "
                                     f"the certificate says {digest[:12]}…)"))
    params = _get(data, "params", dict, "the params object roscert wrote")
    digest = _get(data, "params_sha256", str, "64 lowercase hex digits")
    if json_sha256(params) != digest:
        res.failures.append(("params_sha256", "the parameters do not hash to params_sha256 "
                                              "(edited after the certificate was issued)"))
    return derived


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
    path = _get(o, "path", str, "the absolute path of the .py file", "origin.")
    name = _get(o, "name", str, "the name of its CertifiableSystem", "origin.")
    digest = _get(o, "sha256", str, "64 lowercase hex digits", "origin.")
    if not (Path(path).is_absolute() and path.endswith(".py")) or not name.isidentifier() or \
            not _HEX64.fullmatch(digest):
        raise _bad("origin", f"{_short(path)}:{_short(name)} sha256 {_short(digest)}",
                   "an absolute FILE.py path, an identifier and a sha256")
    return path, name, digest


def _file_gate(inputs: Any, res: CertCheck) -> bytes | None:
    """The bytes of the user's file if it still hashes to ``origin.sha256`` (else a failure:
    it is not run)."""
    from roscert._io import read_input_bytes
    from roscert.verify import files_sha256

    path, _, digest = inputs
    try:
        source = read_input_bytes(path, field="origin.path", allowed="the user's .py file")
    except InputError as exc:
        res.failures.append(("origin.path", f"{exc}; not run"))
        return None
    if files_sha256([path], contents=[source]) != digest:
        res.failures.append(("origin.sha256", f"{path} changed since the certificate was "
                                              f"issued (sha256 mismatch); not run"))
        return None
    return source


def _file_rerun(inputs: Any) -> dict[str, Any]:
    from roscert.cli._user_cps import _certify_user, load_system

    path, name, digest, source = inputs
    spec = f"{path}:{name}"
    cert = _certify_user(spec, load_system(spec, source=source))
    from roscert.certify import SystemCertificate

    if not isinstance(cert, SystemCertificate):
        raise InputError(f"{spec}: certify() now returns a {type(cert).__name__}",
                         field="origin", allowed="a CertifiableSystem")
    cert = dataclasses.replace(cert, origin={"kind": "file", "path": path, "name": name,
                                             "sha256": digest})
    return cert.to_json()


KINDS: dict[str, Kind] = {
    "icreate": Kind("icreate target", _target_inputs, _target_rerun),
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
    than ``null``), a missing field or a non-rational where roscert writes a rational is
    malformed (:class:`InputError`); a different value is a failure naming the field."""
    if got is None or want is None:
        if got != want:
            out.append((path, f"certificate says {_short(got)}, re-derived {_short(want)}"))
        return
    if isinstance(want, dict):
        if not isinstance(got, dict):
            raise _bad(path, f"is {_short(got)}", "an object")
        for k in sorted(set(want) - set(got) - RECORD_FIELDS):
            raise _bad(f"{path}.{k}", "missing", "the field roscert writes")
        for k in sorted(set(got) | set(want)):
            if k in RECORD_FIELDS:
                continue
            if k not in want:
                out.append((f"{path}.{k}", "not a field roscert issues"))
            else:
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


def check_certificate(data: Any) -> CertCheck:
    """Check a certificate's JSON object (module docstring). Malformed input raises
    :class:`~roscert.errors.InputError` naming the field; a certificate issued before the
    binding (:data:`BINDING_FIELDS`) is one too, saying it must be re-issued."""
    _check_issued_with_binding(data)
    kind = kind_of(data)
    k = KINDS[kind]
    res = CertCheck(k.name)
    inputs = k.inputs(data)
    derived = _check_binding(data, res)
    lab = data.get(k.label)
    res.label = lab if isinstance(lab, str) else ""
    if k.runs_user_code:
        source = _file_gate(inputs, res)
        if source is None or res.failures:  # never run code the certificate does not name
            if source is not None:
                res.failures.append(("origin", "the bound items did not hold; the file was "
                                               "not run"))
            return res
        inputs = (*inputs, source)
    key = _key(kind, data, inputs, derived)
    fresh = _CACHE.get(key)
    if fresh is None:
        try:
            fresh = k.rerun(inputs)
        except RoscertError as exc:  # the proof no longer goes through: the claim is void
            res.failures.append(("proof", f"re-running the proof failed: {exc}"))
            return res
        _CACHE[key] = fresh
    skip = RECORD_FIELDS | set(HASHED_FIELDS)
    for f in sorted(set(fresh) - set(data) - skip):
        raise _bad(f, "missing", "the field roscert writes")
    for f in sorted(set(data) | set(fresh)):
        if f in skip:
            continue
        if f not in fresh:
            res.failures.append((f, "not a field roscert issues"))
        else:
            _compare(f, data[f], fresh[f], res.failures)
    if "versions" in fresh and data.get("versions") != fresh.get("versions"):
        res.notes.append("library versions differ from this installation (the proof was re-run "
                         "here and its results compared)")
    return res


__all__ = ["BINDING_FIELDS", "HASHED_FIELDS", "KINDS", "RECORD_FIELDS", "CertCheck", "Kind", "check_certificate",
           "kind_of", "label_path", "load_json"]
