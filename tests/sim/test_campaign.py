from fractions import Fraction as F

import numpy as np
import pytest

from conftest import motor_prec, robot_cps
from roscert.errors import InputError
from roscert.sim import simulate, unicycle_campaign


def _schedule(ex):
    evs = list(ex.trace.at("robot"))
    cmds = [(float(e.message.payload.rad), float(e.message.payload.theta)) for e in evs]
    times = [(float(e.time), float(e.time)) for e in evs]
    eps = [tuple(float(q) for q in motor_prec(e.message.payload)) for e in evs]
    return cmds, times, eps


def test_nominal_campaign_matches_exact_simulation() -> None:
    ex = simulate(robot_cps())
    cmds, times, eps = _schedule(ex)
    res = unicycle_campaign(cmds, times, 1 / 5, eps, 3, 12.0, strategy="nominal")
    x, y = ex.physics.position.at_float([12.0])
    bx, by, _ = ex.physics.pose(F(12))
    assert np.allclose(res.x, float(bx.mid()), atol=1e-7)
    assert np.allclose(res.y, float(by.mid()), atol=1e-7)
    assert np.allclose(res.theta, float(ex.physics.theta(F(12))), atol=1e-12)
    assert abs(x[0] - float(bx.mid())) < 1e-9


def test_adversarial_spread_brackets_random_and_moves_with_direction() -> None:
    ex = simulate(robot_cps())
    cmds, times, eps = _schedule(ex)
    times = [(a - 0.05, a + 0.05) for a, _ in times]
    adv = unicycle_campaign(cmds, times, 1 / 5, eps, 4000, 12.0, seed=1)
    rnd = unicycle_campaign(cmds, times, 1 / 5, eps, 4000, 12.0, strategy="random", seed=1)
    assert adv.x.min() <= rnd.x.min() and rnd.x.max() <= adv.x.max()
    up = unicycle_campaign(cmds, times, 1 / 5, eps, 10, 12.0, directions=(1, 1), seed=2)
    down = unicycle_campaign(cmds, times, 1 / 5, eps, 10, 12.0, directions=(-1, -1), seed=2)
    assert np.all(up.theta > down.theta)
    assert np.all(np.hypot(up.x, up.y) > np.hypot(down.x, down.y))


def test_campaign_validates_arguments() -> None:
    with pytest.raises(InputError, match="strategy"):
        unicycle_campaign([(1, 0)], [(1, 1)], 0.2, [(0, 0)], 1, 5.0, strategy="mean")
    with pytest.raises(InputError, match="times"):
        unicycle_campaign([(1, 0), (0, 0)], [(2, 3), (1, 4)], 0.2, [(0, 0)] * 2, 1, 5.0)
