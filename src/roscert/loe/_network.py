"""The network model (spec §1.2 ``TopicInfo``, §1.7): which sends and receives can be paired, and
the ``EOReliableDelivery`` axioms as a streaming checker.

Pairing uses the trace's own record of causality: a receive's ``Event.cause`` names the send that
delivered it. ROSCoq's ``causedBy Es Er`` between locations is exactly that link.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Generic, TypeVar

from roscert._checks import exact_rational
from roscert.errors import InputError
from roscert.loe._core import Event, EventKind, EventRef, Loc, Message, Topic, Trace, Violation
from roscert.loe._window import EventWindow, optional_seconds

AccDelDelay = Callable[[Loc, Loc, Fraction], bool]
"""ROSCoq ``accDelDelay``: ``(sender, receiver, delay_seconds) -> acceptable?``."""


H = TypeVar("H", bound=Fraction | None)
"""The type of :attr:`DelayBounds.hi`: ``Fraction`` for a bounded range (what a
:class:`~roscert.cps.NetworkModel` needs), ``None`` for no upper bound."""


@dataclass(frozen=True, slots=True)
class DelayBounds(Generic[H]):
    """An ``accDelDelay`` that ignores the locations: the delay ``δ`` (seconds) lies between
    ``lo`` and ``hi`` (``None`` = unbounded above), each end closed unless ``lo_open`` /
    ``hi_open``. iCreate: ``|δ − expectedDelivDelay| ≤ delivDelayVar`` is
    :meth:`around` ``(expected, var)``; train: ``δ < 1`` is :meth:`below` ``(1)``. It is a
    plain ``AccDelDelay`` callable; the delivery checker recognises it and compares in
    integers. A :class:`~roscert.cps.NetworkModel` further requires a finite ``hi``, ``δ > 0``
    and a non-empty range."""

    lo: Fraction
    hi: H
    lo_open: bool = False
    hi_open: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", exact_rational(self.lo, "lo"))
        if self.hi is not None:
            object.__setattr__(self, "hi", exact_rational(self.hi, "hi"))
            if self.hi < self.lo:
                raise InputError(f"DelayBounds: hi = {self.hi} < lo = {self.lo}", field="hi",
                                 allowed=f">= {self.lo}")

    @staticmethod
    def around(expected: Fraction | int, variation: Fraction | int) -> DelayBounds[Fraction]:
        """``|δ − expected| ≤ variation`` (the iCreate's ``expectedDelivDelay``,
        ``delivDelayVar``; seconds)."""
        e, v = exact_rational(expected, "expected"), exact_rational(variation, "variation")
        return DelayBounds(e - v, e + v)

    @staticmethod
    def below(hi: Fraction | int) -> DelayBounds[Fraction]:
        """``0 < δ < hi`` (the train's ``δ < 1``; seconds)."""
        return DelayBounds(Fraction(0), exact_rational(hi, "hi"), lo_open=True, hi_open=True)

    def contains(self, delay: Fraction) -> bool:
        """Whether ``delay`` (seconds) is acceptable."""
        if delay < self.lo or (self.lo_open and delay == self.lo):
            return False
        return self.hi is None or delay < self.hi or (not self.hi_open and delay == self.hi)

    def __call__(self, _sender: Loc, _receiver: Loc, delay: Fraction) -> bool:
        return self.contains(delay)

    def __str__(self) -> str:
        hi = "∞)" if self.hi is None else f"{self.hi}{')' if self.hi_open else ']'}"
        return f"{'(' if self.lo_open else '['}{self.lo}, {hi}"


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """ROSCoq ``TopicInfo``: the topics a location ``subscribed`` to and those it ``published``."""

    subscribed: frozenset[Topic] | tuple[Topic, ...] = ()
    published: frozenset[Topic] | tuple[Topic, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "subscribed", frozenset(self.subscribed))
        object.__setattr__(self, "published", frozenset(self.published))


def valid_recv_mesg(info: TopicInfo, m: Message) -> bool:
    """ROSCoq ``validRecvMesg``: ``m``'s topic is one ``info`` subscribes to."""
    return m.topic in info.subscribed


def valid_send_mesg(info: TopicInfo, m: Message) -> bool:
    """ROSCoq ``validSendMesg``: ``m``'s topic is one ``info`` publishes."""
    return m.topic in info.published


def _info(topic_info: Mapping[Loc, TopicInfo], loc: Loc) -> TopicInfo:
    try:
        return topic_info[loc]
    except KeyError:
        raise InputError(f"no TopicInfo for location {loc!r}", field="topic_info",
                         allowed=", ".join(map(repr, topic_info))) from None


def _pair_failure(es: Event, er: Event, topic_info: Mapping[Loc, TopicInfo],
                  acc_del_delay: AccDelDelay) -> str | None:
    """Why ``PossibleSendRecvPair(es, er)`` fails, or ``None`` if it holds."""
    ms, mr = es.message, er.message
    if ms.topic != mr.topic or ms.payload != mr.payload:
        return (f"received {mr.topic.name}:{mr.payload!r} but sent {ms.topic.name}:"
                f"{ms.payload!r}")
    if not valid_recv_mesg(_info(topic_info, er.loc), mr):
        return f"{er.loc!r} does not subscribe to {mr.topic.name!r}"
    if not valid_send_mesg(_info(topic_info, es.loc), ms):
        return f"{es.loc!r} does not publish {ms.topic.name!r}"
    delay = er.time - es.time
    if not acc_del_delay(es.loc, er.loc, delay):
        return f"delivery delay {delay} s from {es.loc!r} to {er.loc!r} is not acceptable"
    return None


def possible_send_recv_pair(es: Event, er: Event, topic_info: Mapping[Loc, TopicInfo],
                            acc_del_delay: AccDelDelay) -> bool:
    """ROSCoq ``PossibleSendRecvPair(Es, Er)``: same topic and payload (headers may differ),
    ``Er``'s topic subscribed at its location, ``Es``'s topic published at its location, and
    ``accDelDelay(eLoc Es, eLoc Er, eTime Er − eTime Es)``."""
    return _pair_failure(es, er, topic_info, acc_del_delay) is None


class ReliableDeliveryChecker:
    """Incremental ``EOReliableDelivery`` checker (see :func:`check_reliable_delivery_stream`)."""

    def __init__(self, topic_info: Mapping[Loc, TopicInfo], acc_del_delay: AccDelDelay, *,
                 horizon: Fraction | None = None, grace: Fraction | None = None,
                 resolve: Callable[[EventRef], Event | None] | None = None) -> None:
        self._horizon = optional_seconds(horizon, "horizon")
        self._grace = optional_seconds(grace, "grace")
        self._info = topic_info
        self._acc = acc_del_delay
        self._resolve = resolve
        self._last_index: dict[Loc, int] = {}
        self._window = EventWindow(self._horizon)
        self._undelivered: dict[tuple[Loc, int], Event] = {}
        self._delivered_early: set[tuple[Loc, int]] = set()
        self._waiting: dict[tuple[Loc, int], list[Event]] = {}
        # FIFO: per (sender, receiver), the sender index and receive of the latest delivery.
        self._fifo: dict[tuple[Loc, Loc], tuple[int, EventRef]] = {}
        self._max_n, self._max_d = 0, 1
        # validRecvMesg / validSendMesg per (location, topic), computed once: hashing a Topic
        # (a dataclass) on every event would dominate the cost.
        # Keyed by the topic's id (hashing the dataclass is slow); the topic is kept in the value
        # so its id cannot be reused while cached.
        self._subs: dict[tuple[Loc, int], tuple[Topic, bool]] = {}
        self._pubs: dict[tuple[Loc, int], tuple[Topic, bool]] = {}
        self._bounds: tuple[int, int, int, int, bool, bool] | None = None
        if isinstance(acc_del_delay, DelayBounds):
            lo, hi = acc_del_delay.lo.as_integer_ratio(), (
                (0, 0) if acc_del_delay.hi is None else acc_del_delay.hi.as_integer_ratio())
            self._bounds = (lo[0], lo[1], hi[0], hi[1], acc_del_delay.lo_open,
                            acc_del_delay.hi_open if acc_del_delay.hi is not None else True)
        self.violations: list[Violation] = []

    def _bad(self, axiom: str, events: tuple[EventRef, ...], reason: str) -> None:
        self.violations.append(Violation(axiom, events, reason))

    def _subscribed(self, loc: Loc, topic: Topic) -> bool:
        key = (loc, id(topic))
        hit = self._subs.get(key)
        if hit is None or hit[0] is not topic:
            hit = self._subs[key] = (topic, topic in _info(self._info, loc).subscribed)
        return hit[1]

    def _published(self, loc: Loc, topic: Topic) -> bool:
        key = (loc, id(topic))
        hit = self._pubs.get(key)
        if hit is None or hit[0] is not topic:
            hit = self._pubs[key] = (topic, topic in _info(self._info, loc).published)
        return hit[1]

    def _delay_ok(self, s: Event, r: Event) -> bool:
        b = self._bounds
        if b is None:
            return self._acc(s.loc, r.loc, r.time - s.time)
        ln, ld, hn, hd, lo_open, hi_open = b
        sn, sd = s.time.as_integer_ratio()
        rn, rd = r.time.as_integer_ratio()
        num, den = rn * sd - sn * rd, rd * sd          # delay = num / den, den > 0
        c = num * ld - ln * den                        # sign of delay − lo
        if c < 0 or (lo_open and c == 0):
            return False
        if hd == 0:                                    # no upper bound
            return True
        c = num * hd - hn * den                        # sign of delay − hi
        return c < 0 or (not hi_open and c == 0)

    def feed(self, e: Event) -> None:
        """Check one event (each location's events must arrive in index order)."""
        loc, idx = e.loc, e.index
        last = self._last_index.get(loc, -1)
        if idx < last:
            raise InputError(f"events at {loc!r} arrive out of index order ({last} then "
                             f"{idx})", field="events",
                             allowed="each location's events in index order")
        self._last_index[loc] = idx
        key = (loc, idx)
        tn, td = e.time.as_integer_ratio()
        if tn * self._max_d > self._max_n * td:
            self._max_n, self._max_d = tn, td
        # keep_first: with a repeated index, a link names the first event (as Trace.get, which
        # the whole-trace check resolves links with, and the axiom checker).
        if self._resolve is None and self._window.add(key, e, tn, td, keep_first=True):
            self._window.evict(Fraction(self._max_n, self._max_d))
        if e.kind is EventKind.SEND:
            if key in self._delivered_early:
                self._delivered_early.discard(key)
            else:
                self._undelivered[key] = e
        if self._waiting:
            for r in self._waiting.pop(key, ()):
                self._pair(e, r)
        if e.kind is EventKind.SEND:
            return
        if e.kind is not EventKind.RECEIVE:
            return
        msg = e.message
        if not self._subscribed(loc, msg.topic):
            self._bad("noSpamRecv", (e.ref,),
                      f"{loc!r} received on {msg.topic.name!r}, which it does not subscribe to")
        cause = e.cause
        if cause is None:
            self._bad("recvSend", (e.ref,), "receive has no recorded send (Event.cause)")
            return
        cloc, cidx = cause.loc, cause.index
        if cloc != loc:
            pair = (cloc, loc)
            prev = self._fifo.get(pair)
            if prev is not None and cidx <= prev[0]:
                self._fifo_violation(cause, prev, e)
            self._fifo[pair] = (cidx, EventRef(loc, idx))
        if self._resolve is not None:
            s = self._resolve(cause)
            if s is None:
                self._bad("recvSend", (e.ref, cause),
                          f"recorded send {cloc!r}#{cidx} is not in the trace")
            else:
                self._pair(s, e)
            return
        if cidx > self._last_index.get(cloc, -1):
            self._waiting.setdefault((cloc, cidx), []).append(e)
            return
        s = self._window.events.get((cloc, cidx))
        if s is None:
            what = ("older than the stated horizon or missing" if self._horizon is not None
                    else "not in the trace")
            self._bad("horizon" if self._horizon is not None else "recvSend", (e.ref, cause),
                      f"recorded send {cloc!r}#{cidx} is {what}")
            return
        self._pair(s, e)

    def _fifo_violation(self, cause: EventRef, prev: tuple[int, EventRef], e: Event) -> None:
        if cause.index == prev[0]:
            self._bad("noDuplicateDelivery", (cause, prev[1], e.ref),
                      f"send {cause.loc!r}#{cause.index} delivered twice to {e.loc!r}")
        else:
            self._bad("orderRespectingDelivery",
                      (EventRef(cause.loc, prev[0]), cause, prev[1], e.ref),
                      f"{cause.loc!r} sent #{prev[0]} before #{cause.index} but {e.loc!r} "
                      "received them in the other order")

    def _pair(self, s: Event, r: Event) -> None:
        if s.kind is not EventKind.SEND:
            self._bad("recvSend", (r.ref, s.ref), "the recorded cause is not a send")
            return
        ms, mr = s.message, r.message
        if (ms.topic is not mr.topic and ms.topic != mr.topic) or ms.payload != mr.payload \
                or not self._subscribed(r.loc, mr.topic) or not self._published(s.loc, ms.topic) \
                or not self._delay_ok(s, r):
            why = _pair_failure(s, r, self._info, self._acc)
            self._bad("recvSend", (s.ref, r.ref), f"not a PossibleSendRecvPair: {why}")
            return
        skey = (s.loc, s.index)
        if (self._undelivered.pop(skey, None) is None
                and s.index > self._last_index.get(s.loc, -1)):
            # Delivered before the send was fed (only in a trace that breaks globalCausal).
            self._delivered_early.add(skey)

    def finish(self) -> list[Violation]:
        """Report sends never (validly) received and receives whose send never arrived."""
        end = Fraction(self._max_n, self._max_d)
        for (loc, idx), s in self._undelivered.items():
            if self._grace is not None and s.time > end - self._grace:
                continue
            self._bad("eventualDelivery", (EventRef(loc, idx),),
                      f"send on {s.message.topic.name!r} from {loc!r} at {s.time} s is never "
                      "received")
        for (loc, idx), rs in self._waiting.items():
            for r in rs:
                self._bad("recvSend", (r.ref, EventRef(loc, idx)),
                          f"recorded send {loc!r}#{idx} is not in the trace")
        self._undelivered.clear()
        self._waiting.clear()
        return self.violations


def check_reliable_delivery_stream(events: Iterable[Event], topic_info: Mapping[Loc, TopicInfo],
                                   acc_del_delay: AccDelDelay, *, horizon: Fraction | None = None,
                                   grace: Fraction | None = None) -> list[Violation]:
    """Check ROSCoq's ``EOReliableDelivery`` (spec §1.7) on a stream of events:

    * ``recvSend`` — every receive has a recorded send (``Event.cause``) forming a
      ``PossibleSendRecvPair`` with it (a receive without cause is a violation);
    * ``eventualDelivery`` — every send is validly received at least once (multicast allowed);
      sends in the last ``grace`` seconds of the trace are excused, the run ended too early;
    * ``noSpamRecv`` — every receive's topic is subscribed at its location;
    * ``orderRespectingDelivery`` — FIFO per (sender, receiver) pair of distinct locations;
    * ``noDuplicateDelivery`` — no send causes two receives at one other location.

    ``events``: each location's events in index order (for bounded memory, in time order).
    ``topic_info``: ``validTopics`` per location; ``acc_del_delay``: ``accDelDelay``.
    ``horizon`` (seconds): the longest acceptable delivery delay; sends older than that are
    forgotten, so memory stays flat. FIFO is checked on consecutive deliveries per pair, which is
    exact: the sender indices seen by one receiver must strictly increase.
    """
    chk = ReliableDeliveryChecker(topic_info, acc_del_delay, horizon=horizon, grace=grace)
    for e in events:
        chk.feed(e)
    return chk.finish()


def check_reliable_delivery(trace: Trace, topic_info: Mapping[Loc, TopicInfo],
                            acc_del_delay: AccDelDelay, *, grace: Fraction | None = None
                            ) -> list[Violation]:
    """:func:`check_reliable_delivery_stream` on a whole :class:`Trace`, fed location by location
    with links resolved in the trace (so no horizon is needed)."""
    chk = ReliableDeliveryChecker(topic_info, acc_del_delay, grace=grace, resolve=trace.get)
    for loc in trace.locations:
        for e in trace.at(loc):
            chk.feed(e)
    return chk.finish()
