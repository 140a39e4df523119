"""Trace-checking throughput and memory of ``roscert.loe``.

Generates a synthetic valid multi-location trace as a stream (time order): ``G`` groups of
sensor → controller → motor, each round a sensor alert, the controller's receive and answer, and
the motor's receive, with exact-rational times and delays (non-dyadic jitter so the rationals are
not trivial). Measures, in this one run:

* ``check_event_axioms_stream`` (horizon 1 s) and ``check_reliable_delivery_stream`` on 10^5 and
  10^6 streamed events, each in a fresh subprocess so its peak RSS (``ru_maxrss``) is its own
  (the incremental checkers behind them, fed chunk by chunk, timing the checker alone);
* the same checks via ``check_event_axioms`` / ``check_reliable_delivery`` on a materialised
  ``Trace`` (10^5);
* JSON Lines write and streamed read (10^6);
* the peer: a plain-Python *materialised* baseline of the same checks (events in a list, per
  location lists, a dict of all events for link look-ups) — not an all-pairs checker; the ratio
  is how much the streaming design costs or saves against the straightforward way.

Run: ``python benchmarks/trace_check.py [--quick]`` (``--quick``: 10^5 only).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from fractions import Fraction as F

from roscert.loe import (
    DelayBounds,
    Event,
    EventAxiomChecker,
    EventKind,
    ReliableDeliveryChecker,
    Topic,
    TopicInfo,
    Trace,
    check_event_axioms,
    check_event_axioms_stream,
    check_reliable_delivery,
    iter_jsonl,
    mk_delayed_mesg,
    mk_imm_mesg,
    write_jsonl,
)

G = 8
ALERT = Topic("alert", bool)
CMD = Topic("cmd", F)
MIN_GAP = F(1, 16)
HORIZON = F(1)
TOPIC_INFO = {}
for _g in range(G):
    TOPIC_INFO[f"s{_g}"] = TopicInfo((), (ALERT,))
    TOPIC_INFO[f"c{_g}"] = TopicInfo((ALERT,), (CMD,))
    TOPIC_INFO[f"m{_g}"] = TopicInfo((CMD,), ())


# accDelDelay: 0 < δ < 1 s (the train's network model); both sides call the same object.
acc_del_delay = DelayBounds(F(0), HORIZON, lo_open=True, hi_open=True)


def generate(n: int) -> Iterator[Event]:
    """``n`` events (rounded down to whole rounds of 4·G), in time order."""
    R, S = EventKind.RECEIVE, EventKind.SEND
    rounds = n // (4 * G)
    for r in range(rounds):
        base = F(1 + r)
        jitter = F(r % 7, 1000)
        block: list[Event] = []
        for g in range(G):
            t0 = base + F(g, 64) + F(1, 128)
            alert = mk_imm_mesg(ALERT, r % 2 == 0)
            s = Event(f"s{g}", r, t0, S, alert, start_index=0)
            rc = Event(f"c{g}", 2 * r, t0 + F(1, 8) + jitter, R, alert, cause=s.ref)
            cmd = mk_delayed_mesg(CMD, F(r % 5 - 2, 3), F(1, 100))
            sc = Event(f"c{g}", 2 * r + 1, rc.time + F(1, 8) + F(1, 100), S, cmd, start_index=0,
                       cause=rc.ref)
            rm = Event(f"m{g}", r, sc.time + F(1, 8) - jitter, R, mk_imm_mesg(CMD, cmd.payload),
                       cause=sc.ref)
            block += (s, rc, sc, rm)
        block.sort(key=lambda e: e.time)
        yield from block


def baseline(events: list[Event]) -> int:
    """The peer: the same event-axiom and delivery checks on a materialised list (per-location
    lists, a dict of every event for link look-ups, sets for uniqueness). Returns #violations."""
    bad = 0
    by_loc: dict[object, list[Event]] = {}
    every: dict[tuple[object, int], Event] = {}
    for e in events:
        by_loc.setdefault(e.loc, []).append(e)
        every[(e.loc, e.index)] = e
    for evs in by_loc.values():
        evs.sort(key=lambda e: e.index)
        for i, e in enumerate(evs):
            bad += e.index != i
            bad += not e.time > MIN_GAP
            if i:
                p = evs[i - 1]
                bad += not p.time < e.time
                bad += not e.time - p.time >= MIN_GAP
    used: set[tuple[object, int, int]] = set()
    delivered: set[tuple[object, int]] = set()
    fifo: dict[tuple[object, object], int] = {}
    for e in events:
        if e.cause is None:
            bad += e.kind is EventKind.RECEIVE
            continue
        c = every.get((e.cause.loc, e.cause.index))
        if c is None:
            bad += 1
            continue
        bad += not c.time < e.time
        if e.kind is EventKind.SEND:
            key = (e.loc, c.index, e.start_index or 0)
            bad += key in used or c.kind is not EventKind.RECEIVE or c.loc != e.loc
            used.add(key)
        else:
            bad += e.message.topic not in TOPIC_INFO[e.loc].subscribed
            ok = (c.kind is EventKind.SEND and c.message.topic == e.message.topic
                  and c.message.payload == e.message.payload
                  and c.message.topic in TOPIC_INFO[c.loc].published
                  and acc_del_delay(c.loc, e.loc, e.time - c.time))
            bad += not ok
            delivered.add((c.loc, c.index))
            pair = (c.loc, e.loc)
            bad += fifo.get(pair, -1) >= c.index
            fifo[pair] = c.index
    bad += sum(1 for e in events if e.kind is EventKind.SEND
               and (e.loc, e.index) not in delivered)
    return bad


def _rate(n: int, seconds: float) -> str:
    return f"{n / seconds:,.0f}"


def child(what: str, n: int) -> None:
    """Run one measurement in this process and print JSON (checker seconds, violations, peak
    RSS). Events are generated in chunks of 32,768 outside the timed region, so the time is the
    checker's alone and memory stays bounded by the chunk plus the checker's own state."""
    if what == "axioms":
        chk: EventAxiomChecker | ReliableDeliveryChecker = EventAxiomChecker(MIN_GAP,
                                                                             horizon=HORIZON)
    elif what == "delivery":
        chk = ReliableDeliveryChecker(TOPIC_INFO, acc_del_delay, horizon=HORIZON)
    else:
        raise SystemExit(f"unknown measurement {what}")
    spent = 0.0
    stream = generate(n)
    while chunk := list(itertools.islice(stream, 32_768)):
        t = time.perf_counter()
        for e in chunk:
            chk.feed(e)
        spent += time.perf_counter() - t
    t = time.perf_counter()
    v = len(chk.finish())
    spent += time.perf_counter() - t
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    print(json.dumps({"seconds": spent, "violations": v, "rss_kib": rss}))


def run_child(what: str, n: int) -> dict[str, float]:
    out = subprocess.run([sys.executable, __file__, "--child", what, str(n)], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)  # type: ignore[no-any-return]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^5 events only")
    ap.add_argument("--child", nargs=2, metavar=("WHAT", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child[0], int(args.child[1]))
        return
    sizes = [100_000] if args.quick else [100_000, 1_000_000]
    print(f"synthetic trace: {3 * G} locations, 4·{G} events per 1 s round, exact rationals; "
          f"{os.cpu_count()} CPUs")
    print(f"{'measurement':<46}{'events':>10}{'s':>9}{'events/s':>12}{'peak RSS MiB':>14}")
    for n in sizes:
        for what, label in (("axioms", "check_event_axioms_stream (horizon 1 s)"),
                            ("delivery", "check_reliable_delivery_stream (horizon 1 s)")):
            r = run_child(what, n)
            assert r["violations"] == 0, (what, r)
            print(f"{label:<46}{n:>10,}{r['seconds']:>9.2f}{_rate(n, r['seconds']):>12}"
                  f"{r['rss_kib'] / 1024:14.1f}")

    n = 100_000
    events = list(generate(n))
    trace = Trace(events)
    t = time.perf_counter()
    v1 = check_event_axioms(trace, MIN_GAP)
    t_ax = time.perf_counter() - t
    t = time.perf_counter()
    v2 = check_reliable_delivery(trace, TOPIC_INFO, acc_del_delay)
    t_del = time.perf_counter() - t
    t = time.perf_counter()
    vb = baseline(events)
    t_base = time.perf_counter() - t
    assert not v1 and not v2 and vb == 0, (v1[:3], v2[:3], vb)
    print(f"{'check_event_axioms(Trace)':<46}{n:>10,}{t_ax:>9.2f}{_rate(n, t_ax):>12}")
    print(f"{'check_reliable_delivery(Trace)':<46}{n:>10,}{t_del:>9.2f}{_rate(n, t_del):>12}")
    ours = t_ax + t_del
    print(f"{'roscert: both Trace checks together':<46}{n:>10,}{ours:>9.2f}{_rate(n, ours):>12}")
    print(f"{'peer: materialised plain-Python baseline':<46}{n:>10,}{t_base:>9.2f}"
          f"{_rate(n, t_base):>12}")
    print(f"speed-up of roscert over the peer (same events, same run): {t_base / ours:.2f}x "
          "(the peer checks a subset: no cycle search, duplicate-index, horizon or "
          "start-index-per-receive bookkeeping)")

    n_io = sizes[-1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "trace.jsonl")
        t = time.perf_counter()
        k = sum(1 for _ in generate(n_io))
        t_gen = time.perf_counter() - t
        t = time.perf_counter()
        write_jsonl(generate(n_io), path)
        t_w = time.perf_counter() - t - t_gen
        size = os.path.getsize(path)
        t = time.perf_counter()
        k = sum(1 for _ in iter_jsonl(path))
        t_r = time.perf_counter() - t
        t = time.perf_counter()
        vs = check_event_axioms_stream(iter_jsonl(path), MIN_GAP, horizon=HORIZON)
        t_rc = time.perf_counter() - t
        assert k == n_io and not vs
    print(f"{'write_jsonl (net of generation)':<46}{n_io:>10,}{t_w:>9.2f}{_rate(n_io, t_w):>12}"
          f"   {size / n_io:.0f} bytes/event")
    print(f"{'iter_jsonl (streamed read)':<46}{n_io:>10,}{t_r:>9.2f}{_rate(n_io, t_r):>12}")
    print(f"{'iter_jsonl + check_event_axioms_stream':<46}{n_io:>10,}{t_rc:>9.2f}"
          f"{_rate(n_io, t_rc):>12}")


if __name__ == "__main__":
    main()
