"""Every hypothesis of spec §2.5 and every parameter range is checked, naming the field."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest

from roscert.errors import AssumptionError, InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    AffineMotorPrec,
    ICreateParams,
    TableMotorPrec,
    certify_target,
)


def test_defaults_satisfy_every_assumption() -> None:
    p = ICreateParams()
    p.check_target(Cart2D(Q(1), Q(1)))
    assert p.eps(Polar2D(Q(0), Q(0))) == (0, 0)


def _with_constant_term(cmd: Polar2D[Q]) -> Polar2D[Q]:
    return Polar2D(Q(1, 1000) + abs(cmd.rad) / 50, abs(cmd.theta) / 50)


def test_motor_prec0() -> None:
    with pytest.raises(AssumptionError, match="motorPrec0") as e:
        ICreateParams(motor_prec=_with_constant_term)
    assert e.value.field == "motor_prec"


def test_delay_large_enough() -> None:
    with pytest.raises(AssumptionError, match="delayLargeEnough") as e:
        ICreateParams(delay=Q(1, 10))
    assert e.value.field == "delay"
    # exactly equal is not enough (strict <)
    p = DEFAULT_PARAMS
    edge = p.reac_time + 2 * (p.send_time_acc + p.deliv_delay_var)
    with pytest.raises(AssumptionError, match="delayLargeEnough"):
        p.replace(delay=edge)
    p.replace(delay=edge + Q(1, 10**9))


def test_nztp() -> None:
    with pytest.raises(AssumptionError, match="nztp") as e:
        DEFAULT_PARAMS.check_target(Cart2D(Q(0), Q(0)))
    assert e.value.field == "target"
    with pytest.raises(AssumptionError, match="nztp"):
        certify_target((0, 0))


def test_theta_err_le_90() -> None:
    # a 50 m drive: θErrTrans = ε_ω(linspeed, 0)·(500 s + timeErr) ≫ π/2
    with pytest.raises(AssumptionError, match="ThetaErrLe90") as e:
        DEFAULT_PARAMS.check_target(Cart2D(Q(50), Q(0)))
    assert e.value.field == "target"


def test_speed_trans_err_trans() -> None:
    with pytest.raises(AssumptionError, match="speedTransErrTrans") as e:
        ICreateParams(motor_prec=AffineMotorPrec(Q(11, 10), Q(0), Q(0), Q(0)))
    assert e.value.field == "motor_prec"


@pytest.mark.parametrize("name", ["rotspeed", "linspeed", "del_eps", "delay", "send_time_acc",
                                  "expected_deliv_delay", "deliv_delay_var", "min_gap"])
def test_positivity(name: str) -> None:
    with pytest.raises((InputError, AssumptionError)) as e:
        DEFAULT_PARAMS.replace(**{name: Q(0)})
    assert e.value.field in (name, "delay")


@pytest.mark.parametrize("name", ["reac_time", "proc_time"])
def test_non_negative_times(name: str) -> None:
    with pytest.raises(InputError) as e:
        DEFAULT_PARAMS.replace(**{name: Q(-1, 100)})
    assert e.value.field == name
    DEFAULT_PARAMS.replace(**{name: Q(0)})


def test_exact_rationals_only() -> None:
    with pytest.raises(InputError, match="exact rational") as e:
        ICreateParams(rotspeed=0.5)  # type: ignore[arg-type]
    assert e.value.field == "rotspeed"
    with pytest.raises(InputError, match="del_res"):
        ICreateParams(del_res=Q(1000))  # type: ignore[arg-type]
    with pytest.raises(InputError, match="unknown parameter"):
        DEFAULT_PARAMS.replace(speed=Q(1))


def test_wheel_model() -> None:
    m = AffineMotorPrec.from_wheels(Q(13, 50), Q(1, 50))
    turn = m(Polar2D(Q(0), Q(1, 2)))      # wheels at ±6.5 cm/s, each within 2 %
    assert turn == Polar2D(Q(1, 50) * Q(65, 1000), Q(1, 100))
    drive = m(Polar2D(Q(1, 10), Q(0)))
    assert drive == Polar2D(Q(1, 500), 2 * Q(1, 50) * Q(1, 10) / Q(13, 50))
    with pytest.raises(InputError, match="motor_prec.lin_per_lin"):
        AffineMotorPrec(Q(-1), Q(0), Q(0), Q(0))


def test_table_motor_prec() -> None:
    table = {(Q(0), Q(0)): (Q(0), Q(0)), (Q(0), Q(1, 2)): (Q(1, 1000), Q(1, 100)),
             (Q(0), Q(-1, 2)): (Q(1, 1000), Q(1, 100)), (Q(1, 10), Q(0)): (Q(1, 500), Q(1, 200))}
    p = ICreateParams(motor_prec=TableMotorPrec(table))
    cert = certify_target((1, 1), p)
    assert cert.label == "proved"
    with pytest.raises(AssumptionError, match="not known") as e:
        p.eps(Polar2D(Q(1, 5), Q(0)))
    assert e.value.field == "motor_prec"
