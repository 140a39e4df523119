"""Bad user CPSs get a clear error naming the agent/topic/field before any verification starts;
specs that admit no execution are reported ``vacuous`` with the conflicting specs named. Each
case is also driven through ``roscert certify FILE.py:NAME``."""

from __future__ import annotations

import runpy
import textwrap
from pathlib import Path

import pytest

from roscert.cli import main

HEADER = textwrap.dedent('''
    from fractions import Fraction as Q
    from roscert.agents import PureHandler, SoftwareAgent
    from roscert.certify import CertifiableSystem, Robot, StaysBelow
    from roscert.cps import (CPSBuilder, DelayBounds, DeviceAgent, ExternalAgent, ExternalSend,
                             NetworkModel)
    from roscert.loe import Topic, mk_imm_mesg
    from roscert.physics import PiecewisePolynomial, VelocityActuator

    class Cart:
        def __init__(self, v): self.v = v
        @property
        def x(self): return self.v.integral(0)

    class CartModel:
        def __init__(self, v0=Q(0)): self.v0 = v0
        def initial_signals(self): return {"v": self.v0}
        def assemble(self, s): return Cart(s["v"])

    SPEED, GO = Topic("SPEED", Q), Topic("GO", Q)
    PREC = lambda c: (abs(c) / 20,)
    INIT = None
    V0 = Q(0)
    PROC, ACC = Q(1, 1000), Q(1, 100)
    EXTRA = ()
    PROPERTY = None
    POSITION = lambda ph: ph.x
''')

BODY = textwrap.dedent('''
    motor = VelocityActuator(SPEED, ("v",), lambda c: (c,), Q(1, 5), PREC, Q(0),
                             INIT)
    controller = SoftwareAgent(PureHandler(GO, SPEED, lambda d: [(Q(0), Q(1, 5)),
                               (d * 5, Q(0))]), None, (GO,), (SPEED, *EXTRA), PROC, ACC)
    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(GO, Q(1))),))
    cps = (CPSBuilder().add_topic(GO, SPEED).add_agent("USER", user)
           .add_agent("CONTROLLER", controller)
           .add_agent("MOTOR", DeviceAgent(motor, subscribes=(SPEED,),
                                           view=lambda c: {"v": c.v}, drives={"v": "v"}))
           .network(NetworkModel(DelayBounds(Q(1, 1000), Q(1, 100)), min_gap=Q(1, 10**6)))
           .physics(CartModel(V0)).build())
    SYSTEM = CertifiableSystem("cart", cps, (Robot("MOTOR", POSITION, radius=Q(1, 5)),),
                               PROPERTY or StaysBelow("MOTOR", Q(2)))
''')


def _write(tmp_path: Path, **overrides: str) -> Path:
    lines = "".join(f"{k} = {v}\n" for k, v in overrides.items())
    f = tmp_path / "user_cps.py"
    f.write_text(HEADER + lines + BODY)
    return f


def _certify(f: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(["certify", f"{f}:SYSTEM"])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_the_good_cps_is_proved(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _certify(_write(tmp_path), capsys)
    assert rc == 0 and "cart: PROVED" in out


def test_agent_publishing_an_undeclared_topic(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _certify(_write(tmp_path, EXTRA='(Topic("ODOM", Q),)'), capsys)
    assert rc == 2 and out == ""
    assert "'CONTROLLER' publishes undeclared topic 'ODOM'" in err and "CONTROLLER.topics" in err


def test_device_spec_with_an_empty_envelope(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    # the accuracy of the cruise command is negative: no speed is within it
    rc, out, err = _certify(_write(tmp_path, PREC="lambda c: (-c / 20,)"), capsys)
    assert rc == 2 and out == ""
    assert "device 'MOTOR'" in err and "MOTOR.spec" in err and "motor_prec" in err


def test_specs_admitting_no_execution_are_vacuous_with_the_specs_named(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the motor spec says the speed starts at 0, the physical model starts it at 1/10 m/s
    rc, out, _ = _certify(_write(tmp_path, V0="Q(1, 10)"), capsys)
    assert rc == 1 and "cart: VACUOUS" in out
    assert "MOTOR: VelocityActuator initial v = [0, 0]" in out and "physics: initial v = 1/10" in out


def test_timing_specs_admitting_no_execution_are_vacuous(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # procTime + timingAcc < minGap: the controller's first send would come too soon
    rc, out, _ = _certify(_write(tmp_path, PROC="Q(0)", ACC="Q(1, 10**7)"), capsys)
    assert rc == 1 and "VACUOUS" in out
    assert "CONTROLLER: SwSemantics procTime 0" in out and "network: minGap 1/1000000" in out


def test_property_naming_an_unknown_robot(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = _certify(_write(tmp_path, PROPERTY='StaysBelow("WHEEL", Q(2))'), capsys)
    assert rc == 2 and "property StaysBelow names robot 'WHEEL'" in err


def test_property_that_cannot_be_evaluated(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = _certify(_write(tmp_path, POSITION="lambda ph: ph.position"), capsys)
    assert rc == 2 and "cannot be evaluated" in err and "robot MOTOR.position" in err


def test_loading_errors_name_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _write(tmp_path)
    assert main(["certify", f"{f}:NOPE"]) == 2
    assert "has no 'NOPE'" in capsys.readouterr().err
    assert main(["certify", f"{f}:cps"]) == 2   # a CPS is not a certifiable system
    assert "is a CPS, not a CertifiableSystem" in capsys.readouterr().err
    broken = tmp_path / "broken.py"
    broken.write_text("raise ValueError('oops')\n")
    assert main(["certify", f"{broken}:SYSTEM"]) == 2
    assert "broken.py failed to load: ValueError: oops" in capsys.readouterr().err


def test_validation_runs_before_any_verification(tmp_path: Path) -> None:
    import runpy

    from roscert.errors import SpecError

    ns = runpy.run_path(str(_write(tmp_path, PREC="lambda c: (-c / 20,)")))
    system = ns["SYSTEM"]
    with pytest.raises(SpecError) as info:
        system.validate()
    assert info.value.field == "MOTOR.spec"


def test_vacuous_rests_on_the_kernels_proof_of_each_conflict(tmp_path: Path) -> None:
    # issue 12: vacuous only with a kernel proof (every solver unsat) that the specs conflict
    from roscert.certify import certify_system
    from roscert.verify import Proved, SpecConflict

    ns = runpy.run_path(str(_write(tmp_path, V0="Q(1, 10)")))
    cert = certify_system(ns["SYSTEM"])
    assert cert.label == "vacuous" and cert.vacuity
    for v in cert.vacuity:
        assert isinstance(v, Proved) and isinstance(v.claim, SpecConflict)
        assert {a.solver for a in v.claim.answers} == {"z3", "cvc5"}
        assert all(a.proves for a in v.claim.answers)
    assert cert.to_json()["conflicts"] == list(cert.conflicts)
    assert "MOTOR: VelocityActuator initial v = [0, 0]" in cert.conflicts[0]
