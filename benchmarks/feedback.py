"""Feedback-loop certificates (issue 16): the bang-bang cart with a periodic position sensor
(10 Hz, readings within 20 ms, ±1 cm; 12 s mission) certified by the closed-loop kernel rule,
against the issue's 10 s target; the proved bound against an adversarial campaign in the same
run (tightness: the adversary's excursion past the stop threshold over the proved one); and the
refutation of the proportional controller with the restarting motor.

``python benchmarks/feedback.py [--quick]`` prints the table; ``benchmarks/run_all`` collects
:func:`rows`."""

from __future__ import annotations

import argparse
import sys
import time
from fractions import Fraction as Q
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "verify"))

from _table import Row, Table, markdown  # noqa: E402


def rows(*, campaign: int = 24, quick: bool = False) -> Table:
    from loop_cart import BANG_BANG, POS, PROPORTIONAL, STOP_AT, BangBang, loop_cps, sensor

    from roscert.certify import certify_system
    from roscert.cps import DeviceAgent
    from roscert.sim import AdversarialPlant, Objective, simulate

    out: list[Row] = []
    t = time.perf_counter()
    cert = certify_system(BANG_BANG)
    dt = time.perf_counter() - t
    assert cert.label == "proved", cert.summary()
    assert cert.proof is not None
    out.append(Row("bang-bang cart: certify (closed loop, 120 samples, witness)", "s", dt, 10.0,
                   "issue target", note=f"prove {cert.seconds.get('prove', 0):.3f} s"))
    proved_sup = Q(2) - Q(1, 5) - cert.proof.margin
    best = Q(0)
    n = 0
    for bias in (-sensor.error, Q(0)):
        agent = DeviceAgent(sensor.emission(bias), publishes=(POS,))
        cps = loop_cps(BangBang(), "idle", sensor_agent=agent)
        for seed in range(campaign // 2):
            plant = AdversarialPlant(Objective({"v": 1}, 1 if seed == 0 else 0), seed=seed)
            run = simulate(cps, plant)
            assert BANG_BANG.cps.check(run).ok
            x = run.physics.x
            best = max(best, max(x(k) for k in run.physics.v.knots))
            n += 1
    out.append(Row(f"bang-bang cart: tightness, adversary's excursion past {float(STOP_AT)} m "
                   f"/ proved ({n} checked runs)", "ratio", float((best - STOP_AT)
                                                               / (proved_sup - STOP_AT)),
                   1.0, "exact", better="higher",
                   note=f"proved sup x {float(proved_sup):.5f} m, adversary {float(best):.5f} m"))
    out.append(Row("bang-bang cart: adversary's sup x / proved sup x", "ratio",
                   float(best / proved_sup), 1.0, "exact", better="higher"))
    out.append(Row("bang-bang cart: proved margin / hand-derived true margin 0.41629 m",
                   "ratio", float(cert.proof.margin / Q(41629, 100000)), 1.0, "exact",
                   better="higher"))
    if not quick:
        t = time.perf_counter()
        bad = certify_system(PROPORTIONAL, search_budget=2, shrink_budget=10)
        dt = time.perf_counter() - t
        assert bad.label == "refuted", bad.summary()
        out.append(Row("P-controller, restarting motor: refute (closed loop + adversary + "
                       "shrink)", "s", dt, 10.0, "issue target (cart)",
                       note=f"violated at t = {float(bad.counterexample_at or 0):.2f} s"))
    notes = ["The proved bound equals the hand-derived worst case (issue 16) exactly; the "
             "remaining tightness gap is the adversary's: bang-bang motor choices cannot steer "
             "the crossing of 1.31 m to just after a sampling instant."]
    return Table("Feedback loops: closed-loop certificates", out, notes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small campaign, no refutation")
    args = ap.parse_args()
    print(markdown(rows(campaign=8 if args.quick else 24, quick=args.quick)))


if __name__ == "__main__":
    main()
