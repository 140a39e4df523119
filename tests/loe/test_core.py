from fractions import Fraction

import pytest

from roscert.errors import InputError
from roscert.geometry import Cart2D
from roscert.loe import Event, EventKind, EventRef, Topic, Trace, mk_delayed_mesg, mk_imm_mesg

TARGET = Topic("targetpos", Cart2D)


def test_message_payload_on_topic() -> None:
    m = mk_imm_mesg(TARGET, Cart2D(Fraction(1), Fraction(1)))
    assert m.delay == 0
    assert m.payload_on(TARGET) == Cart2D(1, 1)
    assert m.payload_on(Topic("other", Cart2D)) is None


def test_header_rejects_negative_and_float_delays() -> None:
    with pytest.raises(InputError, match="delay"):
        mk_delayed_mesg(TARGET, Cart2D(0, 1), -1)
    with pytest.raises(InputError, match="exact rational"):
        mk_delayed_mesg(TARGET, Cart2D(0, 1), 0.5)  # type: ignore[arg-type]


def test_delayed_message_fast_path_equals_the_validated_constructor() -> None:
    from roscert.loe import Header, Message

    for d in (Fraction(0), Fraction(1571, 1000), 3):
        m = mk_delayed_mesg(TARGET, Cart2D(0, 1), d)
        assert m == Message(TARGET, Cart2D(0, 1), Header(Fraction(d)))
        assert type(m.delay) is Fraction and type(m.header) is Header
        assert hash(m) == hash(Message(TARGET, Cart2D(0, 1), Header(Fraction(d))))
    with pytest.raises(InputError, match="header.delay must be >= 0"):
        mk_delayed_mesg(TARGET, Cart2D(0, 1), Fraction(-1, 3))
    with pytest.raises(InputError, match="exact rational"):
        mk_delayed_mesg(TARGET, Cart2D(0, 1), True)
    # payload_on compares by value when the topic is another, equal object
    assert mk_imm_mesg(TARGET, 5).payload_on(Topic("targetpos", Cart2D)) == 5


def test_trace_groups_and_sorts_per_location() -> None:
    m = mk_imm_mesg(TARGET, Cart2D(1, 2))
    e1 = Event("sw", 1, Fraction(3), EventKind.SEND, m, start_index=0, cause=EventRef("sw", 0))
    e0 = Event("sw", 0, Fraction(2), EventKind.RECEIVE, m)
    x0 = Event("ext", 0, Fraction(1), EventKind.SEND, m, start_index=0)
    tr = Trace([e1, x0, e0])
    assert [e.index for e in tr.at("sw")] == [0, 1]
    assert tr.get(EventRef("sw", 1)) is e1
    assert tr.get(EventRef("sw", 7)) is None
    assert [e.loc for e in tr.by_time()] == ["ext", "sw", "sw"]
    assert len(tr) == 3
    assert tr == Trace([e0, e1, x0])


def test_send_requires_start_index() -> None:
    m = mk_imm_mesg(TARGET, Cart2D(1, 2))
    with pytest.raises(InputError, match="start_index"):
        Event("sw", 0, Fraction(0), EventKind.SEND, m)
