"""``cps_message_flow`` / ``cps_schedules`` order a device's commands by the sender's send order
(``orderRespectingDelivery``: FIFO per sender/receiver pair; ``SwSemantics``: a software agent
sends in handler order), not by where their receive intervals start (soundness audit F8)."""

from __future__ import annotations

from fractions import Fraction

import pytest
from verify_cart import GO, NETWORK, SPEED, WIDE, CartModel, cart_cps, controller, motor

from roscert.agents import QInterval
from roscert.cps import CPS, CPSBuilder, ExternalAgent, ExternalSend
from roscert.errors import VerificationError
from roscert.loe import Topic, mk_imm_mesg
from roscert.sim import simulate
from roscert.verify import cps_message_flow, cps_schedules, prove_reach, prove_sweep

Q = Fraction
GO2 = Topic("GO2", Q)


def _program(d: Fraction) -> list[tuple[Fraction, Fraction]]:
    """``GO 1``: drive at 0.2 m/s, stop 5 s later; ``GO 1/2``: creep at 0.1 m/s, stop 10 s
    later (delays in seconds, speeds in m/s)."""
    if d == 1:
        return [(Q(0), Q(1, 5)), (Q(5), Q(0))]
    return [(Q(0), Q(1, 10)), (Q(10), Q(0))]


def _cps(second_go: QInterval) -> CPS:
    return cart_cps(_program, second_go)


def test_commands_follow_the_senders_send_order() -> None:
    """The creep's interval starts at 0.2 s, before the first stop's, but the controller sends
    it after that stop (handler order), so FIFO delivers drive, stop, creep, stop."""
    schedule = cps_schedules(_cps(WIDE), ["MOTOR"])["MOTOR"]
    assert [c.linear for c in schedule.commands] == [Q(1, 5), Q(0), Q(1, 10), Q(0)]
    t = [c.receive for c in schedule.commands]
    # monotone, as receive_intervals makes one invocation's receives
    assert all(a.lo <= b.lo and a.hi <= b.hi for a, b in zip(t, t[1:], strict=False))
    assert t[2].lo == t[1].lo  # the creep comes after the stop: its start is clamped up


def test_tube_contains_a_checked_late_execution() -> None:
    """With the second ``GO`` sent at the end of its window the run passes ``CPS.check`` and the
    cart drives 1 m, stops, then creeps another 1 m; the proved tube must contain it (with the
    commands in interval-start order the tube rested below 1.1 m)."""
    cps = _cps(WIDE)
    schedule = cps_schedules(cps, ["MOTOR"])["MOTOR"]
    tube = prove_sweep(prove_reach(schedule, samples=[Q(k) for k in range(1, 17)])).claim
    late = simulate(_cps(QInterval.point(Q(51, 10))), "nominal")
    assert cps.check(late).ok
    assert [e.message.payload for e in late.trace.at("MOTOR")] == [Q(1, 5), Q(0), Q(1, 10), Q(0)]
    for k, e in enumerate(late.trace.at("MOTOR")):
        assert schedule.commands[k].receive.lo <= e.time <= schedule.commands[k].receive.hi
    for t in (Q(3), Q(6), Q(10), Q(16), Q(20)):
        x = late.physics.x(t)
        assert any(p.covers(t) and p.x.lo <= x <= p.x.hi for p in tube.pieces), (t, x)
    assert late.physics.x(Q(20)) > Q(19, 10)


def test_two_senders_with_overlapping_windows_are_refused() -> None:
    """Two controllers command one motor; FIFO orders each link only, and the windows overlap,
    so either interleaving is possible: refused, naming the device and both messages."""
    def other(d: Fraction) -> list[tuple[Fraction, Fraction]]:
        return [(Q(0), Q(0))]

    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(GO, Q(1))),
                          ExternalSend(QInterval(Q(1, 5), Q(6)), mk_imm_mesg(GO2, Q(1)))))
    cps = (CPSBuilder().add_topic(GO, GO2, SPEED).add_agent("USER", user)
           .add_agent("C1", controller(_program)).add_agent("C2", controller(other, GO2))
           .add_agent("MOTOR", motor()).network(NETWORK).physics(CartModel()).build())
    with pytest.raises(VerificationError, match="MOTOR.*either order"):
        cps_schedules(cps, ["MOTOR"])


def test_receives_record_the_send_index() -> None:
    flow = cps_message_flow(_cps(WIDE))
    motor = flow.receives["MOTOR"]
    assert [d.send_index for d in motor] == [0, 1, 2, 3]
    assert all(d.sender == "CONTROLLER" for d in motor)
    assert [d.send_index for d in flow.receives["CONTROLLER"]] == [0, 1]
