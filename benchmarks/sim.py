"""Simulator throughput: simulated events/s (every plant) and CPS.check events/s on a long
ping-pong run, vectorised unicycle-campaign runs/s on an iCreate-like schedule, the train with
simulated sensors against the train example's own generator, and the adversarial search's
simulations/s against plain adversarial runs.

Prints a table of each figure against its peer (the target of the issue, or the peer measured in
this run) and the ratio. Run: ``python benchmarks/sim.py [--kicks N] [--runs N]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from fractions import Fraction as F

from roscert.agents import SoftwareAgent
from roscert.cps import CPS, CPSBuilder, DelayBounds, ExternalAgent, ExternalSend, NetworkModel
from roscert.loe import Message, Topic, mk_delayed_mesg, mk_imm_mesg
from roscert.sim import Simulator, make_plant, search_extreme, unicycle_campaign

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
    rows += _train_rows()
    rows += _search_rows()
    print(f"{'measure':42} {'roscert':>10} {'peer':>10} {'ratio':>7}")
    for name, val, target in rows:
        print(f"{name:42} {val:10.0f} {target:10.0f} {val / target:7.2f}")
    print(f"({len(ex.trace)} events per simulated run; campaign n = {res.n}; "
          f"x in [{res.x.min():.4f}, {res.x.max():.4f}] m)")


def _train_rows() -> list[tuple[str, float, float]]:
    """The train CPS with ZoneAlert sensors in the generic simulator vs the train example's
    dedicated generator (``roscert.robots.train.simulate_run``), events/s over a few runs."""
    import functools
    from typing import cast

    from roscert.cps import DeviceAgent, PhysicalModel, ZoneAlert
    from roscert.physics import TrainModel, check_train_physics
    from roscert.robots import train as tr

    p = tr.TrainParams(motor_policy="restart", controller_timing="swsemantics")
    H = F(700)
    b = CPSBuilder().add_topic(tr.MOTOR, tr.PSENSOR)
    for side in (tr.LEFT, tr.RIGHT):
        b.add_agent(tr.proxsensor(side), DeviceAgent(
            tr.ProximitySensor(p.alert_dist, p.max_delay, side, H), publishes=(tr.PSENSOR,),
            view=functools.partial(tr.sensor_view, p, side),
            emission=ZoneAlert(p.alert_dist, p.max_delay, mk_imm_mesg(tr.PSENSOR, side),
                               min_interval=F(1, 2))))
    b.add_agent(tr.SWCONTROLLER, tr.controller(p))
    b.add_agent(tr.BASEMOTOR, DeviceAgent(
        tr.SlowMotorQ(p.reaction_time, p.initial_vel, p.motor_policy), subscribes=(tr.MOTOR,),
        view=lambda t: {"velX": t.vel_x}, drives={"velX": "vel_x"}))
    b.network(NetworkModel(DelayBounds.below(p.net_delay), p.min_gap))
    b.physics(cast(PhysicalModel, TrainModel(p.initial_pos, p.initial_vel)),
              check=check_train_physics)
    cps = b.build()
    rows = []
    for plant in ("nominal", "adversarial"):
        n, t0 = 0, time.perf_counter()
        for seed in range(3):
            n += len(Simulator(cps, make_plant(plant, seed=seed), horizon=H).run().trace)
        ours = n / (time.perf_counter() - t0)
        n, t0 = 0, time.perf_counter()
        for seed in range(3):
            n += tr.simulate_run(p, plant, seed=seed, visits=4).events
        peer = n / (time.perf_counter() - t0)
        rows.append((f"train+sensors events/s ({plant}) vs gen", ours, peer))
    return rows


def _search_rows() -> list[tuple[str, float, float]]:
    """search_extreme's simulations/s vs plain adversarial runs/s (the search's overhead)."""
    cps = long_cps(3)
    t0 = time.perf_counter()
    for seed in range(100):
        Simulator(cps, "adversarial", seed=seed).run()
    plain = 100 / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    res = search_extreme(cps, lambda ex: max(e.time for e in ex.trace), budget=100, seed=1,
                         check=False)
    ours = res.evaluations / (time.perf_counter() - t0)
    return [("search_extreme sims/s vs plain runs/s", ours, plain)]


if __name__ == "__main__":
    main()
