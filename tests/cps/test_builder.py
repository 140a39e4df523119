from fractions import Fraction as F

import pytest

from roscert.agents import PureHandler, SoftwareAgent
from roscert.cps import (
    CPSBuilder,
    DelayBounds,
    Execution,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
)
from roscert.errors import SpecError
from roscert.loe import Event, EventKind, EventRef, Topic, Trace, mk_imm_mesg

A = Topic("a", int)
B = Topic("b", int)
C = Topic("c", int)


def _sw(inp: Topic, out: Topic) -> SoftwareAgent[None]:
    return SoftwareAgent(PureHandler(inp, out, lambda n: [(F(0), n + 1)]), None, (inp,), (out,),
                         F(1, 10), F(1, 100))


def _builder() -> CPSBuilder:
    b = CPSBuilder().add_topic(A, B)
    b.add_agent("ext", ExternalAgent((ExternalSend.at(1, mk_imm_mesg(A, 1)),)))
    b.add_agent("sw", _sw(A, B))
    b.add_agent("sink", _sw(B, C))
    return b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000)))


def test_wiring_errors_name_agent_and_topic() -> None:
    with pytest.raises(SpecError, match="'sink' publishes undeclared topic 'c'"):
        _builder().build()
    b = _builder().add_topic(C)
    with pytest.raises(SpecError, match="topic 'c' has no reader"):
        b.build()
    b = CPSBuilder().add_topic(A, B)
    b.add_agent("sw", _sw(A, B)).add_agent("sink", _sw(B, A))
    b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000)))
    b.build()  # a closed loop is fine
    with pytest.raises(SpecError, match="already has an agent"):
        b.add_agent("sw", _sw(A, B))
    with pytest.raises(SpecError, match="no network"):
        CPSBuilder().add_topic(A).add_agent("sw", _sw(A, A)).build()
    with pytest.raises(SpecError, match="declared twice"):
        CPSBuilder().add_topic(A, Topic("a", str))
    with pytest.raises(SpecError, match="not after minGap"):
        b2 = CPSBuilder().add_topic(A, B)
        b2.add_agent("ext", ExternalAgent((ExternalSend.at(0, mk_imm_mesg(A, 1)),)))
        b2.add_agent("sw", _sw(A, B)).add_agent("sink", _sw(B, A))
        b2.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000))).build()


def test_network_model_bounds() -> None:
    with pytest.raises(SpecError, match="zero delay"):
        NetworkModel(DelayBounds(F(0), F(1)), F(1, 100))
    d = DelayBounds.below(1)
    assert d.contains(F(1, 2)) and not d.contains(F(1)) and not d.contains(F(0))
    n = NetworkModel(DelayBounds.around(F(1, 2), F(1, 10)), F(1, 100),
                     links={("x", "y"): DelayBounds(F(1), F(2))})
    assert n.acc_del_delay("a", "b", F(3, 5)) and not n.acc_del_delay("a", "b", F(7, 10))
    assert n.acc_del_delay("x", "y", F(2))
    with pytest.raises(SpecError, match="min_gap"):
        NetworkModel(DelayBounds(F(1), F(2)), F(0))


def test_network_model_needs_finite_positive_nonempty_delays() -> None:
    import roscert.loe

    assert DelayBounds is roscert.loe.DelayBounds   # one class: loe's accDelDelay
    with pytest.raises(SpecError, match="no upper bound") as ei:
        NetworkModel(DelayBounds(F(1), None), F(1, 100))
    assert ei.value.field == "delay.hi"
    with pytest.raises(SpecError, match="empty delay range"):
        NetworkModel(DelayBounds(F(1), F(1), hi_open=True), F(1, 100))
    with pytest.raises(SpecError, match="zero delay") as ei:
        NetworkModel(DelayBounds.below(1), F(1, 100),
                     links={("x", "y"): DelayBounds(F(-1), F(1), lo_open=True)})
    assert ei.value.field == "links[('x', 'y')].lo"
    NetworkModel(DelayBounds(F(1), F(1)), F(1, 100))    # a single closed delay is acceptable
    assert str(DelayBounds.below(1)) == "(0, 1)" and str(DelayBounds(F(1, 2), None)) == "[1/2, ∞)"


def test_check_groups_violations_by_checker() -> None:
    b = CPSBuilder().add_topic(A, B)
    b.add_agent("ext", ExternalAgent((ExternalSend.at(1, mk_imm_mesg(A, 1)),)))
    b.add_agent("sw", _sw(A, B)).add_agent("sink", _sw(B, A))
    cps = b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000))).build()
    ext = Event("ext", 0, F(1), EventKind.SEND, mk_imm_mesg(A, 1), start_index=0)
    # received too late (delay 1/2 > 1/10) and answered with the wrong payload
    rcv = Event("sw", 0, F(3, 2), EventKind.RECEIVE, mk_imm_mesg(A, 1), cause=ext.ref)
    snd = Event("sw", 1, F(16, 10), EventKind.SEND, mk_imm_mesg(B, 5), start_index=0,
                cause=EventRef("sw", 0))
    rep = cps.check(Execution(None, Trace([ext, rcv, snd])))
    assert not rep.ok
    assert rep.violations["network"] and rep.violations["agent:sw"]
    assert not rep.violations["agent:ext"]
    assert "violation" in str(rep)


def test_emission_models_are_validated() -> None:
    from roscert.cps import DeviceAgent, SendWindow, ZoneAlert
    from roscert.physics import PiecewisePolynomial

    class Spec:
        def check(self, physics, local_events):
            return []

        def envelope(self, local_events):
            return {}

    def builder(dev: DeviceAgent) -> CPSBuilder:
        b = CPSBuilder().add_topic(A)
        b.add_agent("dev", dev).add_agent("sw", SoftwareAgent(
            PureHandler(A, A, lambda n: []), None, (A,), (), F(1, 10), F(1, 100)))
        return b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000)))

    alert = ZoneAlert(F(1), F(1), mk_imm_mesg(A, 1))
    builder(DeviceAgent(Spec(), publishes=(A,), emission=alert)).build()
    with pytest.raises(SpecError, match="emission is a"):
        builder(DeviceAgent(Spec(), publishes=(A,), emission="soon")).build()  # type: ignore
    with pytest.raises(SpecError, match="publishes nothing"):
        b2 = CPSBuilder().add_topic(A)
        b2.add_agent("quiet", DeviceAgent(Spec(), subscribes=(A,), emission=alert))
        b2.add_agent("ext", ExternalAgent((ExternalSend.at(1, mk_imm_mesg(A, 1)),)))
        b2.network(NetworkModel(DelayBounds(F(1, 100), F(1, 10)), min_gap=F(1, 1000))).build()
    with pytest.raises(SpecError, match="empty send window"):
        SendWindow(F(2), F(2), mk_imm_mesg(A, 1))
    w = SendWindow(F(1), F(2), lambda t: mk_imm_mesg(A, int(t * 10)), lo_open=False)
    assert w.contains(F(1)) and not w.contains(F(2)) and w.message_at(F(3, 2)).payload == 15
    assert alert.next_send(PiecewisePolynomial.constant(0), [], F(0)).lo == 0
