"""Topics, messages and events: the data of the Logic of Events (spec §1.2, §1.4)."""

from __future__ import annotations

import enum
from collections.abc import Hashable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert._checks import exact_rational
from roscert.errors import InputError

Loc = Hashable
"""A location (agent) name; any hashable value, usually a ``str``."""

_ZERO = Fraction(0)


@dataclass(frozen=True, slots=True)
class Topic:
    """A topic (ROSCoq ``Topic`` with ``topicType``): a ``name`` and the Python type of its payload."""

    name: str
    payload_type: type

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True, slots=True)
class Header:
    """A message header (ROSCoq ``Header``): ``delay`` in seconds, an exact non-negative rational,
    how long to wait beyond the earliest possible sending time before sending."""

    delay: Fraction = Fraction(0)

    def __post_init__(self) -> None:
        if not isinstance(self.delay, Fraction):
            object.__setattr__(self, "delay", exact_rational(self.delay, "header.delay"))
        if self.delay < 0:
            raise InputError(f"header.delay must be >= 0, got {self.delay}", field="header.delay",
                             allowed="rational >= 0")


@dataclass(frozen=True, slots=True)
class Message:
    """A message (ROSCoq ``Message``): a ``topic``, a ``payload`` of the topic's type, a ``header``."""

    topic: Topic
    payload: Any
    header: Header = field(default_factory=Header)

    @property
    def delay(self) -> Fraction:
        """The requested delay of this message, seconds."""
        return self.header.delay

    def payload_on(self, topic: Topic) -> Any | None:
        """ROSCoq ``getPayload tp m``: the payload if this message is on ``topic``, else ``None``."""
        t = self.topic
        # identity first: a handler's topic is usually the very object the message was made with
        return self.payload if t is topic or t == topic else None


# Fast construction for values already validated (a handler's hot path builds four messages per
# target; the dataclass __init__ and __post_init__ cost ~1 µs each). Frozen slots dataclasses
# are written through their member descriptors, as dataclasses' own __init__ does.
_new = object.__new__
_set_delay = Header.__dict__["delay"].__set__
_set_topic = Message.__dict__["topic"].__set__
_set_payload = Message.__dict__["payload"].__set__
_set_header = Message.__dict__["header"].__set__


def mk_imm_mesg(topic: Topic, payload: Any) -> Message:
    """ROSCoq ``mkImmMesg``: a message with delay 0."""
    return mk_delayed_mesg(topic, payload, _ZERO)


def mk_delayed_mesg(topic: Topic, payload: Any, delay: Fraction | int) -> Message:
    """ROSCoq ``mkDelayedMesg``: a message to be sent ``delay`` seconds late."""
    if type(delay) is Fraction and delay.numerator >= 0:
        # the common case, already exact and >= 0: Message(topic, payload, Header(delay)) built
        # without re-validating
        h = _new(Header)
        _set_delay(h, delay)
        m = _new(Message)
        _set_topic(m, topic)
        _set_payload(m, payload)
        _set_header(m, h)
        return m
    return Message(topic, payload, Header(exact_rational(delay, "delay")))


class EventKind(enum.Enum):
    """ROSCoq ``EventKind``: ``SEND`` (``sendEvt``) or ``RECEIVE`` (``deqEvt``, the start of processing)."""

    SEND = "send"
    RECEIVE = "receive"


@dataclass(frozen=True, slots=True)
class EventRef:
    """A reference to an event by location and local index."""

    loc: Loc
    index: int


@dataclass(frozen=True, slots=True)
class Event:
    """An event (ROSCoq ``EventType``/``EventOrdering`` fields).

    * ``loc`` — ``eLoc``: the agent where it happens (the sender for a send, the receiver for a receive);
    * ``index`` — ``eLocIndex``: position in that location's sequence, from 0;
    * ``time`` — ``eTime``: physical time in seconds, an exact rational ``>= 0``;
    * ``kind`` — ``eKind``; ``message`` — ``eMesg``;
    * ``start_index`` — for a send, ``startIndex``: its position in the handler's output block;
    * ``cause`` — for a send, the triggering receive at the same location; for a receive, the send
      that delivered it (``causedBy``); ``None`` when unknown (e.g. an external agent's send).
    """

    loc: Loc
    index: int
    time: Fraction
    kind: EventKind
    message: Message
    start_index: int | None = None
    cause: EventRef | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.time, Fraction):
            object.__setattr__(self, "time", exact_rational(self.time, "event.time"))
        if self.time < 0:
            raise InputError(f"event.time must be >= 0, got {self.time}", field="event.time",
                             allowed="rational >= 0")
        if self.index < 0:
            raise InputError(f"event.index must be >= 0, got {self.index}", field="event.index",
                             allowed="integer >= 0")
        if self.kind is EventKind.SEND and self.start_index is None:
            raise InputError("a send event needs start_index", field="event.start_index",
                             allowed="integer >= 0 for sends")

    @property
    def ref(self) -> EventRef:
        return EventRef(self.loc, self.index)

    @property
    def is_send(self) -> bool:
        return self.kind is EventKind.SEND

    @property
    def is_receive(self) -> bool:
        return self.kind is EventKind.RECEIVE


class Trace:
    """All events of one execution, grouped per location (ROSCoq ``localEvts``).

    Events may be given in any order; each location's events are kept sorted by ``index``.
    ``trace.at(loc)[n]`` is ``localEvts loc n`` when the indices are dense (the axiom checker
    reports it when they are not).
    """

    __slots__ = ("_by_loc",)

    def __init__(self, events: Iterable[Event] = ()) -> None:
        self._by_loc: dict[Loc, list[Event]] = {}
        for e in events:
            self._by_loc.setdefault(e.loc, []).append(e)
        for evs in self._by_loc.values():
            evs.sort(key=lambda e: e.index)

    def append(self, event: Event) -> None:
        """Add an event at the end of its location's sequence."""
        evs = self._by_loc.setdefault(event.loc, [])
        if evs and evs[-1].index >= event.index:
            evs.append(event)
            evs.sort(key=lambda e: e.index)
        else:
            evs.append(event)

    @property
    def locations(self) -> list[Loc]:
        return list(self._by_loc)

    def at(self, loc: Loc) -> Sequence[Event]:
        """The events at ``loc`` in index order (empty if none)."""
        return self._by_loc.get(loc, [])

    def get(self, ref: EventRef) -> Event | None:
        evs = self._by_loc.get(ref.loc, [])
        if 0 <= ref.index < len(evs) and evs[ref.index].index == ref.index:
            return evs[ref.index]
        for e in evs:
            if e.index == ref.index:
                return e
        return None

    def __iter__(self) -> Iterator[Event]:
        for evs in self._by_loc.values():
            yield from evs

    def __len__(self) -> int:
        return sum(len(v) for v in self._by_loc.values())

    def by_time(self) -> list[Event]:
        """All events sorted by time (ties by location name, then index)."""
        return sorted(self, key=lambda e: (e.time, str(e.loc), e.index))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trace):
            return NotImplemented
        return {k: list(v) for k, v in self._by_loc.items()} == {
            k: list(v) for k, v in other._by_loc.items()
        }

    def __repr__(self) -> str:
        return f"Trace({len(self)} events at {len(self._by_loc)} locations)"


@dataclass(frozen=True, slots=True)
class Violation:
    """A broken axiom or spec, as every checker reports it: which ``axiom`` (its ROSCoq name,
    e.g. ``"eventSpacing"``), which ``events`` are involved, and ``reason`` in plain words."""

    axiom: str
    events: tuple[EventRef, ...]
    reason: str

    def __str__(self) -> str:
        evs = ", ".join(f"{r.loc}#{r.index}" for r in self.events)
        return f"{self.axiom} [{evs}]: {self.reason}"
