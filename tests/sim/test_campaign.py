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


@pytest.mark.parametrize("strategy", ["nominal", "random", "adversarial"])
def test_overlapping_receive_windows_are_valid_and_received_in_order(strategy: str) -> None:
    # issue 15: commands sent close together (target 1,0) have overlapping receive windows;
    # this was "times[1] = (0.0, 0.021) is not an ordered interval", exit 2
    cmds = [(0.0, 1.0), (0.0, 0.0), (1.0, 0.0)]
    times = [(0.0, 0.02), (0.001, 0.021), (0.5, 0.52)]
    eps = [(0.01, 0.01)] * 3
    res = unicycle_campaign(cmds, times, 0.1, eps, 500, 3.0, strategy=strategy, seed=3)
    assert res.n == 500 and np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.theta))
    # the turn lasts at most until the stop's latest receipt plus the reaction time (at up to
    # 1 + 0.01 rad/s), then every command's ω error of 0.01 rad/s for the rest of the 3 s
    assert np.all(np.abs(res.theta) <= (0.021 + 0.1) * 1.01 + 0.01 * 3 + 1e-9)


def test_the_cli_campaign_and_report_take_overlapping_windows(tmp_path) -> None:
    from roscert.cli import main

    for target in ("1,0", "1,0.01", "2,0.0001", "0.001,0"):
        assert main(["simulate", "icreate", "--target", target, "--engine", "vectorised",
                     "--runs", "50", "--plant", "adversarial"]) == 0, target
    assert main(["certify", "icreate", "--target", "1,0", "--report",
                 str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "index.html").is_file()
