"""Long run of the independent soundness attack on the kernel (``docs/soundness-audit.md`` §3).

    python benchmarks/soundness_audit.py [--sets N] [--schedules M] [--steps S] [--sweeps K]
                                         [--seed X] [--quick]

For ``N`` random admissible parameter sets (reaction time 0–0.4 s, general affine ``motorPrec``
with cross terms, send jitter, delivery windows that may reach 0, ``minGap``, ``delRes`` 10–1000)
and targets (all quadrants, on both axes, next to the excluded disc, almost on an axis so the turn
is shorter than ``reacTime``), the exact attacker of ``tests/verify/test_soundness_audit.py``
(restated spec, no kernel code) hill-climbs every instant (``mt1``–``mt3``, ``rest``) × coordinate
× direction and checks every pose against the kernel's boxes. Printed per set: runs, escapes
(an escape is an unsoundness: exit code 1), and the worst-coordinate tightness (adversary spread /
proved width) at ``mt3`` and at rest — beside the same figure for the peer measured in this run,
the repository's own float adversary ``roscert.robots.icreate.adversarial_spread`` (written with
the kernel's schedule, so not independent). ratio = independent / peer.

Then ``M`` generic schedules straight into ``prove_reach`` (``random_schedule``: 3–6 commands,
reversing and several revolutions, overlapping receive windows, large accuracies): runs and
escapes per schedule and the worst-coordinate tightness (no peer: the in-repo adversary is
iCreate-only). Spinning schedules are where the point-wise tube is loosest (the heading tube
covers whole turns, so the position bound approaches ``∫ max|v|``); soundness is what counts.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "verify"))

import test_soundness_audit as audit  # noqa: E402

from roscert.errors import AssumptionError  # noqa: E402
from roscert.geometry import Cart2D  # noqa: E402
from roscert.robots.icreate import adversarial_spread  # noqa: E402


def _peer_ratio(target: tuple[audit.Q, audit.Q], params: audit.ICreateParams,
                boxes: audit.Boxes, inst: str) -> float:
    adv = adversarial_spread(target, params)
    worst = float("inf")
    for c in audit.COORDS:
        lo, hi = boxes[inst][c]
        width = float((hi - lo).mid())
        if width > 0:
            worst = min(worst, adv.spread(inst, c) / width)
    return worst


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", type=int, default=40)
    ap.add_argument("--schedules", type=int, default=10)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--sweeps", type=int, default=1)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="4 sets, 10 steps, no sweeps")
    args = ap.parse_args()
    if args.quick:
        args.sets, args.schedules, args.steps, args.sweeps = 4, 2, 10, 0
    rng = random.Random(args.seed)
    print(f"{'#':>3} {'target':>18} {'reac':>6} {'runs':>6} {'esc':>4} "
          f"{'mt3 ind':>8} {'mt3 peer':>8} {'ratio':>6} {'rest ind':>8} {'rest peer':>9} "
          f"{'ratio':>6} {'s':>5}")
    total_runs = escapes = 0
    ind: dict[str, list[float]] = {"mt3": [], "rest": []}
    peer: dict[str, list[float]] = {"mt3": [], "rest": []}
    done = 0
    t_all = time.perf_counter()
    while done < args.sets:
        params = audit.random_params(rng)
        target = audit.random_target(rng)
        if params is None or target == (0, 0):
            continue
        try:
            params.check_target(Cart2D(*target))
        except AssumptionError:
            continue
        t0 = time.perf_counter()
        spec = audit.icreate_spec(target, params)
        boxes = audit.kernel_boxes(target, params)
        res = audit.Attacker(spec, boxes, random.Random(done), check_every=5).run(
            args.steps, args.sweeps)
        total_runs += res.runs
        escapes += len(res.escapes)
        row = []
        for inst in ("mt3", "rest"):
            mine = min(v for (i, _), v in res.ratio.items() if i == inst)
            theirs = _peer_ratio(target, params, boxes, inst)
            ind[inst].append(mine)
            peer[inst].append(theirs)
            row += [mine, theirs, mine / theirs if theirs > 0 else float("inf")]
        tgt = f"({float(target[0]):.3f}, {float(target[1]):.3f})"
        print(f"{done:3d} {tgt:>18} {float(params.reac_time):6.3f} {res.runs:6d} "
              f"{len(res.escapes):4d} {row[0]:8.3f} {row[1]:8.3f} {row[2]:6.3f} "
              f"{row[3]:8.3f} {row[4]:9.3f} {row[5]:6.3f} {time.perf_counter() - t0:5.1f}",
              flush=True)
        for e in res.escapes[:3]:
            print("    ESCAPE", e)
        done += 1
    print()
    print(f"{'figure':48} {'independent':>11} {'peer':>8} {'ratio':>7}")
    for inst in ("mt3", "rest") if ind["rest"] else ():
        for name, fn in (("median", statistics.median), ("min", min)):
            a, b = fn(ind[inst]), fn(peer[inst])
            ratio = f"{a / b:7.3f}" if b > 0 else f"{'∞':>7}"
            print(f"{'worst-coordinate tightness at ' + inst + ' (' + name + ')':48} "
                  f"{a:11.3f} {b:8.3f} {ratio}")
    print(f"{'escapes (poses certainly outside a proved box)':48} {escapes:11d} {'—':>8}")
    print(f"{'admissible executions tried':48} {total_runs:11d} {'—':>8}")
    print(f"({args.sets} parameter sets, {time.perf_counter() - t_all:.0f} s; peer = "
          f"roscert.robots.icreate.adversarial_spread)")
    escapes += _schedules(args, rng)
    return 1 if escapes else 0


def _schedules(args: argparse.Namespace, rng: random.Random) -> int:
    """The generic-schedule campaign; returns the number of escapes."""
    print()
    print(f"{'#':>3} {'cmds':>4} {'reac':>5} {'runs':>6} {'esc':>4} {'worst rest':>10} "
          f"{'worst theta':>11} {'s':>5}")
    escapes = runs = 0
    for i in range(args.schedules):
        t0 = time.perf_counter()
        spec, schedule = audit.random_schedule(rng)
        n = len(spec.commands)
        res = audit.Attacker(spec, audit.schedule_boxes(schedule), random.Random(i),
                             check_every=5).run(args.steps, args.sweeps)
        runs += res.runs
        escapes += len(res.escapes)
        rest = [v for (inst, _), v in res.ratio.items() if inst == "rest"]
        theta = res.ratio.get(("rest", "theta"), float("nan"))
        print(f"{i:3d} {n:4d} {float(spec.reac):5.2f} {res.runs:6d} {len(res.escapes):4d} "
              f"{min(rest):10.3f} {theta:11.3f} {time.perf_counter() - t0:5.1f}", flush=True)
        for e in res.escapes[:3]:
            print("    ESCAPE", e)
    print(f"generic schedules: {args.schedules}, executions {runs}, escapes {escapes}")
    return escapes


if __name__ == "__main__":
    sys.exit(main())
