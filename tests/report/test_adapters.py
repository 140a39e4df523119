from fractions import Fraction

import pytest

from roscert.cps import Execution
from roscert.errors import InputError
from roscert.loe import Trace
from roscert.physics import ICreate, PiecewisePolynomial, Train
from roscert.report import Interval
from roscert.report._adapters import (
    plot_box_from_pose_box,
    plot_boxes_from_reach,
    polyline_from_execution,
    rows_from_reach,
    series_from_signal,
    trajectory_from_path,
)

F = Fraction


def drive_straight() -> ICreate:
    """Ramp to 1/10 m/s over [1, 11/10], hold until 11, ramp down by 111/10: 1 m travelled."""
    v = PiecewisePolynomial.piecewise_linear(
        [(1, 0), (F(11, 10), F(1, 10)), (11, 0 + F(1, 10)), (F(111, 10), 0)])
    return ICreate.from_velocities(v, PiecewisePolynomial.constant(0))


def test_planar_path_is_sampled_to_rest() -> None:
    ic = drive_straight()
    line = trajectory_from_path(ic.position, samples=50)
    assert line.points[0] == (0.0, 0.0)
    x_end, y_end = line.points[-1]
    assert x_end == pytest.approx(1.0, abs=1e-9) and y_end == pytest.approx(0.0, abs=1e-12)
    xs = [p[0] for p in line.points]
    assert xs == sorted(xs)  # driving straight ahead never goes back


def test_execution_dispatches_on_the_physics() -> None:
    planar = polyline_from_execution(Execution(drive_straight(), Trace()), kind="adversarial")
    assert planar.kind == "adversarial" and planar.points[-1][0] == pytest.approx(1.0)
    tr = Train.from_velocity(PiecewisePolynomial.piecewise_linear([(0, 1), (10, 1), (12, -1)]))
    series = polyline_from_execution(Execution(tr, Trace()), until=20)
    assert series.points[0] == (0.0, 0.0)
    assert series.points[-1][0] == 20.0
    # posX(20) = 10 + 0 (ramp 10..12 integrates to 0) - 8
    assert series.points[-1][1] == pytest.approx(2.0)
    s2 = series_from_signal(tr.pos_x, samples=3)
    assert {t for t, _ in s2.points} >= {0.0, 10.0, 12.0}


def test_adapters_reject_what_they_cannot_draw() -> None:
    with pytest.raises(InputError, match="execution.physics"):
        polyline_from_execution(Execution(None, Trace()))
    with pytest.raises(InputError, match="samples"):
        trajectory_from_path(drive_straight().position, samples=1)


class _Box:
    """The shape of ``roscert.verify.PoseBox`` (instant, time, world and target coordinates)."""

    def __init__(self, instant: str, with_target: bool) -> None:
        self.instant = instant
        self.time = (F(11), F(113, 10))
        self.x, self.y, self.theta = (F(87, 100), F(113, 100)), (F(-6, 100), F(6, 100)), (0, 0)
        self.xp = self.x if with_target else None
        self.yp = self.y if with_target else None
        self.phi = self.theta if with_target else None


class _Claim:
    def __init__(self, reference: tuple[int, int] | None) -> None:
        self.boxes = {"rest": _Box("rest", reference is not None)}
        self.schedule = type("S", (), {"reference": reference})()


class _Proved:
    def __init__(self, label: str, reference: tuple[int, int] | None = (0, 2)) -> None:
        self.claim, self.label = _Claim(reference), label


def test_rows_and_boxes_from_a_reach_result_keep_its_own_label() -> None:
    rows = rows_from_reach(_Proved("vacuous"))
    assert [(r.frame, r.label) for r in rows] == [("world", "vacuous"), ("target", "vacuous")]
    assert [k for k, _ in rows[1].coords] == ["X'", "Y'", "φ"]
    assert rows[0].time == Interval(F(11), F(113, 10))
    with pytest.raises(InputError, match="contradicts"):
        rows_from_reach(_Proved("vacuous"), label="proved")  # a caller cannot promote a proof
    with pytest.raises(InputError, match="label"):
        rows_from_reach(_Claim(None))
    (box,) = plot_boxes_from_reach(_Proved("proved"))
    assert box.frame == "target" and box.label == "proved"
    # reference (0, 2): X' points along world y
    assert box.corners()[0] == pytest.approx((0.06, 0.87))
    (flat,) = plot_boxes_from_reach(_Proved("proved", reference=None))
    assert flat.frame == "world" and flat.corners()[0] == pytest.approx((0.87, -0.06))
    with pytest.raises(InputError, match="target-frame"):
        plot_box_from_pose_box(_Box("rest", False), label="proved", frame="target")
