"""The train certificate: **proved** (reachability + SMT invariant), **checked** (a witness run),
**tested** (an adversarial campaign), or **refuted** (a shrunk counterexample), or **vacuous**.

* proved (a): :func:`roscert.verify._train_reach.worst_case_excursion` — exact rational supremum
  of ``|posX|`` over all behaviours the specs allow; the clearance to the walls follows.
* proved (b): the inductive invariant of :class:`roscert.verify._train_invariant.TrainAutomaton`,
  every obligation ``unsat`` by z3 (and cross-checked by cvc5 where it answers).
* checked: a nominal run that passes ``CPS.check``, in which the train moves and reaches both
  alert zones (without it the certificate says ``vacuous``, findings "lesson").
* tested: ``campaign_runs`` adversarial runs, each ``CPS.check``-ed; the largest excursion seen.
* refuted: when the reachable set touches a wall, a concrete run (exact rational event times)
  that passes ``CPS.check`` and collides, shrunk to the fewest events and simplest choices.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from roscert.robots.train._params import TrainParams
from roscert.robots.train._runs import (
    Counterexample,
    SearchCampaign,
    TrainRun,
    adversarial_search,
    find_counterexample,
    simulate_run,
)
from roscert.sim import InfeasibleRun
from roscert.verify._smt import SmtAnswer, decide
from roscert.verify._train_invariant import TrainAutomaton
from roscert.verify._train_reach import Excursion, worst_case_excursion

Verdict = Literal["proved", "refuted", "vacuous", "unknown"]
Q = Fraction


@dataclass
class TrainCertificate:
    """What :func:`certify` established, with the label of every claim (design §3)."""

    params: TrainParams
    verdict: Verdict
    excursion: Excursion
    smt: list[SmtAnswer] = field(default_factory=list)
    witness: TrainRun | None = None
    witness_ok: bool = False
    campaign: SearchCampaign | None = None
    counterexample: Counterexample | None = None
    seconds: dict[str, int] = field(default_factory=dict)   # phase → nanoseconds

    def solver_tags(self) -> list[str]:
        return sorted({a.tag for a in self.smt})

    def smt_proves(self, solver: str) -> bool | None:
        """All obligations ``unsat`` by ``solver`` (``None`` if it was not asked)."""
        ans = [a for a in self.smt if a.solver == solver]
        return None if not ans else all(a.proves for a in ans)

    def to_json(self) -> dict[str, Any]:
        """The certificate as JSON-ready data (rationals as ``p/q`` strings)."""
        e = self.excursion
        out: dict[str, Any] = {
            "schema": "roscert.train-certificate/1",
            "robot": "train",
            "params": self.params.to_dict(),
            "verdict": self.verdict,
            "assumptions": {
                "controller_timing": self.params.controller_timing,
                "controller_delay": self.params.controller_delay().render(),
                "motor_policy": self.params.motor_policy,
                "network": f"0 < delta < {self.params.net_delay}",
            },
            "reachability": {
                "label": "proved" if e.sup_pos is not None else "refuted",
                "command_latency": e.latency.render(),
                "stages": {d.name: d.render() for d in e.stages},
                "sup_abs_pos": None if e.sup_pos is None else str(e.sup_pos),
                "attained": e.attained,
                "min_clearance_to_wall": None if e.clearance is None else str(e.clearance),
                "TrainSafe_bound": str(self.params.safe_pos),
                "TrainSafe": None if e.sup_pos is None else e.sup_pos <= self.params.safe_pos,
            },
            "invariant": {
                "obligations": len({a.query for a in self.smt}),
                "z3_all_unsat": self.smt_proves("z3"),
                "cvc5_all_unsat": self.smt_proves("cvc5"),
                "solvers": self.solver_tags(),
                "not_unsat": sorted({f"{a.solver}:{a.query}:{a.status}" for a in self.smt
                                     if not a.proves}),
            },
            "seconds": {k: f"{v / 1e9:.4f}" for k, v in self.seconds.items()},
        }
        if self.witness is not None:
            out["witness"] = {"label": "checked" if self.witness_ok else "failed",
                              **_run_json(self.witness)}
        c = self.campaign
        if c is not None:
            out["campaign"] = {"label": "tested", "strategy": c.strategy, "runs": c.runs,
                               "infeasible_skipped": c.infeasible, "violations": c.violations,
                               "max_abs_pos": str(c.best.max_abs_pos)}
        cx = self.counterexample
        if cx is not None:
            out["counterexample"] = {
                "label": "checked", "shrink_steps": cx.steps, "shrink_replays": cx.shrink.calls,
                "search_evaluations": cx.evaluations,
                "choices": [{"kind": kind, "key": [str(k) for k in key], "time": str(t)}
                            for (kind, key), t in cx.schedule.entries],
                **_run_json(cx.run, events=True)}
        return out

    def summary(self) -> str:
        """Plain-text lines for the terminal."""
        e = self.excursion
        p = self.params
        lines = [f"train: {self.verdict.upper()}  (controller timing {p.controller_timing} "
                 f"{p.controller_delay().render()}, motor policy {p.motor_policy})"]
        if e.sup_pos is not None:
            rel = "<" if not e.attained else "<="
            lines.append(f"  proved   sup |posX| = {e.sup_pos} ({float(e.sup_pos):.4f} m, "
                         f"{'attained' if e.attained else 'not attained'}); train end to wall "
                         f"{'>' if not e.attained else '>='} {e.clearance} m")
            if e.sup_pos <= p.safe_pos:
                lines.append(f"  proved   TrainSafe |posX| {rel} {e.sup_pos} <= {p.safe_pos}")
            else:
                lines.append(f"  TrainSafe |posX| <= {p.safe_pos} is not implied (sup "
                             f"{e.sup_pos})")
        else:
            lines.append("  reachability: the excursion is unbounded under these specs")
        if self.smt:
            z, c = self.smt_proves("z3"), self.smt_proves("cvc5")
            n = len({a.query for a in self.smt})
            lines.append(f"  invariant: {n} obligations; z3 {'all unsat' if z else 'NOT all unsat'}"
                         f"; cvc5 {'all unsat' if c else 'not all unsat' if c is False else '-'}"
                         f"  [{', '.join(self.solver_tags())}]")
        if self.witness is not None:
            w = self.witness
            lines.append(f"  {'checked' if self.witness_ok else 'FAILED'}  witness: "
                         f"{w.events} events, zones {', '.join(w.sides_reached) or 'none'}, "
                         f"|posX| <= {float(max(w.max_pos, -w.min_pos)):.4f}")
        if self.campaign is not None:
            cp = self.campaign
            lines.append(f"  tested   adversarial search: {cp.runs} runs, {cp.violations} "
                         f"violations, max |posX| {float(cp.best.max_abs_pos):.4f}")
        if self.counterexample is not None:
            c_ = self.counterexample.run
            lines.append(f"  refuted  counterexample: {c_.events} events, "
                         f"{len(self.counterexample.schedule.entries)} non-nominal choices (shrunk "
                         f"in {self.counterexample.steps} steps), train end "
                         f"{float(-c_.clearance):.4f} m beyond "
                         f"the wall")
        return "\n".join(lines)


def _run_json(r: TrainRun, events: bool = False) -> dict[str, Any]:
    d: dict[str, Any] = {"events": r.events, "horizon": str(r.horizon),
                         "max_pos": str(r.max_pos), "min_pos": str(r.min_pos),
                         "clearance": str(r.clearance), "sides_reached": list(r.sides_reached),
                         "plant": r.plant}
    if events:
        d["schedule"] = [{"loc": e.loc, "index": e.index, "time": str(e.time),
                          "kind": e.kind.value, "topic": e.message.topic.name,
                          "payload": str(e.message.payload)}
                         for e in r.execution.trace.by_time()]
    return d


def certify(params: TrainParams, *, campaign_runs: int = 20, seed: int = 0,
            cross_check: bool = True, shrink_budget: int = 80) -> TrainCertificate:
    """Certify the train's safety for ``params`` (see the module doc for every part)."""
    ns: dict[str, int] = {}
    t0 = time.perf_counter_ns()
    model = params.safety_model()
    exc = worst_case_excursion(model)
    ns["reachability"] = time.perf_counter_ns() - t0
    cert = TrainCertificate(params, "unknown", exc, seconds=ns)
    # checked: a witness that the specs admit a moving, alerting train
    t0 = time.perf_counter_ns()
    try:
        w = simulate_run(params, "nominal", visits=2)
        cert.witness = w
        cert.witness_ok = w.check().ok and len(set(w.sides_reached)) == 2 and w.max_pos != w.min_pos
    except InfeasibleRun:
        cert.witness_ok = False
    ns["witness"] = time.perf_counter_ns() - t0
    if exc.collision_possible:
        t0 = time.perf_counter_ns()
        cert.counterexample = find_counterexample(params, shrink_budget=shrink_budget, seed=seed)
        ns["counterexample"] = time.perf_counter_ns() - t0
        if cert.counterexample is not None:
            cert.verdict = "refuted"
        return cert
    assert exc.sup_pos is not None
    t0 = time.perf_counter_ns()
    obligations = TrainAutomaton(model, exc.sup_pos).obligations()
    cert.smt = [decide(q, "z3") for q in obligations]
    ns["smt_z3"] = time.perf_counter_ns() - t0
    if cross_check:
        t0 = time.perf_counter_ns()
        cert.smt += [decide(q, "cvc5") for q in obligations]
        ns["smt_cvc5"] = time.perf_counter_ns() - t0
    if campaign_runs:
        t0 = time.perf_counter_ns()
        cert.campaign = adversarial_search(params, campaign_runs, seed=seed)
        ns["campaign"] = time.perf_counter_ns() - t0
    z3_ok = cert.smt_proves("z3")
    if not cert.witness_ok:
        cert.verdict = "vacuous"
    elif z3_ok and exc.sup_pos <= params.safe_pos:
        cert.verdict = "proved"
    return cert


def write_counterexample_pictures(run: TrainRun, out_dir: Path) -> list[Path]:
    """Write the run's message-sequence diagram (``train-counterexample.svg``) and its position
    plot with walls and alert zones (``train-counterexample.png``) into ``out_dir``."""
    from roscert.report import (
        polyline_from_execution,
        position_time_png,
        sequence_svg,
        write_atomic,
    )

    p = run.params
    out_dir.mkdir(parents=True, exist_ok=True)
    svg = sequence_svg(run.execution.trace, title=f"train counterexample: {run.events} events, "
                       f"end {float(-run.clearance):.3f} m beyond the wall")
    curve = polyline_from_execution(run.execution, until=run.horizon, kind="counterexample",
                                    name="posX (counterexample)")
    thr = p.threshold
    png = position_time_png([curve], walls=[p.boundary - p.half_width, -(p.boundary - p.half_width)],
                            alert_zones=[(thr, p.boundary), (-p.boundary, -thr)],
                            title="train centre posX; walls drawn at boundary − hwidth")
    f_svg, f_png = out_dir / "train-counterexample.svg", out_dir / "train-counterexample.png"
    write_atomic(f_svg, svg.encode())
    write_atomic(f_png, png)
    return [f_svg, f_png]
