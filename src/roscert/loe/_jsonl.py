"""Traces as JSON Lines: one header line with the schema version, then one event per line.

Exact rationals are written as ``"p/q"`` strings (never floats); payloads go through a small codec
registry keyed by the topic's payload type (built in: ``Fraction``, ``int``, ``bool``, ``str``,
``Cart2D`` and ``Polar2D`` of rationals; add more with :func:`register_payload_codec`).
Writing is atomic (temporary file, ``fsync``, rename); reading streams and names the line and
field of anything malformed.

An event line (keys in this order)::

    {"loc": "ctrl", "index": 3, "time": "7/2", "kind": "send", "start_index": 0,
     "cause": ["ctrl", 2], "topic": "motor", "type": "fraction", "payload": "-1/1",
     "delay": "1/2"}

``loc`` is a string, an integer, a boolean or a list of those (read back as a tuple);
``cause`` is ``null`` or ``[loc, index]``; ``start_index`` is ``null`` for receives.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert._io import atomic_writer, open_input
from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe._axioms import iter_trace_by_time
from roscert.loe._core import Event, EventKind, EventRef, Header, Loc, Message, Topic, Trace

FORMAT = "roscert.trace"
SCHEMA_VERSION = 1

_RAT = re.compile(r"-?[0-9]+(/[0-9]+)?")


def encode_rational(q: Fraction | int) -> str:
    """``"p/q"`` for an exact rational (an ``int`` or ``Fraction``; ``bool`` and floats refused)."""
    if isinstance(q, bool) or not isinstance(q, (int, Fraction)):
        raise InputError(f"expected an exact rational, got {q!r}", field="rational",
                         allowed="int or fractions.Fraction")
    f = Fraction(q)
    return f"{f.numerator}/{f.denominator}"


def decode_rational(s: Any, name: str = "rational") -> Fraction:
    """Parse ``"p/q"`` or ``"p"`` (``q > 0``, ASCII digits, at most
    :data:`~roscert._checks.MAX_RATIONAL_DIGITS` each, so it can be printed again) exactly;
    anything else is an :class:`InputError`."""
    from roscert._checks import MAX_RATIONAL_DIGITS, echo

    if not isinstance(s, str) or len(s) > 2 * MAX_RATIONAL_DIGITS + 2 or not _RAT.fullmatch(s):
        raise InputError(f"{name} must be a rational string \"p/q\", got {echo(s)}", field=name,
                         allowed=f'"p/q" with integers p, q > 0 of at most '
                                 f'{MAX_RATIONAL_DIGITS} digits')
    num, _, den = s.partition("/")
    sign, num = (-1, num[1:]) if num.startswith("-") else (1, num)
    num, den = num.lstrip("0") or "0", (den.lstrip("0") or "0") if den else "1"
    if max(len(num), len(den)) > MAX_RATIONAL_DIGITS:  # int() counts leading zeros too
        raise InputError(f"{name} has too many digits ({len(s)} characters)", field=name,
                         allowed=f"p and q of at most {MAX_RATIONAL_DIGITS} digits")
    p, q = sign * int(num), int(den)
    if q == 0:
        raise InputError(f"{name} has denominator 0", field=name, allowed="q > 0")
    return Fraction(p, q)


@dataclass(frozen=True, slots=True)
class PayloadCodec:
    """How payloads of one Python type go to JSON and back: ``name`` is written in the file,
    ``encode`` maps a payload to a JSON value, ``decode`` inverts it (raising
    :class:`InputError` on malformed input)."""

    name: str
    py_type: type
    encode: Callable[[Any], Any]
    decode: Callable[[Any], Any]


_BY_TYPE: dict[type, PayloadCodec] = {}
_BY_NAME: dict[str, PayloadCodec] = {}


def register_payload_codec(py_type: type, name: str, encode: Callable[[Any], Any],
                           decode: Callable[[Any], Any]) -> PayloadCodec:
    """Register how payloads of topics with ``payload_type == py_type`` are written. ``name``
    identifies the codec in files and must be unique; registering the same type again replaces
    its codec (so a program can refine a built-in)."""
    if not isinstance(name, str) or not name:
        raise InputError("codec name must be a non-empty string", field="name",
                         allowed="non-empty str")
    other = _BY_NAME.get(name)
    if other is not None and other.py_type is not py_type:
        raise InputError(f"codec name {name!r} is already used for {other.py_type.__name__}",
                         field="name", allowed="a name not yet registered")
    codec = PayloadCodec(name, py_type, encode, decode)
    old = _BY_TYPE.get(py_type)
    if old is not None:
        _BY_NAME.pop(old.name, None)
    _BY_TYPE[py_type] = codec
    _BY_NAME[name] = codec
    return codec


def payload_codec(py_type: type) -> PayloadCodec:
    """The registered codec for ``py_type``."""
    try:
        return _BY_TYPE[py_type]
    except KeyError:
        raise InputError(f"no payload codec for type {py_type.__name__}", field="payload_type",
                         allowed=", ".join(sorted(t.__name__ for t in _BY_TYPE))) from None


def _expect(cond: bool, what: str, value: Any, allowed: str) -> None:
    if not cond:
        raise InputError(f"{what}: got {value!r}", field="payload", allowed=allowed)


def _dec_int(v: Any) -> int:
    _expect(isinstance(v, int) and not isinstance(v, bool), "int payload", v, "JSON integer")
    return int(v)


def _enc_int(v: Any) -> int:
    _expect(isinstance(v, int) and not isinstance(v, bool), "int payload", v, "int")
    return int(v)


def _dec_bool(v: Any) -> bool:
    _expect(isinstance(v, bool), "bool payload", v, "true or false")
    return bool(v)


def _dec_str(v: Any) -> str:
    _expect(isinstance(v, str), "str payload", v, "JSON string")
    return str(v)


def _pair_codec(cls: type, a: str, b: str) -> tuple[Callable[[Any], Any], Callable[[Any], Any]]:
    def enc(v: Any) -> dict[str, str]:
        return {a: encode_rational(getattr(v, a)), b: encode_rational(getattr(v, b))}

    def dec(v: Any) -> Any:
        _expect(isinstance(v, dict) and set(v) == {a, b}, f"{cls.__name__} payload", v,
                f'{{"{a}": "p/q", "{b}": "p/q"}}')
        return cls(decode_rational(v[a], f"payload.{a}"), decode_rational(v[b], f"payload.{b}"))

    return enc, dec


register_payload_codec(Fraction, "fraction", encode_rational,
                       lambda v: decode_rational(v, "payload"))
register_payload_codec(int, "int", _enc_int, _dec_int)
register_payload_codec(bool, "bool", lambda v: _dec_bool(v), _dec_bool)
register_payload_codec(str, "str", lambda v: _dec_str(v), _dec_str)
register_payload_codec(Cart2D, "Cart2D", *_pair_codec(Cart2D, "x", "y"))
register_payload_codec(Polar2D, "Polar2D", *_pair_codec(Polar2D, "rad", "theta"))


def _enc_loc(loc: Loc) -> Any:
    if isinstance(loc, (str, int)):  # bool is an int
        return loc
    if isinstance(loc, tuple):
        return [_enc_loc(x) for x in loc]
    raise InputError(f"location {loc!r} cannot be written", field="event.loc",
                     allowed="str, int, bool or tuples of those")


#: deepest nesting of a location's lists (``["robot", ["wheel", 1]]`` is 2)
MAX_LOC_DEPTH = 16


def _dec_loc(v: Any, depth: int = 0) -> Loc:
    if isinstance(v, (str, int)):
        return v
    if isinstance(v, list):
        if depth >= MAX_LOC_DEPTH:
            raise InputError(f"location nested deeper than {MAX_LOC_DEPTH} lists", field="loc",
                             allowed=f"string, integer, boolean or list, at most {MAX_LOC_DEPTH} "
                                     "levels deep")
        return tuple(_dec_loc(x, depth + 1) for x in v)
    from roscert._checks import echo

    raise InputError(f"bad location {echo(v)}", field="loc",
                     allowed="string, integer, boolean or list")


def event_to_json(e: Event) -> dict[str, Any]:
    """The JSON object of one event line."""
    m = e.message
    codec = payload_codec(m.topic.payload_type)
    return {
        "loc": _enc_loc(e.loc),
        "index": e.index,
        "time": encode_rational(e.time),
        "kind": e.kind.value,
        "start_index": e.start_index,
        "cause": None if e.cause is None else [_enc_loc(e.cause.loc), e.cause.index],
        "topic": m.topic.name,
        "type": codec.name,
        "payload": codec.encode(m.payload),
        "delay": encode_rational(m.header.delay),
    }


_KEYS = frozenset(("loc", "index", "time", "kind", "start_index", "cause", "topic", "type",
                   "payload", "delay"))
_KINDS = {k.value: k for k in EventKind}


class _Decoder:
    """Event decoding with a cache of topics, so equal topics are one object."""

    def __init__(self) -> None:
        self._topics: dict[tuple[str, str], Topic] = {}

    def event(self, obj: Any) -> Event:
        if not isinstance(obj, dict):
            raise InputError("an event line must be a JSON object", field="event",
                             allowed="JSON object")
        if obj.keys() != _KEYS:
            self._bad_keys(obj)
        return self._fields(obj)

    @staticmethod
    def _bad_keys(obj: dict[str, Any]) -> None:
        missing = _KEYS - obj.keys()
        if missing:
            name = sorted(missing)[0]
            raise InputError(f"missing field {name!r}", field=name, allowed="present")
        extra = obj.keys() - _KEYS
        if extra:
            name = sorted(extra)[0]
            raise InputError(f"unknown field {name!r}", field=name,
                             allowed=", ".join(sorted(_KEYS)))

    def _fields(self, obj: dict[str, Any]) -> Event:
        index = obj["index"]
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise InputError(f"index must be an integer >= 0, got {index!r}", field="index",
                             allowed="integer >= 0")
        kind = _KINDS.get(obj["kind"]) if isinstance(obj["kind"], str) else None
        if kind is None:
            raise InputError(f"kind must be send or receive, got {obj['kind']!r}", field="kind",
                             allowed="send, receive")
        si = obj["start_index"]
        if si is not None and (isinstance(si, bool) or not isinstance(si, int) or si < 0):
            raise InputError(f"start_index must be null or an integer >= 0, got {si!r}",
                             field="start_index", allowed="null or integer >= 0")
        c = obj["cause"]
        cause = None
        if c is not None:
            if (not isinstance(c, list) or len(c) != 2 or isinstance(c[1], bool)
                    or not isinstance(c[1], int) or c[1] < 0):
                raise InputError(f"cause must be null or [loc, index], got {c!r}", field="cause",
                                 allowed="null or [loc, integer >= 0]")
            cause = EventRef(_dec_loc(c[0]), c[1])
        tname, cname = obj["topic"], obj["type"]
        if not isinstance(tname, str):
            raise InputError(f"topic must be a string, got {tname!r}", field="topic",
                             allowed="string")
        codec = _BY_NAME.get(cname) if isinstance(cname, str) else None
        if codec is None:
            raise InputError(f"unknown payload type {cname!r}", field="type",
                             allowed=", ".join(sorted(_BY_NAME)))
        topic = self._topics.get((tname, cname))
        if topic is None:
            topic = self._topics[(tname, cname)] = Topic(tname, codec.py_type)
        payload = codec.decode(obj["payload"])
        delay = decode_rational(obj["delay"], "delay")
        time = decode_rational(obj["time"], "time")
        msg = Message(topic, payload, Header(delay))
        return Event(_dec_loc(obj["loc"]), index, time, kind, msg, si, cause)


def _header_line() -> str:
    return json.dumps({"format": FORMAT, "version": SCHEMA_VERSION}) + "\n"


def write_jsonl(trace: Trace | Iterable[Event], path: str | os.PathLike[str]) -> int:
    """Write ``trace`` (a :class:`Trace`, written in time order, or any iterable of events, written
    as given) to ``path`` as JSON Lines, atomically (:func:`roscert._io.atomic_writer`: a
    temporary file in the same directory is written, flushed, ``fsync``-ed and renamed over
    ``path``). Returns the number of events."""
    events = iter_trace_by_time(trace) if isinstance(trace, Trace) else iter(trace)
    n = 0
    dumps = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False).encode
    with atomic_writer(path) as f:
        f.write(_header_line())
        batch: list[str] = []
        for e in events:
            batch.append(dumps(event_to_json(e)))
            n += 1
            if len(batch) >= 4096:
                f.write("\n".join(batch) + "\n")
                batch.clear()
        if batch:
            f.write("\n".join(batch) + "\n")
    return n


def iter_jsonl(path: str | os.PathLike[str]) -> Iterator[Event]:
    """Stream the events of a JSON Lines trace file one at a time (constant memory).
    Raises :class:`InputError` naming the line number and field of the first malformed line."""
    p = Path(path)
    with open_input(p, field="path", allowed="a readable trace file") as f:
        yield from iter_jsonl_lines(f, str(p))


def iter_jsonl_lines(lines: Iterable[bytes], name: str = "<trace>") -> Iterator[Event]:
    """The events of a trace given as its lines (UTF-8 bytes, e.g. an open binary file); ``name``
    prefixes error messages. Every malformed line — bad UTF-8, bad JSON, nesting too deep, a bad
    field — is an :class:`InputError` naming the line and the field."""
    dec = _Decoder()
    it = iter(lines)
    head = _json_line(next(it, b""), 1, name, header=True)
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise InputError(f"{name}: line 1 is not a {FORMAT} header", field="line 1: format",
                         allowed=f'{{"format": "{FORMAT}", "version": {SCHEMA_VERSION}}}')
    if head.get("version") != SCHEMA_VERSION:
        raise InputError(f"{name}: line 1: schema version {head.get('version')!r} is not "
                         "supported", field="line 1: version", allowed=str(SCHEMA_VERSION))
    for lineno, raw in enumerate(it, start=2):
        if not raw.strip():
            continue
        obj = _json_line(raw, lineno, name)
        try:
            yield dec.event(obj)
        except InputError as err:
            raise InputError(f"{name}: line {lineno}: {err}",
                             field=f"line {lineno}: {err.field}", allowed=err.allowed
                             ) from None


def _json_line(raw: bytes, lineno: int, name: str, *, header: bool = False) -> Any:
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as err:
        why = f"not UTF-8 ({err.reason} at byte {err.start})"
    except RecursionError:
        why = "JSON nested too deeply"
    except ValueError as err:  # JSONDecodeError, and ints beyond Python's digit limit
        why = f"not JSON ({err})"
    if header:
        return None  # reported as "not a header"
    raise InputError(f"{name}: line {lineno}: {why}", field=f"line {lineno}",
                     allowed="one JSON object per line (UTF-8)")


def read_jsonl(path: str | os.PathLike[str]) -> Trace:
    """Load a whole JSON Lines trace file into a :class:`Trace`."""
    return Trace(iter_jsonl(path))
