"""The rate-limited motor for streamed commands (issue 16)."""

from __future__ import annotations

import sys
from fractions import Fraction as Q
from pathlib import Path

import pytest

from roscert.errors import SpecError
from roscert.loe import Event, EventKind, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, RateLimitedActuator
from roscert.sim import AdversarialPlant, Objective, simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "verify"))
from loop_cart import PROPORTIONAL_STREAMED, SPEED, streamed_motor  # noqa: E402


def _recv(index: int, t: Q, c: Q) -> Event:
    return Event("MOTOR", index, t, EventKind.RECEIVE, mk_imm_mesg(SPEED, c))


def test_setpoint_never_restarts_on_repeated_commands() -> None:
    # 0.3 m/s streamed every 0.1 s: a restarting (changesTo) motor may never move; this one
    # reaches 0.3 at t = 0.1 + 0.3 s whatever the repeats
    evs = [_recv(i, Q(1, 10) * (i + 1), Q(3, 10)) for i in range(10)]
    g = streamed_motor.setpoint(evs, 0)
    assert g(Q(1, 10)) == 0 and g(Q(2, 10)) == Q(1, 10) and g(Q(4, 10)) == Q(3, 10)
    assert g(Q(5)) == Q(3, 10)


def test_check_decides_the_band() -> None:
    evs = [_recv(0, Q(1, 10), Q(1, 5))]
    g = streamed_motor.setpoint(evs, 0)
    assert streamed_motor.check({"v": g}, evs) == []
    assert streamed_motor.check({"v": g.scale(Q(21, 20))}, evs) == []
    too_fast = g.scale(Q(22, 20))
    assert [v.axiom for v in streamed_motor.check({"v": too_fast}, evs)] == ["RateLimited.band"]
    lazy = PiecewisePolynomial.constant(0)   # "never obeys" is not admitted
    assert [v.axiom for v in streamed_motor.check({"v": lazy}, evs)] == ["RateLimited.band"]


@pytest.mark.parametrize("plant", ["nominal", "random", "adv+", "adv-"])
def test_simulated_streamed_loop_passes_check(plant: str) -> None:
    p = {"adv+": AdversarialPlant(Objective({"v": 1}, 1), seed=2),
         "adv-": AdversarialPlant(Objective({"v": -1}, -1), seed=2)}.get(plant, plant)
    run = simulate(PROPORTIONAL_STREAMED.cps, p, seed=4)
    rep = PROPORTIONAL_STREAMED.cps.check(run)
    assert rep.ok, {k: v[:2] for k, v in rep.violations.items() if v}


def test_envelope_contains_the_simulated_signal() -> None:
    run = simulate(PROPORTIONAL_STREAMED.cps, "random", seed=9)
    evs = run.trace.at("MOTOR")
    env = streamed_motor.envelope(evs)["v"]
    v = run.physics.v
    for k in range(0, 1200, 7):
        t = Q(k, 100)
        assert env.bounds_at(t).contains(v(t))


def test_bad_parameters_name_the_field() -> None:
    with pytest.raises(SpecError) as exc:
        RateLimitedActuator(SPEED, ("v",), lambda c: (c,), (Q(0),), Q(1, 20), Q(0))
    assert exc.value.field == "max_accel"
    with pytest.raises(SpecError) as exc:
        RateLimitedActuator(SPEED, ("v",), lambda c: (c,), (Q(1),), Q(1), Q(0))
    assert exc.value.field == "rel_error"
