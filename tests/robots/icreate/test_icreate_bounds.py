"""The paper's closed forms (spec §2.5) against an independent mpmath evaluation."""

from __future__ import annotations

from fractions import Fraction as Q

import mpmath
import pytest

from roscert.agents import QInterval
from roscert.geometry import Cart2D, Polar2D
from roscert.robots.icreate import DEFAULT_PARAMS, ICreateParams, paper_bounds

mp = mpmath.mp


def _m(q: Q) -> mpmath.mpf:
    return mpmath.mpf(q.numerator) / q.denominator


def _inside(iv: QInterval, v: mpmath.mpf, width: float = 1e-25) -> bool:
    return _m(iv.lo) <= v <= _m(iv.hi) and float(iv.hi - iv.lo) <= width


def _independent(tx: Q, ty: Q, p: ICreateParams) -> dict[str, mpmath.mpf]:
    mp.dps = 50
    x, y = _m(tx), _m(ty)
    theta = mpmath.atan2(y, x) if (tx, ty) != (0, 0) else mp.pi / 2
    dist = mpmath.sqrt(x * x + y * y)
    rs, ls, R = _m(p.rotspeed), _m(p.linspeed), _m(p.reac_time)
    t_cmd = p.motor_prec(Polar2D(Q(0), p.rotspeed if ty >= 0 else -p.rotspeed))
    d_cmd = p.motor_prec(Polar2D(p.linspeed, Q(0)))
    ev_t, ew_t, ev_d, ew_d = _m(t_cmd.rad), _m(t_cmd.theta), _m(d_cmd.rad), _m(d_cmd.theta)
    r2q = (_m(p.del_eps) + mpmath.mpf(1) / 2) / p.del_res
    te = r2q + 2 * (_m(p.send_time_acc) + _m(p.deliv_delay_var))
    rot, trans = abs(theta) / rs, dist / ls
    g01, g23u, g23l = rot + te, trans + te, trans - te
    turn = rs * (te + 2 * R) + ew_t * (te + R) + ew_t / rs * abs(theta)
    tr = ew_d * g23u
    big = turn + tr
    drift = ev_t * (R + g01)
    return {
        "time_err": te, "rot_duration": rot, "trans_duration": trans, "ev01_time_gap_ub": g01,
        "ev23_time_gap_ub": g23u, "ev23_time_gap_lb": g23l, "theta_err_turn": turn,
        "theta_err_trans": tr, "big_theta": big,
        "err_y": drift + mpmath.sin(big) * (dist + g23u * ev_d + ls * te),
        "x_diff_ub": drift + g23u * ev_d + ls * te,
        "x_diff_lb": drift + dist * (1 - mpmath.cos(big))
        + mpmath.cos(big) * (g23l * ev_d + ls * R + te * ls - ev_d * R),
        "theta_err_turn_corrected": (rs + ew_t) * (te + R) + ew_t / rs * abs(theta),
        "ideal_theta": theta, "target_norm": dist,
    }


@pytest.mark.parametrize("target", [(1, 1), (-1, 1), (-1, -1), (3, 4), (Q(1, 10), -2), (-2, 0)])
def test_every_bound_matches_mpmath(target: tuple[Q, Q]) -> None:
    tx, ty = Q(target[0]), Q(target[1])
    pb = paper_bounds(Cart2D(tx, ty), DEFAULT_PARAMS)
    ref = _independent(tx, ty, DEFAULT_PARAMS)
    assert _m(pb.time_err) == ref["time_err"] or abs(_m(pb.time_err) - ref["time_err"]) < 1e-45
    for name, v in ref.items():
        if name == "time_err":
            continue
        assert _inside(getattr(pb, name), v), name
    d = ref["target_norm"]
    assert _inside(pb.box.xp, d - ref["x_diff_lb"], 1e9) and _m(pb.box.xp.lo) <= d - ref["x_diff_lb"]
    assert _m(pb.box.xp.hi) >= d + ref["x_diff_ub"] >= _m(pb.box.xp.hi) - mpmath.mpf(10) ** -25
    assert _m(pb.box.yp.hi) >= ref["err_y"] >= _m(pb.box.yp.hi) - mpmath.mpf(10) ** -25
    assert pb.theta_err_le_90 == (ref["big_theta"] <= mp.pi / 2)


def test_r2qprec_is_the_papers_formula() -> None:
    pb = paper_bounds(Cart2D(Q(1), Q(1)), DEFAULT_PARAMS)
    p = DEFAULT_PARAMS
    assert pb.r2q_prec == (1 + 2 * p.del_eps) / (2 * p.del_res) == Q(5001, 10**7)
    assert pb.e2e_del_var == 2 * (p.send_time_acc + p.deliv_delay_var)


def test_double_counting_in_theta_err_turn() -> None:
    # spec/findings.md item 3: θErrTurn counts rotspeed·reacTime twice
    pb = paper_bounds(Cart2D(Q(1), Q(1)), DEFAULT_PARAMS)
    diff = pb.theta_err_turn.lo - pb.theta_err_turn_corrected.hi
    assert abs(diff - DEFAULT_PARAMS.rotspeed * DEFAULT_PARAMS.reac_time) < Q(1, 10**20)
