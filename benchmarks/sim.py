"""Simulator throughput: simulated events/s and CPS.check events/s on a long ping-pong run, and
vectorised unicycle-campaign runs/s on an iCreate-like schedule.

Prints a table of each figure against its target (the "peer" figure of the issue) and the ratio,
measured in this run. Run: ``python benchmarks/sim.py [--kicks N] [--runs N]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from fractions import Fraction as F

from roscert.agents import SoftwareAgent
from roscert.cps import CPS, CPSBuilder, DelayBounds, ExternalAgent, ExternalSend, NetworkModel
from roscert.loe import Message, Topic, mk_delayed_mesg, mk_imm_mesg
from roscert.sim import Simulator, unicycle_campaign

PING = Topic("ping", int)
PONG = Topic("pong", int)


@dataclass(frozen=True)
class Bouncer:
    out: Topic
    limit: int

    def handle(self, state: int, msg: Message) -> tuple[int, list[Message]]:
        if msg.payload >= self.limit:
            return state, []
        return state + 1, [mk_delayed_mesg(self.out, msg.payload + 1, F(1, 100))]


def long_cps(kicks: int) -> CPS:
    b = CPSBuilder().add_topic(PING, PONG)
    b.add_agent("A", SoftwareAgent(Bouncer(PING, 8), 0, (PONG,), (PING,), F(1, 50), F(1, 200)))
    b.add_agent("B", SoftwareAgent(Bouncer(PONG, 8), 0, (PING,), (PONG,), F(1, 50), F(1, 200)))
    b.add_agent("ext", ExternalAgent(tuple(ExternalSend.at(1 + k, mk_imm_mesg(PONG, 0))
                                           for k in range(kicks))))
    return b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 20)), F(1, 1000))).build()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--kicks", type=int, default=1000)
    ap.add_argument("--runs", type=int, default=100_000)
    args = ap.parse_args()
    cps = long_cps(args.kicks)
    rows = []
    for plant in ("nominal", "random", "adversarial"):
        t0 = time.perf_counter()
        ex = Simulator(cps, plant, seed=1).run()
        dt = time.perf_counter() - t0
        rows.append((f"sim events/s ({plant})", len(ex.trace) / dt, 20_000))
    t0 = time.perf_counter()
    rep = cps.check(ex)
    dt = time.perf_counter() - t0
    assert rep.ok, str(rep)
    rows.append(("CPS.check events/s", len(ex.trace) / dt, 20_000))
    # iCreate-like schedule: turn, stop, drive, stop (target (1, 1), rotspeed 1/2, linspeed 1/10)
    cmds = [(0.0, 0.5), (0.0, 0.0), (0.1, 0.0), (0.0, 0.0)]
    times = [(1.0, 1.02), (2.571, 2.591), (3.571, 3.591), (17.713, 17.733)]
    eps = [(0.002, 0.01), (0.0, 0.0), (0.002, 0.005), (0.0, 0.0)]
    t0 = time.perf_counter()
    res = unicycle_campaign(cmds, times, 0.2, eps, args.runs, 18.0, seed=1)
    dt = time.perf_counter() - t0
    rows.append(("campaign adversarial runs/s", res.n / dt, 10_000))
    print(f"{'measure':34} {'roscert':>12} {'target':>10} {'ratio':>7}")
    for name, val, target in rows:
        print(f"{name:34} {val:12.0f} {target:10d} {val / target:7.2f}")
    print(f"({len(ex.trace)} events per simulated run; campaign n = {res.n}; "
          f"x in [{res.x.min():.4f}, {res.x.max():.4f}] m)")


if __name__ == "__main__":
    main()
