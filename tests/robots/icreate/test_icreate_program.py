"""The go-to-point program (spec §2.4): test vectors, handlers, number-type genericity."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest
from flint import arb, ctx, fmpq

from roscert.errors import BranchUndecided, InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import mk_imm_mesg
from roscert.reals import BallField, Real, atan2, rabs, sqrt, tapprox
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    TARGETPOS,
    VELOCITY,
    ICreateParams,
    controller,
    doubling_controller,
    robot_pure_program,
)

# Java-shim parameters of the spec's table: rotspeed 1/2, linspeed 1/10, delay 1, delRes 1000.
SHIM = ICreateParams(rotspeed=Q(1, 2), linspeed=Q(1, 10), delay=Q(1), del_res=1000,
                     del_eps=Q(1, 10000))

VECTORS = [
    ((1, 1), [Q(0), Q(1571, 1000), Q(1), Q(7071, 500)], Q(1, 2)),
    ((-1, 1), [Q(0), Q(589, 125), Q(1), Q(7071, 500)], Q(1, 2)),
    ((-1, -1), [Q(0), Q(589, 125), Q(1), Q(7071, 500)], Q(-1, 2)),
    ((-2, 0), [Q(0), Q(6283, 1000), Q(1), Q(20)], Q(1, 2)),
    ((0, -3), [Q(0), Q(1571, 500), Q(1), Q(30)], Q(-1, 2)),
    ((0, 0), [Q(0), Q(1571, 500), Q(1), Q(0)], Q(1, 2)),
]


@pytest.mark.parametrize(("target", "delays", "omega"), VECTORS)
def test_spec_vectors(target: tuple[int, int], delays: list[Q], omega: Q) -> None:
    out = robot_pure_program(Cart2D(Q(target[0]), Q(target[1])), SHIM)
    assert [d for d, _ in out] == delays
    assert all(type(d) is Q for d, _ in out)
    assert [c for _, c in out] == [Polar2D(Q(0), omega), Polar2D(Q(0), Q(0)),
                                   Polar2D(Q(1, 10), Q(0)), Polar2D(Q(0), Q(0))]


def test_handler_emits_delayed_velocity_messages() -> None:
    agent = controller(DEFAULT_PARAMS)
    state, outs = agent.step(None, mk_imm_mesg(TARGETPOS, Cart2D(Q(1), Q(1))))
    assert state is None
    assert [m.topic for m in outs] == [VELOCITY] * 4
    assert [m.delay for m in outs] == [Q(0), Q(1571, 1000), Q(1), Q(7071, 500)]
    assert agent.proc_time == DEFAULT_PARAMS.proc_time
    assert agent.timing_acc == DEFAULT_PARAMS.send_time_acc
    # messages on other topics are ignored (delayedLift2Mesg)
    assert agent.step(None, mk_imm_mesg(VELOCITY, Polar2D(Q(0), Q(0))))[1] == []


def test_handler_rejects_float_targets() -> None:
    agent = controller(DEFAULT_PARAMS)
    with pytest.raises(InputError, match="TARGETPOS.x"):
        agent.step(None, mk_imm_mesg(TARGETPOS, Cart2D(1.0, 1)))


def test_doubling_delay_variant() -> None:
    agent = doubling_controller(SHIM)
    state = agent.initial_state
    delays = []
    for _ in range(3):
        state, outs = agent.step(state, mk_imm_mesg(TARGETPOS, Cart2D(Q(1), Q(1))))
        delays.append(outs[2].delay)
        assert [m.delay for m in outs][::2] == [Q(0), delays[-1]]
    assert delays == [Q(1), Q(2), Q(4)] and state == 8


def test_program_on_balls_encloses_every_target() -> None:
    field = BallField(96)
    with ctx.workprec(96):
        box = Cart2D(arb("1 +/- 0.01"),
                     arb("1 +/- 0.01"))
    out = robot_pure_program(box, SHIM, field)
    # every rational target in the box gives delays inside the output balls
    for tx, ty in [(Q(99, 100), Q(1)), (Q(1), Q(101, 100)), (Q(101, 100), Q(99, 100))]:
        exact = robot_pure_program(Cart2D(tx, ty), SHIM)
        for (db, cb), (de, ce) in zip(out, exact, strict=True):
            if isinstance(db, arb):
                assert db.contains(arb(fmpq(de.numerator, de.denominator)))
            else:
                assert db == de
            assert cb.theta == ce.theta and cb.rad == ce.rad
    assert out[1][0].rad() > 0        # a genuine set of delays, not a point


def test_program_on_balls_splits_at_the_sign_branch() -> None:
    field = BallField(64)
    with pytest.raises(BranchUndecided):
        robot_pure_program(Cart2D(arb("1 +/- 0.1"), arb("0 +/- 0.1")), SHIM, field)


@pytest.mark.parametrize("params", [
    SHIM,
    ICreateParams(rotspeed=Q(1, 3), linspeed=Q(2, 7), del_res=1000, del_eps=Q(1, 10000)),
    ICreateParams(rotspeed=Q(3, 4), linspeed=Q(1, 8), del_res=997, del_eps=Q(1, 2**20)),
])
def test_program_is_the_literal_definition_for_every_params(params: ICreateParams) -> None:
    """The constants cached per parameter set give ``tapprox(|polarTheta t|/rotspeed)`` and
    ``tapprox(|t|/linspeed)`` (spec §2.4), also for an equal but distinct parameter object."""
    twin = params.replace()
    assert twin == params and twin is not params
    for tx, ty in [(Q(1), Q(1)), (Q(-3, 7), Q(2, 9)), (Q(5), Q(-1, 3)), (Q(0), Q(-2)),
                   (Q(-2), Q(0))]:
        t = Cart2D(tx, ty)
        d1 = tapprox(rabs(atan2(Real(ty), Real(tx))) / params.rotspeed, params.del_res,
                     params.del_eps)
        d3 = tapprox(sqrt(Real(tx * tx + ty * ty)) / params.linspeed, params.del_res,
                     params.del_eps)
        w = -params.rotspeed if ty < 0 else params.rotspeed
        expected = [(Q(0), Polar2D(Q(0), w)), (d1, Polar2D(Q(0), Q(0))),
                    (params.delay, Polar2D(params.linspeed, Q(0))), (d3, Polar2D(Q(0), Q(0)))]
        assert robot_pure_program(t, params) == expected
        assert robot_pure_program(t, twin) == expected
