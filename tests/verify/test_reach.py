"""The unicycle reachability kernel against closed-form motions."""

from __future__ import annotations

from fractions import Fraction as Q

import mpmath
import pytest

from roscert.agents import QInterval
from roscert.errors import SpecError
from roscert.verify import UnicycleSchedule, VelocityCommand, prove_reach, receive_intervals


def _cmd(t: Q, v: Q, w: Q, ev: Q = Q(0), ew: Q = Q(0), width: Q = Q(0)) -> VelocityCommand:
    return VelocityCommand(QInterval(t, t + width), v, w, ev, ew)


def test_straight_line_exact() -> None:
    s = UnicycleSchedule((_cmd(Q(1), Q(1), Q(0)), _cmd(Q(3), Q(0), Q(0))), Q(0))
    box = prove_reach(s).claim.boxes["rest"]
    assert box.x.lo <= 2 <= box.x.hi and box.x.width < Q(1, 10**9)
    assert box.y.lo <= 0 <= box.y.hi and box.y.width < Q(1, 10**9)
    assert box.theta == QInterval(0, 0)


def test_circle_arc_contains_closed_form() -> None:
    # v = 1 m/s, ω = 1/2 rad/s for 3 s: x = sin(θ)/ω, y = (1 − cos θ)/ω with θ = 3/2.
    s = UnicycleSchedule((_cmd(Q(0), Q(1), Q(1, 2)), _cmd(Q(3), Q(0), Q(0))), Q(0),
                         reference=(Q(1), Q(0)))
    box = prove_reach(s, tolerance=Q(1, 10**6)).claim.boxes["rest"]
    mpmath.mp.dps = 30
    x = mpmath.sin(mpmath.mpf(3) / 2) * 2
    y = (1 - mpmath.cos(mpmath.mpf(3) / 2)) * 2
    assert mpmath.mpf(box.x.lo.numerator) / box.x.lo.denominator <= x
    assert x <= mpmath.mpf(box.x.hi.numerator) / box.x.hi.denominator
    assert mpmath.mpf(box.y.lo.numerator) / box.y.lo.denominator <= y
    assert y <= mpmath.mpf(box.y.hi.numerator) / box.y.hi.denominator
    # exact velocities: the box is as thin as the refinement slack
    assert box.x.width < Q(1, 10**4) and box.y.width < Q(1, 10**4)
    assert box.theta == QInterval(Q(3, 2), Q(3, 2))
    assert box.xp == box.x and box.yp == box.y      # reference along the x axis


def test_reaction_time_and_eps_widen_monotonically() -> None:
    base = UnicycleSchedule((_cmd(Q(0), Q(1, 10), Q(0)), _cmd(Q(10), Q(0), Q(0))), Q(0))
    wide = UnicycleSchedule((_cmd(Q(0), Q(1, 10), Q(0), Q(1, 100), Q(1, 100), Q(1, 10)),
                             _cmd(Q(10), Q(0), Q(0), width=Q(1, 10))), Q(1, 5))
    b0 = prove_reach(base).claim.boxes["rest"]
    b1 = prove_reach(wide).claim.boxes["rest"]
    for c in ("x", "y", "theta"):
        i0, i1 = getattr(b0, c), getattr(b1, c)
        assert i1.lo <= i0.lo and i0.hi <= i1.hi
    # forward distance: at least (0.1 − 0.01)·(10 − 0.1 − 0.2), at most 0.11·(10 + 0.1 + 0.2)
    assert b1.x.hi <= Q(11, 100) * (10 + Q(1, 10) + Q(1, 5)) + Q(1, 10**9)
    assert b1.x.lo >= Q(9, 100) * (10 - Q(1, 10) - Q(1, 5)) * Q(99, 100)


def test_rest_needs_an_exact_stop() -> None:
    s = UnicycleSchedule((_cmd(Q(0), Q(1), Q(0)),), Q(0))
    with pytest.raises(SpecError, match="rest"):
        prove_reach(s)
    assert "c0" in prove_reach(s, events={"c0": 0}, rest=False).claim.boxes


def test_receive_intervals_follow_swsemantics() -> None:
    ivs = receive_intervals([Q(0), Q(2)], Q(1, 10), Q(1, 20), Q(1, 100), Q(3, 100))
    assert ivs[0] == QInterval(Q(1, 20) + Q(1, 100), Q(3, 20) + Q(3, 100))
    assert ivs[1] == QInterval(Q(41, 20) + Q(1, 100), Q(43, 20) + Q(3, 100))
    # a send is never before the receive that caused it, a delivery never instantaneous
    assert receive_intervals([Q(0)], Q(0), Q(1), Q(-1), Q(1))[0].lo == 0


def test_command_arriving_during_the_previous_reaction() -> None:
    # v: command 1 m/s at t=0, then 2 m/s at t=1/2 (before the first is surely obeyed, R = 1),
    # then stop at 3. The signal may stay at 0 until 3/2 (between f(1/2) = 0 and 2), so the
    # least distance is 2·(3 − 3/2) = 3 — an exact admissible run realises it.
    from roscert.physics import ICreate, PiecewisePolynomial

    s = UnicycleSchedule((_cmd(Q(0), Q(1), Q(0)), _cmd(Q(1, 2), Q(2), Q(0)),
                          _cmd(Q(3), Q(0), Q(0))), Q(1))
    box = prove_reach(s).claim.boxes["rest"]
    d = Q(1, 10**6)
    v = PiecewisePolynomial.piecewise_linear([(Q(0), Q(0)), (Q(3, 2) - d, Q(0)), (Q(3, 2), Q(2)),
                                              (Q(3), Q(2)), (Q(3) + d, Q(0))])
    run = ICreate.from_velocities(v, PiecewisePolynomial.constant(0))
    x, _, _ = run.pose(Q(5))
    assert box.x.lo <= 3 and 3 - box.x.lo < Q(1, 10**9)
    assert x.lower() >= float(box.x.lo) - 1e-9 and x.upper() <= float(box.x.hi)
    assert box.x.hi == Q(15, 2)   # ≤ 1 m/s until 1/2, then ≤ 2 m/s until 3 + R
