from fractions import Fraction as F

import pytest

from conftest import PING, PONG, VELOCITY, Bouncer, ping_pong, robot_cps
from roscert.agents import SoftwareAgent
from roscert.cps import CPSBuilder, DelayBounds, ExternalAgent, ExternalSend, NetworkModel
from roscert.errors import InputError
from roscert.loe import EventKind, mk_imm_mesg
from roscert.physics import changes_to
from roscert.sim import (
    PLANTS,
    AdversarialPlant,
    InfeasibleRun,
    NominalPlant,
    Objective,
    RandomPlant,
    Simulator,
    make_plant,
    simulate,
    simulate_many,
)


def test_nominal_ping_pong_passes_check_and_threads_state(pingpong) -> None:
    ex = simulate(pingpong)
    assert pingpong.check(ex).ok
    a = ex.trace.at("A")
    # A answers 0, 2, 4, ... and its sends are procTime + delay after each receive
    sends = [e for e in a if e.kind is EventKind.SEND]
    assert [e.message.payload for e in sends] == list(range(1, 21, 2))
    for e in sends:
        r = ex.trace.get(e.cause)
        assert e.time - r.time == F(1, 20) + F(1, 10)


def test_thousands_of_seeded_runs_pass_check() -> None:
    cps = ping_pong(limit=6, kicks=2)
    for seed in range(600):
        plant = "random" if seed % 2 else "adversarial"
        ex = simulate(cps, plant, seed=seed)
        rep = cps.check(ex)
        assert rep.ok, (seed, str(rep))


def test_robot_runs_pass_check_for_every_plant() -> None:
    cps = robot_cps(targets=2)
    for seed in range(40):
        for plant in PLANTS:
            ex = simulate(cps, plant, seed=seed)
            rep = cps.check(ex)
            assert rep.ok, (plant, seed, str(rep))


def test_reproducible_from_seed() -> None:
    cps = robot_cps()
    a, b = simulate(cps, "random", seed=7), simulate(cps, "random", seed=7)
    assert a.trace == b.trace and a.physics.lin_vel == b.physics.lin_vel
    c = simulate(cps, "random", seed=8)
    assert a.trace != c.trace


def test_adversarial_pushes_the_named_signal() -> None:
    cps = robot_cps()
    up = simulate(cps, AdversarialPlant(Objective({"lin_vel": 1, "omega": 1}, timing=1)))
    down = simulate(cps, AdversarialPlant(Objective({"lin_vel": -1, "omega": -1}, timing=-1)))
    nominal = simulate(cps)
    t = F(30)
    dist = [ex.physics.lin_vel.integrate(F(0), t) for ex in (down, nominal, up)]
    assert dist[0] < dist[1] < dist[2]
    assert cps.check(up).ok and cps.check(down).ok
    # bang-bang: after the reaction time the velocity sits at v + eps = 1/2 + 1/40
    recv = [e for e in up.trace.at("robot") if e.message.payload.rad != 0][0]
    assert up.physics.lin_vel(recv.time + F(1, 5)) == F(1, 2) + F(1, 40)


def test_actuated_signals_satisfy_changes_to() -> None:
    cps = robot_cps()
    ex = simulate(cps, "random", seed=3)
    evs = list(ex.trace.at("robot"))
    for e, nxt in zip(evs, evs[1:] + [None], strict=False):
        t = nxt.time if nxt else F(40)
        cmd = e.message.payload
        assert changes_to(ex.physics.lin_vel, e.time, t, cmd.rad, F(1, 5), abs(cmd.rad) / 20)
        assert e.message.topic == VELOCITY


def test_infeasible_timing_is_reported() -> None:
    # A answers with procTime 0 and timingAcc 1/10000: its send cannot be minGap after the receive
    b = CPSBuilder().add_topic(PING, PONG)
    b.add_agent("A", SoftwareAgent(Bouncer(PING, 5, F(0)), 0, (PONG,), (PING,), F(0), F(1, 10**4)))
    b.add_agent("B", SoftwareAgent(Bouncer(PONG, 5, F(0)), 0, (PING,), (PONG,), F(1, 20),
                                   F(1, 100)))
    b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 20)), min_gap=F(1, 1000)))
    b.add_agent("ext", ExternalAgent((ExternalSend.at(1, mk_imm_mesg(PONG, 0)),)))
    with pytest.raises(InfeasibleRun, match="minGap"):
        simulate(b.build())


def test_plant_registry_and_validation() -> None:
    assert set(PLANTS) == {"nominal", "random", "adversarial"}
    assert isinstance(make_plant("random", seed=1), RandomPlant)
    with pytest.raises(InputError, match="unknown plant"):
        make_plant("chaotic")
    with pytest.raises(InputError, match="direction"):
        Objective({"lin_vel": 2})
    ex = Simulator(ping_pong(), "nominal", until=F(3, 2)).run()
    assert all(e.time <= F(3, 2) for e in ex.trace)
    with pytest.raises(InputError, match="resolution"):
        RandomPlant(resolution=1)


def test_off_grid_delays_grow_the_time_base_exactly() -> None:
    # handler delays 1/7 s and timings in 1/30 s are not on the plants' grids: the simulator's
    # common denominator grows mid-run, and every send must still be exactly where SwSemantics
    # puts it
    b = CPSBuilder().add_topic(PING, PONG)
    b.add_agent("A", SoftwareAgent(Bouncer(PING, 8, F(1, 7)), 0, (PONG,), (PING,), F(1, 30),
                                   F(1, 90)))
    b.add_agent("B", SoftwareAgent(Bouncer(PONG, 8, F(2, 11)), 0, (PING,), (PONG,), F(1, 30),
                                   F(1, 90)))
    b.add_agent("ext", ExternalAgent((ExternalSend.at(F(13, 17), mk_imm_mesg(PONG, 0)),)))
    b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 20)), min_gap=F(1, 1000)))
    cps = b.build()
    plants: list = [make_plant(name, seed=seed) for name in PLANTS for seed in range(20)]
    plants += [_Thirteenths(k) for k in range(13)]
    for plant in plants:
        ex = simulate(cps, plant)
        assert cps.check(ex).ok, plant
        for e in ex.trace.at("A"):
            if e.kind is EventKind.SEND:
                r = ex.trace.get(e.cause)
                assert abs(e.time - (r.time + F(1, 30) + F(1, 7))) <= F(1, 90)


class _Thirteenths(NominalPlant):
    """A user plant choosing jitter on a grid of 1/13 of its interval (off every built-in grid),
    so the simulator's time base grows in the middle of a block."""

    def __init__(self, k: int) -> None:
        super().__init__()
        self.k = k

    def choose_time(self, kind, key, lo, hi, lo_open=False, hi_open=False):
        if kind != "jitter":   # only jitter is off-grid: the base grows after a block's delays
            return super().choose_time(kind, key, lo, hi, lo_open, hi_open)
        self.k = self.k % 11 + 1
        return lo + (hi - lo) * F(self.k, 13)


def test_simulate_many_is_chunkable_by_seed_ranges() -> None:
    cps = ping_pong(limit=4, kicks=2)

    def last(ex):
        return max(e.time for e in ex.trace)

    whole = simulate_many(cps, "random", range(0, 12), measure=last)
    parts = simulate_many(cps, "random", range(0, 5), measure=last) + simulate_many(
        cps, "random", range(5, 12), measure=last)
    assert whole == parts and len(set(whole)) > 6
    exs = simulate_many(cps, "adversarial", [3], resolution=10)
    assert exs[0].trace == simulate(cps, AdversarialPlant(resolution=10, seed=3)).trace
