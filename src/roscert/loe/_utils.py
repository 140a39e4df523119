"""Derived event functions of ROSCoq (spec §1.5, ``src/CPS.v``, ``src/CPSUtils.v``).

``evs`` is always one location's events in index order (``trace.at(loc)``, ROSCoq's
``localEvts loc``). Functions that search by time assume the trace satisfies
``timeIndexConsistent`` (check it with :func:`roscert.loe.check_event_axioms`): times then
increase with the index and a binary search is exact.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction
from typing import Any, Protocol, TypeVar

from roscert.errors import InputError
from roscert.loe._core import Event, Message, Topic

S = TypeVar("S")


def num_prev_evts(evs: Sequence[Event], t: Fraction) -> int:
    """ROSCoq ``numPrevEvts evs t``: how many local events happen strictly before time ``t``
    (seconds). Spec ``numPrevEvtsSpec``: ``e.index < numPrevEvts(evs, t) ⇔ e.time < t``, and
    ``numPrevEvts(evs, e.time) = e.index`` (``numPrevEvtsEtime``)."""
    return bisect.bisect_left(evs, t, key=lambda e: e.time)


def filter_payloads_upto_index(topic: Topic, evs: Sequence[Event], k: int
                               ) -> list[tuple[Any, Event]]:
    """ROSCoq ``filterPayloadsUptoIndex tp evs k``: ``(payload, event)`` for the receive events on
    ``topic`` with index ``< k``, **latest first**."""
    out: list[tuple[Any, Event]] = []
    for e in evs:
        if e.index >= k:
            break
        if e.is_receive and e.message.topic == topic:
            out.append((e.message.payload, e))
    out.reverse()
    return out


def filter_payloads_upto_time(topic: Topic, evs: Sequence[Event], t: Fraction
                              ) -> list[tuple[Any, Event]]:
    """ROSCoq ``filterPayloadsUptoTime tp evs t``: as :func:`filter_payloads_upto_index` with
    ``k = numPrevEvts(evs, t)`` — the receives on ``topic`` strictly before ``t``, latest first."""
    return filter_payloads_upto_index(topic, evs, num_prev_evts(evs, t))


def last_payload_and_time(topic: Topic, evs: Sequence[Event], t: Fraction, default: Any
                          ) -> tuple[Any, Fraction]:
    """ROSCoq ``lastPayloadAndTime tp evs t default``: ``(payload, time)`` of the latest receive on
    ``topic`` strictly before ``t`` (seconds); ``(default, 0)`` if there is none
    (``filterPayloadsTimeLatest``: it is the head of :func:`filter_payloads_upto_time`)."""
    for pos in range(num_prev_evts(evs, t) - 1, -1, -1):
        e = evs[pos]
        if e.is_receive and e.message.topic == topic:
            return e.message.payload, e.time
    return default, Fraction(0)


def latest_evt(p: Callable[[Event], bool], events: Iterable[Event]) -> Event | None:
    """ROSCoq ``latestEvt P e`` as a search: the event with the largest time among those
    satisfying ``p`` (``P e ∧ ∀e'. P e' ⇒ eTime e' ≤ eTime e``), or ``None`` if none does."""
    best: Event | None = None
    for e in events:
        if p(e) and (best is None or e.time > best.time):
            best = e
    return best


def prev_processed_events(m: int, evs: Sequence[Event]) -> list[Event]:
    """ROSCoq ``prevProcessedEvents m evs``: the receive events with index ``< m``, latest first."""
    out = [e for e in evs if e.index < m and e.is_receive]
    out.reverse()
    return out


def min_delay_for_index(msgs: Sequence[Message], i: int) -> Fraction:
    """ROSCoq ``minDelayForIndex lm i = Σ_{j=0..i} delay(lm[j])`` (seconds; includes message
    ``i`` itself): how long after the end of processing the ``i``-th output may be sent."""
    if not 0 <= i < len(msgs):
        raise InputError(f"output index {i} out of range for {len(msgs)} messages", field="i",
                         allowed=f"0..{len(msgs) - 1}")
    return sum((m.header.delay for m in msgs[: i + 1]), Fraction(0))


class SwNode(Protocol[S]):
    """What :func:`proc_out_msgs` needs of a software agent (``roscert.agents.SoftwareAgent``):
    the handler's initial state and one step ``(state, msg) -> (state, outputs)``."""

    @property
    def initial_state(self) -> S: ...

    def step(self, state: S, msg: Message) -> tuple[S, list[Message]]: ...


def proc_out_msgs(agent: SwNode[Any], evs: Sequence[Event], n: int) -> list[Message]:
    """ROSCoq ``procOutMsgs swn evs n``: the handler's output on the message of the event with
    index ``n``, with the state obtained by feeding the messages of all earlier receive events
    at that location in chronological order; ``[]`` if there is no event ``n``."""
    target: Event | None = None
    state = agent.initial_state
    for e in evs:
        if e.index == n:
            target = e
            break
        if e.index < n and e.is_receive:
            state, _ = agent.step(state, e.message)
    if target is None:
        return []
    return agent.step(state, target.message)[1]


def holds_upto_next_event(p: Callable[[Fraction, Any], bool], f: Callable[[Fraction], Any],
                          evs: Sequence[Event], n: int, times: Iterable[Fraction]) -> bool:
    """ROSCoq ``holdsUptoNextEvent P f evs n``: ``P(t, f(t))`` for every time ``t`` from the
    event with index ``n`` to the next local event (closed), or forever if there is none.

    Real time cannot be enumerated, so this checks the given sample ``times`` that fall in that
    window plus the window's end points (the specs quantify over rational times). ``False`` if
    there is no event ``n``."""
    pos = next((i for i, e in enumerate(evs) if e.index == n), None)
    if pos is None:
        return False
    lo = evs[pos].time
    hi = evs[pos + 1].time if pos + 1 < len(evs) else None
    samples = [lo] + ([hi] if hi is not None else [])
    samples += [t for t in times if lo <= t and (hi is None or t <= hi)]
    return all(p(t, f(t)) for t in samples)
