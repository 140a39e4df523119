from __future__ import annotations

import dataclasses
from fractions import Fraction as F

import pytest
from hypothesis import given, settings
from loe_traces import Mutation, build_events, mutated_events, mutations

from roscert.errors import InputError
from roscert.loe import (
    Event,
    EventRef,
    Trace,
    caused_by,
    check_event_axioms,
    check_event_axioms_stream,
    iter_trace_by_time,
)

GAP = F(1, 5)


def names(vs: list) -> set[str]:
    return {v.axiom for v in vs}


def replace(evs: list[Event], loc: str, index: int, **kw: object) -> list[Event]:
    out = []
    for e in evs:
        out.append(dataclasses.replace(e, **kw) if (e.loc, e.index) == (loc, index) else e)
    return out


def both(evs: list[Event], gap: object = GAP) -> tuple[set[str], set[str]]:
    """Axioms reported by the Trace checker and by the streaming checker (time order)."""
    tr = Trace(evs)
    whole = names(check_event_axioms(tr, gap))  # type: ignore[arg-type]
    streamed = names(check_event_axioms_stream(iter_trace_by_time(tr), gap,  # type: ignore[arg-type]
                                               horizon=F(5)))
    return whole, streamed


def test_valid_trace_has_no_violation(trace: Trace) -> None:
    assert check_event_axioms(trace, GAP) == []
    assert check_event_axioms_stream(iter_trace_by_time(trace), GAP, horizon=F(2)) == []
    assert check_event_axioms_stream(iter_trace_by_time(trace), GAP) == []
    # Per-location minGap.
    assert check_event_axioms(trace, {"sensor": F(1, 2), "ctrl": GAP, "motor": F(1, 4)}) == []
    # The first sensor event (t = 1 s) is not after a per-location minGap of 5 s.
    assert {v.axiom for v in check_event_axioms(trace, {"sensor": F(5), "ctrl": GAP,
                                                        "motor": GAP})} == {"eventSpacing"}


@pytest.mark.parametrize(
    ("mutate", "axiom"),
    [
        # eventSpacing: two events at one location closer than minGap (order kept).
        (lambda evs: replace(evs, "ctrl", 2, time=F(1, 2) + F(1) + F(1, 4) + F(1, 10)),
         "eventSpacing"),
        # eventSpacing: an event not after minGap.
        (lambda evs: replace(evs, "sensor", 0, time=F(1, 5)), "eventSpacing"),
        # timeIndexConsistent: index order and time order disagree at one location.
        (lambda evs: replace(evs, "motor", 1, time=F(2)), "timeIndexConsistent"),
        # timeDistinct: two events at one location at the same time.
        (lambda evs: replace(evs, "ctrl", 2, time=F(1, 2) + F(1) + F(1, 4) + F(1, 20)),
         "timeDistinct"),
        # localIndexDense: a gap in the indices.
        (lambda evs: [e for e in evs if (e.loc, e.index) != ("sensor", 0)]
         + [], "localIndexDense"),
        # indexDistinct / locEvtIndex: two events share an index.
        (lambda evs: evs + [dataclasses.replace(evs[0], time=F(30))], "indexDistinct"),
        (lambda evs: evs + [dataclasses.replace(evs[0], time=F(30))], "locEvtIndex"),
        # uniqueSendInfo: a second send with start index 0 for the same receive.
        (lambda evs: replace(evs, "ctrl", 2, start_index=0), "uniqueSendInfo"),
        # localCausal: a send caused by a later receive at its own location.
        (lambda evs: replace(evs, "ctrl", 2, cause=EventRef("ctrl", 3)), "localCausal"),
        # globalCausal: a receive before its send.
        (lambda evs: replace(evs, "ctrl", 0, time=F(1, 2)), "globalCausal"),
        # causedBy: a link to a missing event, a send caused by a send.
        (lambda evs: replace(evs, "motor", 0, cause=EventRef("ctrl", 99)), "causedBy"),
        (lambda evs: replace(evs, "ctrl", 2, cause=EventRef("ctrl", 1)), "causedBy"),
    ],
)
def test_each_mutation_is_caught_by_its_axiom(mutate, axiom: str) -> None:  # type: ignore[no-untyped-def]
    whole, streamed = both(mutate(build_events()))
    assert axiom in whole
    assert axiom in streamed


def test_cause_cycle_is_causal_wf_violation() -> None:
    evs = build_events(1)
    # The sensor's send now claims to be caused by... nothing legal; make the receive at the
    # controller the cause of the sensor send while the sensor send causes that receive.
    evs = replace(evs, "sensor", 0, cause=EventRef("ctrl", 0))
    whole, streamed = both(evs)
    assert "causalWf" in whole and "causalWf" in streamed
    # A cycle through several locations and local order: motor#0 → sensor send → ctrl#0 → … → motor#0.
    evs = replace(build_events(1), "sensor", 0, cause=EventRef("motor", 1))
    whole, streamed = both(evs)
    assert "causalWf" in whole and "causalWf" in streamed
    # No cycle: a link backward in time without closing a loop is globalCausal only.
    evs = replace(build_events(1), "motor", 1, time=F(21, 10))
    whole, _ = both(evs)
    assert "causalWf" not in whole


def test_horizon_too_short_is_reported() -> None:
    tr = Trace(build_events())
    vs = check_event_axioms_stream(iter_trace_by_time(tr), GAP, horizon=F(1, 10))
    assert "horizon" in names(vs)


def test_bad_min_gap_and_stream_order() -> None:
    tr = Trace(build_events())
    with pytest.raises(InputError) as ei:
        check_event_axioms(tr, F(0))
    assert ei.value.field == "min_gap"
    with pytest.raises(InputError):
        check_event_axioms(tr, {"sensor": GAP})
    evs = build_events()
    with pytest.raises(InputError):
        check_event_axioms_stream(reversed(evs), GAP)


def test_caused_by_is_happened_before(trace: Trace) -> None:
    s0 = EventRef("sensor", 0)
    assert caused_by(trace, s0, EventRef("motor", 1))      # through ctrl
    assert caused_by(trace, s0, EventRef("ctrl", 5))        # local order after the link
    assert caused_by(trace, EventRef("ctrl", 0), EventRef("ctrl", 2))
    assert not caused_by(trace, EventRef("ctrl", 2), EventRef("ctrl", 0))
    assert not caused_by(trace, EventRef("motor", 0), s0)
    assert not caused_by(trace, s0, s0)
    assert not caused_by(trace, EventRef("sensor", 1), EventRef("motor", 1))
    with pytest.raises(InputError):
        caused_by(trace, s0, EventRef("nowhere", 0))


@settings(max_examples=150, deadline=None)
@given(mutations("time", "cause", "start", "drop", "index"))
def test_stream_and_trace_checkers_agree(edits: list[Mutation]) -> None:
    tr = Trace(mutated_events(edits))
    whole = names(check_event_axioms(tr, GAP))
    streamed = names(check_event_axioms_stream(iter_trace_by_time(tr), GAP))
    assert (whole == set()) == (streamed == set())
    if "indexDistinct" in whole:
        # A repeated index makes `localEvts l n`, hence every link to it, ambiguous.
        assert "indexDistinct" in streamed
        return
    assert whole - {"causalWf"} == streamed - {"causalWf"}
    assert "causalWf" not in streamed or "causalWf" in whole
