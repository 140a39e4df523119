"""Fault campaign: faults × detected / stopped / data kept, in the simulator and on a real roscore.

    python benchmarks/faults.py [--flood N] [--no-ros] [--quick]

Simulator rows: a nominal execution of the iCreate CPS (target (1, 1), default parameters) with
the fault applied to its trace (``tests/reliability/faultlib.py``: removed, copied, swapped or
shifted events, a stepped clock, a stalled or dead handler, 10,000 targets in a second). The peer
is the offline checker ``CPS.check`` (which checkers flag the run) beside the online
``RuntimeMonitor`` replaying the same events (which assumptions it reports, and whether it stopped
the robot). Live rows: ``LiveLoop`` (iCreate controller, driver adapter, simulated robot, monitor)
on a ``roscore`` started here on a free loopback port, one fault injected per run through a
fault-injecting transport or handler; "stopped" means a zero ``Twist`` was observed on
``/cmd_vel`` after the driver latched its stop and only zero ones after it; "data kept" means every
event recorded before the fault is in the crash-safe trace file (``JsonlTraceWriter``); latency is
from the fault to the stop.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "reliability"))

from faultlib import FAULTS, run_live_fault, sim_fault  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flood", type=int, default=10_000, help="goals in the flood (default 10000)")
    ap.add_argument("--no-ros", action="store_true", help="simulator rows only")
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: a flood of 1000 goals unless --flood is given")
    args = ap.parse_args(argv)
    if args.quick and "--flood" not in (argv if argv is not None else sys.argv[1:]):
        args.flood = 1000
    logging.disable(logging.ERROR)  # the monitor logs every breach; the table says it once
    tmp = Path(tempfile.mkdtemp(prefix="roscert-faults-"))
    ok = True

    print("Simulator (iCreate CPS, nominal run, fault applied to the trace)")
    head = (f"{'fault':<18} {'CPS.check (peer) flags':<44} {'monitor reports':<34} "
            f"{'stopped':>7} {'data kept':>9}")
    print(head)
    print("-" * len(head))
    for f in FAULTS:
        r = sim_fault(f, tmp)
        expect = f == "none"
        good = (not r.check_detects and not r.monitor_detects) if expect else (
            bool(r.check_detects) and bool(r.monitor_detects) and r.stopped)
        ok &= good and r.data_kept
        print(f"{f:<18} {', '.join(r.check_detects) or '-':<44} "
              f"{', '.join(r.monitor_detects) or '-':<34} {'yes' if r.stopped else 'no':>7} "
              f"{'yes' if r.data_kept else 'NO':>9}")
    if args.no_ros:
        return 0 if ok else 1

    from roscert.ros import RosMaster

    master = RosMaster(tmp / "ros")
    uri = master.start()
    try:
        from roscert.ros import Ros1Transport

        ros1 = Ros1Transport("roscert_faults", anonymous=True)
        print()
        print(f"Live (roscore at {uri}; LiveLoop: iCreate controller + driver + simulated robot)")
        head = (f"{'fault':<18} {'detected':>8} {'first breach':<22} {'all reported':<38} "
                f"{'stopped':>7} {'data kept':>9} {'events':>6} {'latency ms':>10}")
        print(head)
        print("-" * len(head))
        for f in FAULTS:
            r = run_live_fault(ros1, f, tmp, prefix=f"/bench_{f}", flood_n=args.flood)
            if f == "flood":  # the goal gate rejects every goal while the program runs: the
                # certified run goes on unharmed (tests/reliability/test_faults.py)
                good = not r.detected and any(n.endswith("rejected by the goal gate") and
                                              not n.startswith("0 ") for n in r.notes)
            else:
                good = (not r.detected) if f == "none" else (r.detected and r.stopped)
            ok &= good and r.data_kept
            first = r.first.split(" ")[0] if r.first else "-"
            lat = f"{r.latency_s * 1e3:.0f}" if r.latency_s is not None else "-"
            print(f"{f:<18} {'yes' if r.detected else 'no':>8} {first:<22} "
                  f"{', '.join(r.assumptions) or '-':<38} {'yes' if r.stopped else 'no':>7} "
                  f"{'yes' if r.data_kept else 'NO':>9} {r.events:>6} {lat:>10}"
                  + (f"   ({'; '.join(r.notes)})" if r.notes else ""))
        ros1.close()
    finally:
        master.stop()
    print()
    print("all faults detected, robot stopped, data kept (the goal flood rejected by the gate)"
          if ok else "SOME FAULT WAS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)  # rospy's threads would keep the interpreter alive
