"""Long run of the independent soundness attack on the kernel (``docs/soundness-audit.md`` §3).

    python benchmarks/soundness_audit.py [--sets N] [--schedules M] [--steps S] [--sweeps K]
                                         [--seed X] [--quick]
    python benchmarks/soundness_audit.py --mutants [--long-budget B]

``--mutants`` runs only the mutant suite of ``tests/verify/test_mutants.py`` (issue 12): sweeps
across each threshold of the train, the tutorial's cart and the pair; every verdict judged against
the truth and checked (proved: a longer campaign finds nothing; refuted: the counterexample passes
``CPS.check``; unknown: a gap is reported). Prints one row per mutant and the confusion table;
exit code 1 on any false verdict, exception, false vacuous or unknown more than 1 % beyond its
threshold.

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

import test_mutants as mutants  # noqa: E402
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
    ap.add_argument("--mutants", action="store_true", help="only the mutant suite (issue 12)")
    ap.add_argument("--long-budget", type=int, default=120,
                    help="simulations of the campaign that checks each proved mutant")
    args = ap.parse_args()
    if args.mutants:
        return _mutants(args.long_budget)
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


def _mutants(long_budget: int) -> int:
    """The full mutant sweep and its confusion table; returns 1 on any problem."""
    ms = (mutants.train_mutants() + mutants.cart_mutants() + mutants.goto_mutants()
          + mutants.pair_mutants())
    print(f"{'family':6} {'mutant':40} {'truth':12} {'verdict':9} {'check':5} {'s':>6}  note")
    rows = []
    t_all = time.perf_counter()
    for m in ms:
        r = mutants.judge(m, long_budget)
        rows.append(r)
        print(f"{m.family:6} {m.name:40} {r.truth:12} {r.verdict:9} {'ok' if r.ok else 'FAIL':5} "
              f"{r.seconds:6.2f}  {r.note[:90]}", flush=True)
    table = mutants.confusion(rows)
    verdicts = ["proved", "refuted", "unknown", "vacuous", "exception"]
    print()
    print(f"{'truth / verdict':14} " + " ".join(f"{v:>9}" for v in verdicts))
    for truth in ("safe", "unsafe", "undetermined"):
        print(f"{truth:14} " + " ".join(f"{table[(truth, v)]:9d}" for v in verdicts))
    worst = max(rows, key=lambda r: r.seconds)
    print(f"({len(rows)} mutants, {time.perf_counter() - t_all:.0f} s; slowest "
          f"{worst.seconds:.1f} s: {worst.mutant.family} {worst.mutant.name})")
    bad = mutants.problems(rows)
    for b in bad:
        print("PROBLEM", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
