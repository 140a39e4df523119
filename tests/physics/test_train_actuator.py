from fractions import Fraction as F

from roscert.geometry import Polar2D
from roscert.loe import Event, EventKind, Topic, mk_imm_mesg
from roscert.physics import PiecewisePolynomial as PP
from roscert.physics import Train, VelocityActuator, check_train_physics, polar_components

VEL = Topic("velocity", Polar2D)


def test_train_physics() -> None:
    v = PP.piecewise_linear([(1, 0), (2, 1), (10, 1), (11, -1)])
    tr = Train.from_velocity(v, F(3))
    assert tr.pos_x(2) == 3 + F(1, 2) and check_train_physics(tr) == []
    assert tr.right_end(F(2))(0) == 5
    bad = Train(v.integral(), v, F(3))
    assert [x.axiom for x in check_train_physics(bad)] == ["Train.initial"]
    bad2 = Train(v.integral(F(3)).scale(2), v, F(6))
    assert "Train.posX'=velX" in {x.axiom for x in check_train_physics(bad2)}


def _actuator() -> VelocityActuator:
    return VelocityActuator(VEL, ("linear", "angular"), polar_components, F(1, 2),
                            lambda c: (abs(c.rad) / 10, abs(c.theta) / 10), Polar2D(F(0), F(0)))


def _recv(i: int, t: F, cmd: Polar2D) -> Event:
    return Event("robot", i, t, EventKind.RECEIVE, mk_imm_mesg(VEL, cmd))


def test_actuator_check_exact() -> None:
    act = _actuator()
    evs = [_recv(0, F(1), Polar2D(F(1), F(0))), _recv(1, F(5), Polar2D(F(0), F(0)))]
    lin = PP.piecewise_linear([(1, 0), (F(3, 2), 1), (5, 1), (F(11, 2), 0)])
    ang = PP.constant(0)
    assert act.check({"linear": lin, "angular": ang}, evs) == []
    slow = PP.piecewise_linear([(1, 0), (2, 1), (5, 1), (F(11, 2), 0)])
    vs = act.check({"linear": slow, "angular": ang}, evs)
    assert [v.axiom for v in vs] == ["HwAgent.changesTo"] and "linear" in vs[0].reason
    early = PP.piecewise_linear([(F(1, 2), 0), (1, F(1, 2)), (F(3, 2), 1), (5, 1), (F(11, 2), 0)])
    assert act.check({"linear": early, "angular": ang}, evs)   # moved before any command
    send = Event("robot", 2, F(7), EventKind.SEND, mk_imm_mesg(VEL, Polar2D(F(0), F(0))),
                 start_index=0)
    assert any(v.axiom == "HwAgent.onlyRecvEvts"
               for v in act.check({"linear": lin, "angular": ang}, evs + [send]))


def test_actuator_envelope_bounds() -> None:
    act = _actuator()
    evs = [_recv(0, F(1), Polar2D(F(1), F(1, 2))), _recv(1, F(5), Polar2D(F(0), F(0)))]
    env = act.envelope(evs)
    lin = env["linear"]
    assert len(lin.phases) == 3
    assert lin.bounds_at(F(6)).lo == 0 and lin.bounds_at(F(6)).hi == 0
    b = lin.bounds_at(F(3))
    assert (b.lo, b.hi) == (F(9, 10), F(11, 10))
    assert lin.phases[2].before.hi == F(11, 10)
