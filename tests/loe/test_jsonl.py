from __future__ import annotations

import json
from fractions import Fraction as F
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from loe_traces import build_events

from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import (
    Event,
    EventKind,
    EventRef,
    Header,
    Message,
    Topic,
    Trace,
    check_event_axioms_stream,
    iter_jsonl,
    read_jsonl,
    register_payload_codec,
    write_jsonl,
)

rats = st.fractions(max_denominator=10**12).filter(lambda q: q >= 0)
signed = st.fractions(max_denominator=10**9)
TOPICS: dict[type, Topic] = {
    F: Topic("q", F), int: Topic("n", int), bool: Topic("b", bool), str: Topic("s", str),
    Cart2D: Topic("target", Cart2D), Polar2D: Topic("cmd", Polar2D),
}
payloads = st.one_of(
    signed.map(lambda q: (F, q)),
    st.integers(-(10**30), 10**30).map(lambda n: (int, n)),
    st.booleans().map(lambda b: (bool, b)),
    st.text(max_size=12).map(lambda s: (str, s)),
    st.tuples(signed, signed).map(lambda p: (Cart2D, Cart2D(*p))),
    st.tuples(signed, signed).map(lambda p: (Polar2D, Polar2D(*p))),
)
locs = st.one_of(st.text(min_size=1, max_size=6), st.integers(0, 5),
                 st.tuples(st.just("PROXSENSOR"), st.booleans()))


@st.composite
def events(draw: st.DrawFn) -> Event:
    ty, p = draw(payloads)
    send = draw(st.booleans())
    cause = draw(st.none() | st.tuples(locs, st.integers(0, 50)).map(lambda c: EventRef(*c)))
    return Event(draw(locs), draw(st.integers(0, 10**6)), draw(rats),
                 EventKind.SEND if send else EventKind.RECEIVE,
                 Message(TOPICS[ty], p, Header(draw(rats))),
                 start_index=draw(st.integers(0, 9)) if send else None, cause=cause)


@settings(max_examples=60, deadline=None)
@given(st.lists(events(), max_size=8))
def test_round_trip_is_identical(tmp_path_factory: pytest.TempPathFactory, evs: list[Event]) -> None:
    path = tmp_path_factory.mktemp("rt") / "t.jsonl"
    assert write_jsonl(evs, path) == len(evs)
    back = list(iter_jsonl(path))
    assert back == evs
    for a, b in zip(back, evs, strict=True):
        assert type(a.message.payload) is type(b.message.payload) or isinstance(
            b.message.payload, int)
    assert read_jsonl(path) == Trace(evs)


def test_trace_file_streams_into_checker(tmp_path: Path) -> None:
    tr = Trace(build_events(3))
    path = tmp_path / "run.jsonl"
    write_jsonl(tr, path)
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"format": "roscert.trace", "version": 1}
    assert '"time":"1/1"' in lines[1]
    assert read_jsonl(path) == tr
    assert check_event_axioms_stream(iter_jsonl(path), F(1, 5), horizon=F(2)) == []


def _bad(tmp_path: Path, lines: list[str]) -> InputError:
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as ei:
        list(iter_jsonl(path))
    return ei.value


def test_bad_files_name_line_and_field(tmp_path: Path) -> None:
    good = Trace(build_events(1))
    path = tmp_path / "g.jsonl"
    write_jsonl(good, path)
    head, first, *rest = path.read_text().splitlines()
    obj = json.loads(first)

    def with_(**kw: object) -> str:
        return json.dumps({**obj, **kw})

    err = _bad(tmp_path, [head, first, with_(time="0.5")])
    assert err.field == "line 3: time" and "line 3" in str(err)
    err = _bad(tmp_path, [head, with_(time="-1/2")])
    assert err.field == "line 2: event.time"
    err = _bad(tmp_path, [head, with_(time="1/0")])
    assert err.field == "line 2: time"
    err = _bad(tmp_path, [head, with_(kind="deq")])
    assert err.field == "line 2: kind"
    err = _bad(tmp_path, [head, with_(type="float")])
    assert err.field == "line 2: type"
    err = _bad(tmp_path, [head, with_(payload=1.5)])
    assert err.field == "line 2: payload"
    err = _bad(tmp_path, [head, with_(extra=1)])
    assert err.field == "line 2: extra"
    err = _bad(tmp_path, [head, "{not json"])
    assert err.field == "line 2"
    err = _bad(tmp_path, [json.dumps({"format": "roscert.trace", "version": 99}), first])
    assert err.field == "line 1: version"
    err = _bad(tmp_path, [first])
    assert err.field == "line 1: format"


def test_write_is_atomic_on_failure(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    write_jsonl(Trace(build_events(1)), path)
    before = path.read_bytes()
    odd = Event("x", 0, F(1), EventKind.RECEIVE, Message(Topic("z", complex), 1j))
    with pytest.raises(InputError):
        write_jsonl([*build_events(1), odd], path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["t.jsonl"]


def test_register_payload_codec(tmp_path: Path) -> None:
    class Twist:
        def __init__(self, v: F) -> None:
            self.v = v

        def __eq__(self, other: object) -> bool:
            return isinstance(other, Twist) and other.v == self.v

        __hash__ = None  # type: ignore[assignment]

    register_payload_codec(Twist, "test.Twist", lambda t: str(t.v), lambda s: Twist(F(s)))
    e = Event("m", 0, F(1), EventKind.RECEIVE, Message(Topic("tw", Twist), Twist(F(1, 3))))
    write_jsonl([e], tmp_path / "tw.jsonl")
    assert list(iter_jsonl(tmp_path / "tw.jsonl")) == [e]
    with pytest.raises(InputError) as ei:
        register_payload_codec(complex, "test.Twist", str, complex)
    assert ei.value.field == "name"
