"""Sensor devices in the simulator: emission windows, re-planning when the physics changes, and
the train CPS (built from ``roscert.robots.train``'s public specs) passing ``CPS.check``."""

from __future__ import annotations

import functools
from fractions import Fraction as F
from typing import Any, cast

import pytest

from roscert.agents import SoftwareAgent
from roscert.cps import (
    CPS,
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
    PhysicalModel,
    ZoneAlert,
)
from roscert.errors import SpecError
from roscert.loe import EventKind, Topic, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, TrainModel, VelocityActuator, check_train_physics
from roscert.robots.train import (
    BASEMOTOR,
    LEFT,
    MOTOR,
    PSENSOR,
    RIGHT,
    SWCONTROLLER,
    ProximitySensor,
    SlowMotorQ,
    TrainParams,
    controller,
    proxsensor,
    sensor_view,
)
from roscert.sim import PLANTS, Simulator, make_plant, simulate

CMD = Topic("cmd", F)
ALERT = PSENSOR   # the train sensor spec checks its topic


def test_zone_alert_windows_are_greedy_and_exact() -> None:
    z = ZoneAlert(F(2), F(1), mk_imm_mesg(ALERT, True))
    d = PiecewisePolynomial.piecewise_linear([(0, 10), (10, 0)])   # d = 10 − t: zone from t = 8
    w = z.next_send(d, [], F(0))
    assert (w.lo, w.hi, w.lo_open, w.hi_open) == (8, 9, True, True)
    w = z.next_send(d, [F(17, 2)], F(17, 2))   # still in the zone at the last send
    assert (w.lo, w.hi) == (F(17, 2), F(19, 2))
    assert z.next_send(PiecewisePolynomial.constant(5), [], F(0)) is None
    # a quadratic crossing (irrational: 10 − t²/2 = 2 at t = 4) is bracketed inside the window
    q = PiecewisePolynomial([0], [[10, 0, F(-1, 2)]])
    w = z.next_send(q, [], F(0))
    assert F(4) == w.lo and w.hi == 5 and w.lo_open
    q2 = PiecewisePolynomial([0], [[10, 0, F(-1, 3)]])   # t* = √24
    w = z.next_send(q2, [], F(0))
    assert w.lo ** 2 > 24 and (w.hi - 1) ** 2 < 24 and w.lo - (w.hi - 1) <= F(1, 2**20)
    with pytest.raises(SpecError, match="min_interval"):
        ZoneAlert(F(2), F(1), mk_imm_mesg(ALERT, True), min_interval=F(1))


class _Sink:
    def handle(self, state: int, msg: Any) -> tuple[int, list[Any]]:
        return state + 1, []


def _line_cps(stop_at: F | None, horizon: F) -> CPS:
    """A cart at 1 m/s towards a wall at 10 m; a sensor alerts within 1 s of the end being within
    2 m of it; an operator may command a stop (reacTime 1/2) at ``stop_at``."""
    motor = VelocityActuator(CMD, ("v",), lambda c: (c,), F(1, 2), lambda c: (F(0),), F(1),
                             (F(1),))
    b = CPSBuilder().add_topic(CMD, ALERT)
    b.add_agent("motor", DeviceAgent(motor, (CMD,), view=lambda tr: {"v": tr.vel_x},
                                     drives={"v": "vel_x"}))
    def dist(tr: Any) -> PiecewisePolynomial:
        return PiecewisePolynomial.constant(10) - tr.pos_x

    b.add_agent("sensor", DeviceAgent(ProximitySensor(F(2), F(1), True, horizon), (), (ALERT,),
                                      view=dist,
                                      emission=ZoneAlert(F(2), F(1), mk_imm_mesg(ALERT, True))))
    b.add_agent("sink", SoftwareAgent(_Sink(), 0, (ALERT,), (), F(1, 100), F(1, 100)))
    # without a stop the operator only reverses the cart at t = 100, long after the wall
    stop = (stop_at, F(0)) if stop_at is not None else (F(100), F(-1))
    b.add_agent("operator", ExternalAgent((ExternalSend.at(stop[0], mk_imm_mesg(CMD, stop[1])),)))
    b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), F(1, 100)))
    b.physics(cast(PhysicalModel, TrainModel(F(0), F(1))), check=check_train_physics)
    return b.build()


def test_a_planned_send_is_dropped_when_the_physics_changes() -> None:
    # stopped at t ≈ 5 (before the zone at 8): the send planned in (8, 9) must disappear
    cps = _line_cps(F(5), F(30))
    ex = simulate(cps, horizon=F(30))
    assert list(ex.trace.at("sensor")) == []
    assert cps.check(ex).ok
    # stopped at 8.2, inside the zone: alerts keep coming (every < 1 s) until the horizon
    cps = _line_cps(F(41, 5), F(30))
    for plant in PLANTS:
        ex = simulate(cps, plant, seed=3, horizon=F(30))
        rep = cps.check(ex)
        assert rep.ok, (plant, str(rep))
        times = [e.time for e in ex.trace.at("sensor")]
        assert times[0] > 8 and times[-1] > 29 and len(times) >= 21
        assert all(b - a < 1 for a, b in zip(times, times[1:], strict=False))


def test_horizon_stops_emissions_but_finishes_the_run() -> None:
    ex = simulate(_line_cps(None, F(7)), horizon=F(7))
    assert list(ex.trace.at("sensor")) == []          # the zone starts at t = 8
    assert len(ex.trace.at("motor")) == 1             # the operator's late command still lands
    cps = _line_cps(None, F(30))
    ex = simulate(cps, "adversarial", seed=1, horizon=F(30))
    sends = ex.trace.at("sensor")
    assert len(sends) > 20 and sends[-1].time <= 30 and cps.check(ex).ok


def _train(p: TrainParams, horizon: F) -> CPS:
    """The train CPS (spec §3) from the train example's public specs, its sensors given the
    ``ZoneAlert`` emission of ``ProximitySensor`` (sampling at least every half second)."""
    b = CPSBuilder().add_topic(MOTOR, PSENSOR)
    for side in (LEFT, RIGHT):
        b.add_agent(proxsensor(side), DeviceAgent(
            ProximitySensor(p.alert_dist, p.max_delay, side, horizon), publishes=(PSENSOR,),
            view=functools.partial(sensor_view, p, side),
            emission=ZoneAlert(p.alert_dist, p.max_delay, mk_imm_mesg(PSENSOR, side),
                               min_interval=F(1, 2))))
    b.add_agent(SWCONTROLLER, controller(p), legacy=p.controller_timing == "legacy")
    b.add_agent(BASEMOTOR, DeviceAgent(
        SlowMotorQ(p.reaction_time, p.initial_vel, p.motor_policy), subscribes=(MOTOR,),
        view=lambda tr: {"velX": tr.vel_x}, drives={"velX": "vel_x"}))
    b.network(NetworkModel(DelayBounds.below(p.net_delay), p.min_gap))
    b.physics(cast(PhysicalModel, TrainModel(p.initial_pos, p.initial_vel)),
              check=check_train_physics)
    return b.build()


@pytest.mark.parametrize("policy", ["ignore_repeats", "restart"])
def test_simulated_train_passes_check_and_bounces(policy: str) -> None:
    p = TrainParams(motor_policy=policy, controller_timing="swsemantics")
    H = F(300)
    cps = _train(p, H)
    for plant in PLANTS:
        for seed in range(4):
            ex = Simulator(cps, make_plant(plant, seed=seed), horizon=H).run()
            rep = cps.check(ex)
            assert rep.ok, (plant, seed, str(rep))
            lo, hi = ex.physics.pos_x.value_range(0, H)
            # it reached both alert zones and was turned back before the walls
            assert lo < -p.threshold and hi > p.threshold
            assert hi + p.half_width < p.boundary and lo - p.half_width > -p.boundary
            for side in (LEFT, RIGHT):
                assert any(e.kind is EventKind.SEND for e in ex.trace.at(proxsensor(side)))


def test_legacy_controller_nominal_train_passes_check() -> None:
    p = TrainParams(motor_policy="ignore_repeats")
    cps = _train(p, F(200))
    ex = simulate(cps, horizon=F(200))
    assert cps.check(ex).ok and len(ex.trace) > 20


def test_publishing_device_needs_an_emission_model() -> None:
    p = TrainParams(motor_policy="ignore_repeats")
    b = CPSBuilder().add_topic(MOTOR, PSENSOR)
    for side in (LEFT, RIGHT):
        b.add_agent(proxsensor(side), DeviceAgent(
            ProximitySensor(p.alert_dist, p.max_delay, side), publishes=(PSENSOR,),
            view=functools.partial(sensor_view, p, side)))
    b.add_agent(SWCONTROLLER, controller(p))
    b.add_agent(BASEMOTOR, DeviceAgent(SlowMotorQ(p.reaction_time, p.initial_vel, "restart"),
                                       subscribes=(MOTOR,), drives={"velX": "vel_x"}))
    b.network(NetworkModel(DelayBounds.below(1), p.min_gap))
    b.physics(cast(PhysicalModel, TrainModel(F(0), F(1))))
    with pytest.raises(SpecError, match="emission"):
        Simulator(b.build())


def test_adversarial_sensor_sends_as_late_as_allowed() -> None:
    cps = _line_cps(F(41, 5), F(30))
    ex = simulate(cps, "adversarial", seed=2, horizon=F(30))
    times = [e.time for e in ex.trace.at("sensor")]
    # zone from t = 8 (open window (8, 9)): the first alert one grid step before 9
    assert times[0] == 9 - F(1, 1000)
    nominal = simulate(cps, horizon=F(30))
    assert nominal.trace.at("sensor")[0].time == F(17, 2)
    assert len(times) < len(nominal.trace.at("sensor"))
