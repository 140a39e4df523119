"""The (corrected) event axioms of ROSCoq's ``EventType`` / ``EventOrdering`` as streaming checkers
(spec §1.4, §6 item 4), and the causal order ``causedBy``.

The axioms as written in ``src/CPS.v`` are inconsistent (spec §1.4, problems 1–4); roscert checks
the evidently intended versions:

* ``eventSpacing`` — every event happens strictly after ``minGap`` (what ``searchBoundSpec``
  relies on), and two *distinct* events at one location are at least ``minGap`` apart (the
  literal axiom omits ``e1 ≠ e2``). ``minGap`` may differ per location.
* ``timeIndexConsistent`` — at one location, ``index a < index b ⇔ time a < time b`` (the literal
  axiom omits the same-location premise).
* ``timeDistinct`` — at one location, equal times imply the same event (literally global).
* ``uniqueSendInfo`` — two sends with the same triggering receive (``Event.cause``) and the same
  ``startIndex`` are the same event (literally per location, which allows one answer per run).
  Sends without a recorded cause (sensors, external agents) carry no send info to compare.
* ``indexDistinct``, ``locEvtIndex``, ``localIndexDense`` — each location's indices are ``0, 1, 2, …``
  without gaps or repeats, so ``localEvts l n`` names exactly one event.
* ``localCausal``, ``globalCausal``, ``causalWf`` — on the least causal order the trace records:
  the transitive closure of local order and ``Event.cause`` links (Lamport's happened-before).
  At one location it must agree with index order, every link must go forward in time, and the
  links must be acyclic. A link to an event the trace does not contain, or a send whose cause is
  not a receive at its own location, is reported as ``causedBy``.

Streaming: :func:`check_event_axioms_stream` consumes events one at a time and keeps per-location
state plus, when a ``horizon`` is given, only the events of the last ``horizon`` seconds (the
longest a cause link may span: delivery delay plus processing plus header delays). Memory is then
flat in the length of the trace. :func:`check_event_axioms` runs the same checker on a
:class:`Trace`, resolving links in the trace itself (no horizon needed).
"""

from __future__ import annotations

import bisect
import heapq
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from fractions import Fraction

from roscert.errors import InputError
from roscert.loe._core import Event, EventKind, EventRef, Loc, Trace, Violation

MinGap = Fraction | Mapping[Loc, Fraction]
"""``minGap`` in seconds: one value for every location or one per location (all ``> 0``)."""

_SEND = EventKind.SEND
_RECEIVE = EventKind.RECEIVE


def _gap_lookup(min_gap: MinGap | int) -> Callable[[Loc], Fraction]:
    def valid(g: object, name: str) -> Fraction:
        if isinstance(g, bool) or not isinstance(g, (int, Fraction)):
            raise InputError(f"{name} must be an exact rational, got {g!r}", field=name,
                             allowed="Fraction > 0 (seconds)")
        if g <= 0:
            raise InputError(f"{name} must be > 0 (minGapPos), got {g}", field=name,
                             allowed="Fraction > 0 (seconds)")
        return Fraction(g)

    if isinstance(min_gap, Mapping):
        table = {loc: valid(g, f"min_gap[{loc!r}]") for loc, g in min_gap.items()}

        def per_loc(loc: Loc) -> Fraction:
            try:
                return table[loc]
            except KeyError:
                raise InputError(f"no min_gap for location {loc!r}", field="min_gap",
                                 allowed=", ".join(map(repr, table))) from None

        return per_loc
    g = valid(min_gap, "min_gap")
    return lambda _loc: g


class _LocState:
    """What the checker remembers about one location: its latest event and, for
    ``uniqueSendInfo``, the start indices already used per triggering receive."""

    __slots__ = ("last", "gap", "starts", "starts_order", "tags")

    def __init__(self, gap: Fraction) -> None:
        self.last: Event | None = None
        self.gap = gap
        self.starts: dict[int, set[int]] = {}
        self.starts_order: deque[tuple[Fraction, int]] = deque()
        self.tags: frozenset[EventRef] = frozenset()


class EventAxiomChecker:
    """The incremental checker behind :func:`check_event_axioms_stream` and
    :func:`check_event_axioms`: :meth:`feed` one event at a time, then :meth:`finish`.

    Contract on the input order: each location's events arrive in index order (locations may
    interleave arbitrarily). With a ``horizon`` the events should also arrive roughly in time
    order, because events older than the latest time seen minus ``horizon`` are forgotten; a cause
    link to a forgotten event is reported as ``horizon`` (the stated horizon was too short).
    ``resolve`` replaces the window when the whole trace is at hand.
    """

    def __init__(self, min_gap: MinGap | int, *, horizon: Fraction | None = None,
                 resolve: Callable[[EventRef], Event | None] | None = None) -> None:
        self._gap_of = _gap_lookup(min_gap)
        if horizon is not None and (isinstance(horizon, bool) or not isinstance(
                horizon, (int, Fraction)) or horizon < 0):
            raise InputError(f"horizon must be a rational >= 0, got {horizon!r}", field="horizon",
                             allowed="Fraction >= 0 (seconds) or None")
        self._horizon = None if horizon is None else Fraction(horizon)
        self._resolve = resolve
        self._locs: dict[Loc, _LocState] = {}
        self._window: dict[EventRef, Event] = {}
        self._order: deque[Event] = deque()
        self._max_time: Fraction | None = None
        # Forward links: the cause has not arrived yet. Only invalid or out-of-time-order input
        # produces them, so they cost nothing on valid streams.
        self._pending: dict[EventRef, list[Event]] = {}
        self._tagged: dict[EventRef, frozenset[EventRef]] = {}
        self.violations: list[Violation] = []

    # -- bookkeeping -------------------------------------------------------------------------

    def _bad(self, axiom: str, events: tuple[EventRef, ...], reason: str) -> None:
        self.violations.append(Violation(axiom, events, reason))

    def _arrived(self, ref: EventRef) -> bool:
        st = self._locs.get(ref.loc)
        return st is not None and st.last is not None and ref.index <= st.last.index

    def _lookup(self, ref: EventRef) -> Event | None:
        if self._resolve is not None:
            return self._resolve(ref)
        return self._window.get(ref)

    def _remember(self, e: Event) -> None:
        t = e.time
        if self._max_time is None or t > self._max_time:
            self._max_time = t
        if self._resolve is not None:
            return
        self._window[e.ref] = e
        if self._horizon is None:
            return
        self._order.append(e)
        cutoff = self._max_time - self._horizon
        order, window = self._order, self._window
        while order and order[0].time < cutoff:
            old = order.popleft()
            if window.get(old.ref) is old:
                del window[old.ref]

    # -- the per-event work ------------------------------------------------------------------

    def feed(self, e: Event) -> None:
        """Check one event against everything seen before it."""
        st = self._locs.get(e.loc)
        if st is None:
            st = self._locs[e.loc] = _LocState(self._gap_of(e.loc))
        gap = st.gap
        ref: EventRef | None = None
        t = e.time
        if not t > gap:
            ref = e.ref
            self._bad("eventSpacing", (ref,),
                      f"time {t} s is not after minGap = {gap} s")
        prev = st.last
        if prev is None:
            if e.index != 0:
                ref = ref or e.ref
                self._bad("localIndexDense", (ref,),
                          f"first event at {e.loc!r} has index {e.index}, indices 0..{e.index - 1} "
                          "are missing")
        else:
            pi = prev.index
            if e.index == pi + 1:
                pass
            elif e.index == pi:
                ref = ref or e.ref
                self._bad("indexDistinct", (prev.ref, ref),
                          f"two events at {e.loc!r} share index {pi}")
                self._bad("locEvtIndex", (ref,),
                          f"localEvts {e.loc!r} {pi} names another event")
            elif e.index > pi:
                ref = ref or e.ref
                self._bad("localIndexDense", (prev.ref, ref),
                          f"indices {pi + 1}..{e.index - 1} at {e.loc!r} are missing")
            else:
                raise InputError(f"events at {e.loc!r} arrive out of index order ({pi} then "
                                 f"{e.index})", field="events",
                                 allowed="each location's events in index order")
            pt = prev.time
            if e.index != pi:
                if not pt < t:
                    ref = ref or e.ref
                    if pt == t:
                        self._bad("timeDistinct", (prev.ref, ref),
                                  f"two events at {e.loc!r} at the same time {t} s")
                    self._bad("timeIndexConsistent", (prev.ref, ref),
                              f"index {pi} < {e.index} but time {pt} s is not before {t} s")
                if not (t - pt >= gap or pt - t >= gap):
                    ref = ref or e.ref
                    self._bad("eventSpacing", (prev.ref, ref),
                              f"events at {e.loc!r} are {abs(t - pt)} s apart, minGap = {gap} s")
        st.last = e
        tags = st.tags
        cause = e.cause
        if cause is not None:
            if self._arrived(cause):
                c = self._lookup(cause)
                if c is None:
                    self._missing(e, cause)
                else:
                    self._link(c, e)
                    if self._tagged:
                        ctags = self._tagged.get(cause)
                        if ctags:
                            tags = tags | ctags
            else:
                self._pending.setdefault(cause, []).append(e)
                tags = tags | {e.ref}
        if tags:
            st.tags = tags
            self._tagged[e.ref] = tags
        self._remember(e)
        waiting = self._pending.pop(e.ref, None) if self._pending else None
        if waiting:
            for w in waiting:
                self._link(e, w)
                if w.ref in tags:
                    self._bad("causalWf", (e.ref, w.ref),
                              f"cause links form a cycle through {e.loc!r}#{e.index} and "
                              f"{w.loc!r}#{w.index}")
            if not self._pending:
                # Tags only serve to close cycles through pending links; none is left.
                self._tagged.clear()
                for other in self._locs.values():
                    other.tags = frozenset()

    def _missing(self, e: Event, cause: EventRef) -> None:
        if self._resolve is None and self._horizon is not None:
            self._bad("horizon", (e.ref, cause),
                      f"cause {cause.loc!r}#{cause.index} is older than the stated horizon "
                      f"{self._horizon} s (or missing); the link cannot be checked")
        else:
            self._bad("causedBy", (e.ref, cause),
                      f"cause {cause.loc!r}#{cause.index} is not in the trace")

    def _link(self, c: Event, e: Event) -> None:
        """Check the cause link ``c → e``."""
        if e.kind is _SEND:
            if c.kind is not _RECEIVE or c.loc != e.loc:
                self._bad("causedBy", (c.ref, e.ref),
                          "a send's cause must be a receive at the same location")
            elif e.start_index is not None:
                st = self._locs[e.loc]
                used = st.starts.get(c.index)
                if used is None:
                    used = st.starts[c.index] = set()
                    if self._horizon is not None and self._resolve is None:
                        st.starts_order.append((c.time, c.index))
                        self._forget_starts(st)
                if e.start_index in used:
                    self._bad("uniqueSendInfo", (c.ref, e.ref),
                              f"a second send with start index {e.start_index} for the same "
                              "receive")
                else:
                    used.add(e.start_index)
        elif c.kind is not _SEND:
            self._bad("causedBy", (c.ref, e.ref), "a receive's cause must be a send")
        if c.loc == e.loc and not c.index < e.index:
            self._bad("localCausal", (c.ref, e.ref),
                      f"cause has index {c.index}, not below {e.index} at {e.loc!r}")
        if not c.time < e.time:
            self._bad("globalCausal", (c.ref, e.ref),
                      f"cause at {c.time} s is not before its effect at {e.time} s")

    def _forget_starts(self, st: _LocState) -> None:
        assert self._horizon is not None and self._max_time is not None
        cutoff = self._max_time - self._horizon
        order = st.starts_order
        while order and order[0][0] < cutoff:
            st.starts.pop(order.popleft()[1], None)

    def finish(self) -> list[Violation]:
        """Report links whose cause never arrived and return all violations found."""
        for cause, waiting in self._pending.items():
            for w in waiting:
                self._bad("causedBy", (w.ref, cause),
                          f"cause {cause.loc!r}#{cause.index} is not in the trace")
        self._pending.clear()
        return self.violations


def check_event_axioms_stream(events: Iterable[Event], min_gap: MinGap | int, *,
                              horizon: Fraction | None = None) -> list[Violation]:
    """Check the corrected ``EventType``/``EventOrdering`` axioms (spec §1.4) on a stream.

    ``events``: each location's events in index order (interleaving free; for bounded memory,
    in time order). ``min_gap``: ``minGap`` in seconds, one value or a mapping per location.
    ``horizon``: if given, the longest time a cause link may span (seconds); the checker then
    keeps only the events of the last ``horizon`` seconds and its memory stays flat. Without
    it every event is kept for link look-ups.

    Returns the violations (empty list = all axioms hold); at least one witness is reported for
    every violated axiom, and each reported one is a genuine violation.
    """
    chk = EventAxiomChecker(min_gap, horizon=horizon)
    for e in events:
        chk.feed(e)
    return chk.finish()


def iter_trace_by_time(trace: Trace) -> Iterator[Event]:
    """All events of ``trace``, merged by time while keeping each location's index order."""
    return heapq.merge(*(trace.at(loc) for loc in trace.locations), key=lambda e: e.time)


def check_event_axioms(trace: Trace, min_gap: MinGap | int) -> list[Violation]:
    """Check the corrected event axioms (spec §1.4 items 1–5) on a whole trace: ``eventSpacing``,
    ``timeIndexConsistent``, ``timeDistinct``, ``uniqueSendInfo``, ``localIndexDense``,
    ``indexDistinct``, ``locEvtIndex``, ``localCausal``, ``globalCausal``, ``causalWf``.
    ``min_gap`` is ``minGap`` (seconds, ``> 0``), one value or one per location.
    Same checker as :func:`check_event_axioms_stream`, with links resolved in the trace."""
    chk = EventAxiomChecker(min_gap, resolve=trace.get)
    for e in iter_trace_by_time(trace):
        chk.feed(e)
    return chk.finish()


def caused_by(trace: Trace, a: Event | EventRef, b: Event | EventRef) -> bool:
    """ROSCoq ``causedBy a b`` on a recorded trace: whether ``a`` happened before ``b`` in the least
    causal order the trace records — the transitive closure of local order (same location, lower
    index) and ``Event.cause`` links (Lamport's happened-before). Irreflexive on acyclic traces.

    Works backwards from ``b``: at each location the events reachable backwards form a prefix,
    so it suffices to track the highest reachable index per location; each event is visited at
    most once (time and memory linear in the trace)."""
    ra = a.ref if isinstance(a, Event) else a
    rb = b.ref if isinstance(b, Event) else b
    eb = trace.get(rb)
    if eb is None:
        raise InputError(f"event {rb.loc!r}#{rb.index} is not in the trace", field="b")
    high: dict[Loc, int] = {}   # every index <= high[loc] at loc reaches b
    scanned: dict[Loc, int] = {}  # indices <= scanned[loc] have had their links followed
    work: list[Loc] = []

    def reach(ref: EventRef, inclusive: bool) -> None:
        top = ref.index if inclusive else ref.index - 1
        if top > high.get(ref.loc, -1):
            high[ref.loc] = top
            work.append(ref.loc)

    reach(rb, inclusive=False)
    if eb.cause is not None:
        reach(eb.cause, inclusive=True)
    while work:
        if high.get(ra.loc, -1) >= ra.index:
            return True
        loc = work.pop()
        lo, top = scanned.get(loc, -1), high[loc]
        if top <= lo:
            continue
        scanned[loc] = top
        evs = trace.at(loc)
        # Only the newly reachable slice (lo, top] needs its links followed.
        start = bisect.bisect_right(evs, lo, key=lambda e: e.index)
        for pos in range(start, len(evs)):
            e = evs[pos]
            if e.index > top:
                break
            if e.cause is not None:
                reach(e.cause, inclusive=True)
    return high.get(ra.loc, -1) >= ra.index
