"""Fault campaign: each broken assumption is detected, the robot is stopped, the certificate is
void for the run, and nothing recorded before the fault is lost — in the simulator (``CPS.check``
and a replayed ``RuntimeMonitor`` on the iCreate CPS) and live on a real roscore (``LiveLoop`` with
the iCreate controller, the driver adapter and a simulated robot). ``benchmarks/faults.py`` prints
the same as a table."""

from __future__ import annotations

from pathlib import Path

import pytest
from faultlib import FAULTS, run_live_fault, sim_fault

#: which assumption each live fault must (at least) be reported as
EXPECTED = {
    "loss": {"accDelDelay"},
    "duplicate": {"EOReliableDelivery"},
    "reorder": {"accDelDelay", "EOReliableDelivery"},
    "delay": {"accDelDelay"},
    "clock_jump": {"timingAcc", "controllerAlive", "accDelDelay"},
    "stalled_handler": {"controllerAlive", "timingAcc"},
    "handler_exception": {"handler"},
    "flood": {"accDelDelay"},
}


@pytest.mark.parametrize("fault", FAULTS)
def test_simulated_fault_is_detected_and_stops(fault: str, tmp_path: Path) -> None:
    r = sim_fault(fault, tmp_path)
    assert r.data_kept
    if fault == "none":
        assert r.check_detects == () and r.monitor_detects == () and not r.stopped
        return
    assert r.check_detects, f"CPS.check missed {fault}"
    assert r.monitor_detects and r.stopped, f"the monitor missed {fault}"


@pytest.mark.ros
@pytest.mark.parametrize("fault", FAULTS)
def test_live_fault_is_detected_stops_the_robot_and_keeps_the_data(ros1, fault: str,  # type: ignore[no-untyped-def]
                                                                     tmp_path: Path) -> None:
    r = run_live_fault(ros1, fault, tmp_path, prefix=f"/flt_{fault}", flood_n=2_000)
    assert r.data_kept, r
    assert r.events_before_fault >= 1 or fault in ("handler_exception", "stalled_handler"), r
    if fault == "none":
        assert not r.detected, r.first
        return
    if fault == "flood":
        # the goal gate rejects goals while the program runs (goal policy reject): the flood
        # never reaches the controller, the certified run goes on unharmed
        assert not r.detected, r.first
        assert any(n.endswith("goals rejected by the goal gate") and not n.startswith("0 ")
                   for n in r.notes), r.notes
        return
    assert r.detected, f"monitor missed {fault}: {r}"
    assert set(r.assumptions) & EXPECTED[fault], r
    assert r.stopped, f"no zero Twist after the breach: {r}"
