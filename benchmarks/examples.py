"""Example benchmarks. Pair part: time to prove the two-robot separation (kernel tubes of both
robots, separation bound, checked witness) and to refute the non-waiting mutant, against the
30 s target. Train part: time to prove the train property against the 30 s target,
z3 vs cvc5 on the train invariant's obligations (same SMT-LIB text, same run), and simulation
campaign throughput (roscert.sim adversarial runs and search_extreme, each CPS.check-ed, with
the adversary's max |posX| against the proved supremum), and the time to refute the mutant.
Plain script: prints a table."""

from __future__ import annotations

import statistics
import time
from fractions import Fraction

from roscert.robots.train import TrainParams, adversarial_search, campaign, certify
from roscert.verify import TrainAutomaton, decide, worst_case_excursion


def _best(f, n: int = 3) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def pair_rows() -> list[tuple[str, str, str, str]]:
    """The two-robot example: proof (label must be proved) and refutation of the mutant."""
    from roscert.robots.pair import mutant_system, pair_system

    cert = pair_system().certify()
    assert cert.label == "proved", cert.summary()
    t_prove = _best(lambda: pair_system().certify())
    t_refute = _best(lambda: mutant_system().certify(), n=1)
    return [("pair: prove KeepApart (2 tubes + separation + witness)", f"{t_prove:.3f} s",
             "target 30 s", f"{t_prove / 30:.4f}"),
            ("pair mutant: refute (search + shrink + CPS.check)", f"{t_refute:.3f} s",
             "target 30 s", f"{t_refute / 30:.4f}")]


def main() -> None:
    p = TrainParams()
    rows: list[tuple[str, str, str, str]] = pair_rows()
    t_prove = _best(lambda: certify(p, campaign_runs=0, cross_check=False))
    rows.append(("train: prove (reach + kernel SMT rule, z3 + witness)", f"{t_prove:.3f} s",
                 "target 30 s", f"{t_prove / 30:.4f}"))
    model = p.safety_model()
    qs = TrainAutomaton(model, worst_case_excursion(model).sup_pos).obligations()
    t_z3 = _best(lambda: [decide(q, "z3") for q in qs])
    t_cvc5 = _best(lambda: [decide(q, "cvc5") for q in qs])
    rows.append((f"train invariant, z3 ({len(qs)} obligations)", f"{t_z3:.3f} s",
                 f"cvc5 {t_cvc5:.3f} s", f"z3/cvc5 {t_z3 / t_cvc5:.2f}"))
    n = 20
    t = time.perf_counter()
    runs = campaign(p, "adversarial", n, seed=0)
    ok = [r.check().ok for r in runs]
    dt = time.perf_counter() - t
    ev = statistics.mean(r.events for r in runs)
    rows.append((f"train campaign, roscert.sim adversarial ({n} runs, {ev:.0f} events, checked)",
                 f"{n / dt:.1f} runs/s", f"{sum(ok)}/{n} pass CPS.check", "-"))
    t = time.perf_counter()
    s = adversarial_search(p, n, seed=0)
    dt = time.perf_counter() - t
    sup = worst_case_excursion(model).sup_pos
    assert sup is not None and s.best is not None
    rows.append((f"train falsify campaign ({s.runs} checked runs), max |posX| / proved sup",
                 f"{(s.runs + s.infeasible) / dt:.1f} runs/s",
                 f"{float(s.best.max_abs_pos):.5f} / {float(sup)}",
                 f"{float(s.best.max_abs_pos / sup):.5f}"))
    t_cx = _best(lambda: certify(p.with_(alert_dist=Fraction(4)), campaign_runs=0), n=1)
    rows.append(("train mutant (alert_dist 4): refute (search + shrink + checks)",
                 f"{t_cx:.3f} s", "target 30 s", f"{t_cx / 30:.4f}"))
    w = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{w}}  {'roscert':>14}  {'peer / target':>22}  ratio")
    for name, mine, peer, ratio in rows:
        print(f"{name:<{w}}  {mine:>14}  {peer:>22}  {ratio}")


if __name__ == "__main__":
    main()
