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
from roscert.loe._window import EventWindow, optional_seconds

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
    """What the checker remembers about one location: its latest event (and that event's time
    as an integer pair, so the hot path compares integers rather than ``Fraction`` objects),
    and, for ``uniqueSendInfo``, the start indices used per triggering receive."""

    __slots__ = ("last", "tn", "td", "gn", "gd", "starts", "starts_order", "tags")

    def __init__(self, gap: Fraction) -> None:
        self.last: Event | None = None
        self.tn = 0
        self.td = 1
        self.gn, self.gd = gap.as_integer_ratio()
        self.starts: dict[int, set[int]] = {}
        self.starts_order: deque[tuple[int, int, int]] = deque()
        self.tags: frozenset[tuple[Loc, int]] = frozenset()


class EventAxiomChecker:
    """The incremental checker behind :func:`check_event_axioms_stream` and
    :func:`check_event_axioms`: :meth:`feed` one event at a time, then :meth:`finish`.

    Contract on the input order: each location's events arrive in index order (locations may
    interleave arbitrarily). With a ``horizon`` the events should also arrive roughly in time
    order, because events older than the latest time seen minus ``horizon`` are forgotten. A cause
    link spanning more than ``horizon`` seconds, or to a forgotten event, is reported as
    ``horizon``: the caller's stated bound on link spans is broken, and the link may be unchecked.
    ``resolve`` replaces the window when the whole trace is at hand (no horizon then).
    """

    def __init__(self, min_gap: MinGap | int, *, horizon: Fraction | None = None,
                 resolve: Callable[[EventRef], Event | None] | None = None) -> None:
        self._gap_of = _gap_lookup(min_gap)
        self._horizon = optional_seconds(horizon, "horizon")
        self._resolve = resolve
        # The horizon as an integer pair, only when links are looked up in the window.
        self._hn: int | None = None
        self._hd = 1
        if self._horizon is not None and resolve is None:
            self._hn, self._hd = self._horizon.as_integer_ratio()
        self._locs: dict[Loc, _LocState] = {}
        self._window = EventWindow(self._horizon)
        self._max_n, self._max_d = -1, 1
        # Forward links: the cause has not arrived yet. Only invalid or out-of-time-order input
        # produces them, so they cost nothing on valid streams.
        self._pending: dict[tuple[Loc, int], list[Event]] = {}
        self._tagged: dict[tuple[Loc, int], frozenset[tuple[Loc, int]]] = {}
        self.violations: list[Violation] = []

    # -- bookkeeping -------------------------------------------------------------------------

    def _bad(self, axiom: str, events: tuple[EventRef, ...], reason: str) -> None:
        self.violations.append(Violation(axiom, events, reason))

    def _evict(self) -> None:
        cn, cd = self._window.evict(Fraction(self._max_n, self._max_d))
        for st in self._locs.values():
            so = st.starts_order
            while so and so[0][0] * cd < cn * so[0][1]:
                st.starts.pop(so.popleft()[2], None)

    # -- the per-event work ------------------------------------------------------------------

    def feed(self, e: Event) -> None:
        """Check one event against everything seen before it."""
        loc = e.loc
        st = self._locs.get(loc)
        if st is None:
            st = self._locs[loc] = _LocState(self._gap_of(loc))
        tn, td = e.time.as_integer_ratio()
        gn, gd = st.gn, st.gd
        prev = st.last
        idx = e.index
        if prev is None:
            if not tn * gd > gn * td:
                self._spacing_first(e, st)
            if idx != 0:
                self._bad("localIndexDense", (e.ref,),
                          f"first event at {loc!r} has index {idx}, indices 0..{idx - 1} "
                          "are missing")
        else:
            pi = prev.index
            if idx != pi + 1:
                self._index_jump(prev, e)
            if idx != pi:
                pn, pd = st.tn, st.td
                diff = tn * pd - pn * td          # sign of t − t_prev (denominators > 0)
                if diff <= 0:
                    self._time_order(prev, e, diff == 0)
                    if not tn * gd > gn * td:
                        self._spacing_first(e, st)
                if (diff if diff >= 0 else -diff) * gd < gn * td * pd:
                    self._bad("eventSpacing", (prev.ref, e.ref),
                              f"events at {loc!r} are {abs(e.time - prev.time)} s apart, "
                              f"minGap = {Fraction(gn, gd)} s")
        st.last, st.tn, st.td = e, tn, td
        key = (loc, idx)
        tags = st.tags
        cause = e.cause
        if cause is not None and self._resolve is not None:
            # Whole trace at hand: look the cause up wherever it is; cycles are found afterwards
            # by check_event_axioms (they need an edge that goes back in time).
            c = self._resolve(cause)
            if c is None:
                self._missing(e, cause)
            else:
                self._link(c, e, tn, td)
        elif cause is not None:
            ckey = (cause.loc, cause.index)
            cst = self._locs.get(ckey[0])
            if cst is not None and cst.last is not None and ckey[1] <= cst.last.index:
                c = self._window.events.get(ckey)
                if c is None and ckey == key:
                    c = e
                if c is e:
                    self._bad("causalWf", (e.ref, e.ref), "an event is its own cause")
                if c is None:
                    self._missing(e, cause)
                else:
                    self._link(c, e, tn, td)
                    if self._hn is not None:
                        cn, cd = c.time.as_integer_ratio()
                        if (tn * cd - cn * td) * self._hd > self._hn * td * cd:
                            self._missing(e, cause)
                    if self._tagged:
                        ctags = self._tagged.get(ckey)
                        if ctags:
                            tags = tags | ctags
            else:
                self._pending.setdefault(ckey, []).append(e)
                tags = tags | {key}
        if tags:
            st.tags = tags
            self._tagged[key] = tags
        if tn * self._max_d > self._max_n * td:
            self._max_n, self._max_d = tn, td
        # keep_first: with a repeated index, a link names the first event (as Trace.get).
        if self._resolve is None and self._window.add(key, e, tn, td, keep_first=True):
            self._evict()
        if self._pending:
            waiting = self._pending.pop(key, None)
            if waiting:
                self._resolve_pending(e, waiting, tags)

    def _spacing_first(self, e: Event, st: _LocState) -> None:
        self._bad("eventSpacing", (e.ref,),
                  f"time {e.time} s is not after minGap = {Fraction(st.gn, st.gd)} s")

    def _index_jump(self, prev: Event, e: Event) -> None:
        pi, idx = prev.index, e.index
        if idx == pi:
            self._bad("indexDistinct", (prev.ref, e.ref), f"two events at {e.loc!r} share index {pi}")
            self._bad("locEvtIndex", (e.ref,), f"localEvts {e.loc!r} {pi} names another event")
        elif idx > pi:
            self._bad("localIndexDense", (prev.ref, e.ref),
                      f"indices {pi + 1}..{idx - 1} at {e.loc!r} are missing")
        else:
            raise InputError(f"events at {e.loc!r} arrive out of index order ({pi} then {idx})",
                             field="events", allowed="each location's events in index order")

    def _time_order(self, prev: Event, e: Event, equal: bool) -> None:
        if equal:
            self._bad("timeDistinct", (prev.ref, e.ref),
                      f"two events at {e.loc!r} at the same time {e.time} s")
        self._bad("timeIndexConsistent", (prev.ref, e.ref),
                  f"index {prev.index} < {e.index} but time {prev.time} s is not before "
                  f"{e.time} s")

    def _resolve_pending(self, e: Event, waiting: list[Event],
                         tags: frozenset[tuple[Loc, int]]) -> None:
        for w in waiting:
            tn, td = w.time.as_integer_ratio()
            self._link(e, w, tn, td)
            if (w.loc, w.index) in tags:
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
                      f"cause {cause.loc!r}#{cause.index} is missing or more than the stated "
                      f"horizon {self._horizon} s older than its effect")
        else:
            self._bad("causedBy", (e.ref, cause),
                      f"cause {cause.loc!r}#{cause.index} is not in the trace")

    def _link(self, c: Event, e: Event, tn: int, td: int) -> None:
        """Check the cause link ``c → e`` (``tn/td`` is ``e``'s time)."""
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
                        cn, cd = c.time.as_integer_ratio()
                        st.starts_order.append((cn, cd, c.index))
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
        cn, cd = c.time.as_integer_ratio()
        if not cn * td < tn * cd:
            self._bad("globalCausal", (c.ref, e.ref),
                      f"cause at {c.time} s is not before its effect at {e.time} s")

    def finish(self) -> list[Violation]:
        """Report links whose cause never arrived and return all violations found."""
        for (loc, index), waiting in self._pending.items():
            for w in waiting:
                self._bad("causedBy", (w.ref, EventRef(loc, index)),
                          f"cause {loc!r}#{index} is not in the trace")
        self._pending.clear()
        return self.violations


def check_event_axioms_stream(events: Iterable[Event], min_gap: MinGap | int, *,
                              horizon: Fraction | None = None) -> list[Violation]:
    """Check the corrected ``EventType``/``EventOrdering`` axioms (spec §1.4) on a stream.

    ``events``: each location's events in index order (interleaving free; for bounded memory,
    in time order). ``min_gap``: ``minGap`` in seconds, one value or a mapping per location.
    ``horizon``: if given, the longest time a cause link may span (seconds: delivery delay, or
    processing plus header delays); the checker then keeps only the events of the last
    ``horizon`` seconds and its memory stays flat; a longer link is reported as ``horizon``.
    Without it every event is kept for link look-ups.

    Returns the violations (empty list = all axioms hold); each reported one is genuine, and
    every violated axiom gets at least one witness, with one exception: a ``causalWf`` cycle is
    found here when it runs through one link whose cause arrives after its effect; a cycle
    through several such links may go unnamed, but it always breaks ``globalCausal`` or
    ``timeIndexConsistent`` too, which are reported (the whole-trace :func:`check_event_axioms`
    searches cycles exactly).
    """
    chk = EventAxiomChecker(min_gap, horizon=horizon)
    for e in events:
        chk.feed(e)
    return chk.finish()


def iter_trace_by_time(trace: Trace) -> Iterator[Event]:
    """All events of ``trace``, merged by time while keeping each location's index order."""
    return heapq.merge(*(trace.at(loc) for loc in trace.locations), key=lambda e: e.time)


# A cycle of local-order and cause edges must contain an edge that does not go forward in time,
# which the checker reports under one of these names; only then is a cycle search needed.
_BACKWARD = frozenset(("globalCausal", "timeIndexConsistent", "timeDistinct", "localCausal"))


def check_event_axioms(trace: Trace, min_gap: MinGap | int) -> list[Violation]:
    """Check the corrected event axioms (spec §1.4 items 1–5) on a whole trace: ``eventSpacing``,
    ``timeIndexConsistent``, ``timeDistinct``, ``uniqueSendInfo``, ``localIndexDense``,
    ``indexDistinct``, ``locEvtIndex``, ``localCausal``, ``globalCausal``, ``causalWf``.
    ``min_gap`` is ``minGap`` (seconds, ``> 0``), one value or one per location.
    Same checker as :func:`check_event_axioms_stream`, fed location by location with links
    resolved in the trace; ``causalWf`` is decided by a cycle search when some edge goes
    backwards in time (without one no cycle can exist)."""
    chk = EventAxiomChecker(min_gap, resolve=trace.get)
    for loc in trace.locations:
        for e in trace.at(loc):
            chk.feed(e)
    out = chk.finish()
    if any(v.axiom in _BACKWARD for v in out):
        for c, e in _cycle_witnesses(trace):
            out.append(Violation("causalWf", (c.ref, e.ref),
                                 f"cause links form a cycle through {c.loc!r}#{c.index} and "
                                 f"{e.loc!r}#{e.index}"))
    return out


def _cycle_witnesses(trace: Trace) -> list[tuple[Event, Event]]:
    """One edge ``(c, e)`` per cycle found in the graph of local-order and cause edges: Kahn's
    algorithm removes every event that is not on a cycle or after one; walking predecessors
    inside the remainder (each has one there) must then close a cycle."""
    preds: dict[tuple[Loc, int], list[tuple[Loc, int]]] = {}
    events: dict[tuple[Loc, int], Event] = {}
    for loc in trace.locations:
        prev: Event | None = None
        for e in trace.at(loc):
            key = (loc, e.index)
            events[key] = e
            ps = preds.setdefault(key, [])
            if prev is not None and prev.index < e.index:
                ps.append((loc, prev.index))
            if e.cause is not None and trace.get(e.cause) is not None:
                ps.append((e.cause.loc, e.cause.index))
            prev = e
    indeg = {k: len(ps) for k, ps in preds.items()}
    succs: dict[tuple[Loc, int], list[tuple[Loc, int]]] = {}
    for k, ps in preds.items():
        for p in ps:
            succs.setdefault(p, []).append(k)
    ready = [k for k, n in indeg.items() if n == 0]
    while ready:
        for s in succs.get(ready.pop(), ()):
            indeg[s] -= 1
            if indeg[s] == 0:
                ready.append(s)
    left = {k for k, n in indeg.items() if n > 0}
    seen: set[tuple[Loc, int]] = set()
    out: list[tuple[Event, Event]] = []
    for start in sorted(left, key=lambda k: (str(k[0]), k[1])):
        if start in seen:
            continue
        walk: list[tuple[Loc, int]] = []
        at: dict[tuple[Loc, int], int] = {}
        k = start
        while k not in at and k not in seen:
            at[k] = len(walk)
            walk.append(k)
            k = next(p for p in preds[k] if p in left)
        if k in at:
            # walk[i] has predecessor walk[i+1]; the walk re-entered k, so the edge
            # k → walk[-1] (k is a predecessor of walk[-1]) closes the cycle.
            out.append((events[k], events[walk[-1]]))
        seen.update(walk)
    return out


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
