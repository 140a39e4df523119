from fractions import Fraction as F

import pytest

from roscert.agents import DeviceSpec, EnvelopePhase, QInterval, VelocityEnvelope
from roscert.errors import SpecError
from roscert.loe import Violation


def _two_phase() -> VelocityEnvelope:
    go = EnvelopePhase(QInterval(1, 2), QInterval(5, 6), 0, 1, F(1, 10), 1)
    stop = EnvelopePhase(QInterval(5, 6), None, QInterval(F(9, 10), F(11, 10)), 0, F(1, 10), 1)
    return VelocityEnvelope("linear", 0, (go, stop))


def test_bounds_follow_changes_to_tube() -> None:
    env = _two_phase()
    assert env.bounds_at(F(0)) == QInterval(0, 0)
    # Command may or may not have arrived, and the reaction may be under way.
    assert env.bounds_at(F(3, 2)) == QInterval(0, F(11, 10))
    # Settled: start.hi + R = 3.
    assert env.bounds_at(F(3)) == QInterval(F(9, 10), F(11, 10))
    # Second command pending or reacting: hull of old band and transition to 0.
    assert env.bounds_at(F(11, 2)) == QInterval(F(-1, 10), F(11, 10))
    assert env.bounds_at(F(7)) == QInterval(F(-1, 10), F(1, 10))
    assert env.breakpoints() == [F(0), F(1), F(2), F(3), F(5), F(6), F(7)]


def test_point_phase_and_noop_request() -> None:
    # A request equal to the current value is a no-op: the band never widens beyond ε.
    ph = EnvelopePhase(QInterval.point(1), None, F(1, 2), F(1, 2), 0, F(1, 3))
    env = VelocityEnvelope("w", F(1, 2), (ph,))
    for t in (F(0), F(1), F(7, 6), F(10)):
        assert env.bounds_at(t) == QInterval.point(F(1, 2))


def test_validation_names_the_field() -> None:
    with pytest.raises(SpecError) as ei:
        EnvelopePhase(QInterval(1, 2), None, 0, 1, F(-1), 1)
    assert ei.value.field == "phase.eps"
    with pytest.raises(SpecError):
        QInterval(2, 1)
    with pytest.raises(SpecError) as ei:
        EnvelopePhase(QInterval(1, 2), None, 0, 1.5, 0, 1)  # type: ignore[arg-type]
    assert ei.value.field == "phase.target"
    gap = EnvelopePhase(QInterval.point(1), QInterval.point(2), 0, 1, 0, 0)
    with pytest.raises(SpecError):
        VelocityEnvelope("v", 0, (gap,)).bounds_at(F(3))


def test_device_spec_protocol_is_structural() -> None:
    class Silent:
        def check(self, physics: object, local_events: object) -> list[Violation]:
            return []

        def envelope(self, local_events: object) -> dict[str, VelocityEnvelope]:
            return {}

    assert isinstance(Silent(), DeviceSpec)
    assert not isinstance(object(), DeviceSpec)
