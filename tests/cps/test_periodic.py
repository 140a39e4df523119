"""The periodic sensor device spec and the controller timer (issue 16)."""

from __future__ import annotations

import dataclasses
import sys
from fractions import Fraction as Q
from pathlib import Path

import pytest

from roscert.agents import QInterval
from roscert.cps import PeriodicSensor, controller_timer
from roscert.errors import SpecError
from roscert.loe import Topic, mk_imm_mesg
from roscert.sim import simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "verify"))
from loop_cart import BANG_BANG, POS, position, sensor  # noqa: E402


@pytest.mark.parametrize("plant", ["nominal", "random", "adversarial"])
def test_simulated_loop_passes_check(plant: str) -> None:
    run = simulate(BANG_BANG.cps, plant, seed=5)
    rep = BANG_BANG.cps.check(run)
    assert rep.ok, rep.violations
    sends = [e for e in run.trace.at("SENSOR") if e.is_send]
    assert len(sends) == len(sensor.samples()) == 120


def _tampered(run, index: int, *, payload=None, time=None):
    evs = list(run.trace.at("SENSOR"))
    e = evs[index]
    evs[index] = dataclasses.replace(
        e, message=mk_imm_mesg(POS, payload) if payload is not None else e.message,
        time=time if time is not None else e.time)
    return evs


def test_check_catches_a_reading_off_by_more_than_the_error() -> None:
    run = simulate(BANG_BANG.cps, "nominal")
    e = run.trace.at("SENSOR")[10]
    true = position(run.physics)(sensor.samples()[10])
    assert sensor.check(run.physics, _tampered(run, 10, payload=true + sensor.error)) == []
    bad = sensor.check(run.physics, _tampered(run, 10, payload=true + sensor.error + Q(1, 10**6)))
    assert [v.axiom for v in bad] == ["PeriodicSensor.error"]
    late = sensor.check(run.physics, _tampered(run, 10, time=sensor.samples()[10] + Q(1, 40)))
    assert [v.axiom for v in late] == ["PeriodicSensor.delay"]
    assert e.is_send


def test_check_catches_missing_readings() -> None:
    run = simulate(BANG_BANG.cps, "nominal")
    evs = list(run.trace.at("SENSOR"))[:-1]
    assert [v.axiom for v in sensor.check(run.physics, evs)] == ["PeriodicSensor.count"]


@pytest.mark.parametrize(("kw", "field"), [
    ({"period": Q(0)}, "sensor.period"),
    ({"delay": QInterval(Q(0), Q(1, 10))}, "sensor.delay"),
    ({"error": Q(-1)}, "sensor.error"),
    ({"until": Q(1, 20)}, "sensor.until"),
    ({"bias": Q(1)}, "sensor.bias"),
])
def test_bad_sensor_parameters_name_the_field(kw, field) -> None:
    args = {"period": Q(1, 10), "delay": QInterval(Q(0), Q(1, 50)), "error": Q(1, 100),
            "until": Q(1)} | kw
    with pytest.raises(SpecError) as exc:
        PeriodicSensor(POS, position, **args)
    assert exc.value.field == field


def test_controller_timer_ticks_within_jitter() -> None:
    tick = Topic("TICK", Q)
    timer = controller_timer(tick, Q(1, 20), Q(1, 100), Q(1))
    assert len(timer.sends) == 20
    assert timer.sends[3].window == QInterval(Q(4, 20) - Q(1, 100), Q(4, 20) + Q(1, 100))
    with pytest.raises(SpecError) as exc:
        controller_timer(tick, Q(1, 20), Q(1, 40), Q(1))
    assert exc.value.field == "timer.jitter"
