"""The train certificate (design §3): **proved** (a kernel proof with a witness), **refuted** (a
shrunk counterexample that passes ``CPS.check``), **vacuous** (a solver proof that the specs
admit no run, naming the conflicting specs) or **unknown** (with its gap); the witness run is
**checked**, the adversarial campaign **tested**.

* vacuous: :func:`vacuity_queries` — the spec constraints at the instant they conflict; the
  kernel's :func:`roscert.verify.prove_spec_conflict` issues a ``Proved[SpecConflict]`` naming the
  specs only when z3 and cvc5 answer ``unsat`` (reaction time 0 with a moving train: a continuous
  speed cannot jump; a controller that cannot answer before the next alert must be received);
* proved: the kernel's SMT rule (:func:`roscert.verify.prove_invariant`) over the obligations of
  :class:`roscert.verify.TrainAutomaton` for the exact bound of
  :func:`roscert.verify.worst_case_excursion` (the supremum of ``|posX|`` over all behaviours the
  specs allow) — every obligation ``unsat`` by z3, cross-checked by cvc5; the result is a
  :class:`roscert.verify.Proved` ``InvariantBound`` (``|posX| < sup``, and ``TrainSafe``) with a
  :mod:`roscert.sim` witness that passes ``CPS.check`` attached (:func:`witness_run`; without
  one the proof's label is ``unknown``, not vacuous: no conflict is proved);
* refuted: when the exact reachable set passes the wall or ``TrainSafe``, the proof-driven
  falsifier (:func:`~roscert.robots.train.find_counterexample`) finds a run that passes
  ``CPS.check`` and breaks it, shrunk by :func:`roscert.sim.shrink`;
* tested: ``campaign_runs`` simulations of :func:`roscert.sim.falsify`, each checked;
* unknown: none of these; ``gap`` says the proved bound, the worst run found and where the gap
  lies.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from roscert.robots.train import _params, _program, _specs
from roscert.robots.train._params import TrainParams
from roscert.robots.train._runs import (
    Counterexample,
    Goal,
    SearchCampaign,
    SpacingPlant,
    TrainRun,
    adversarial_search,
    find_counterexample,
    simulate_run,
)
from roscert.robots.train._specs import train_cps
from roscert.sim import InfeasibleRun
from roscert.verify import (
    Bound,
    Excursion,
    InvariantBound,
    Proved,
    SmtAnswer,
    SmtQuery,
    SpecConflict,
    TrainAutomaton,
    Witness,
    binding,
    checked_witness,
    json_sha256,
    library_versions,
    prove_invariant,
    prove_spec_conflict,
    smt_real,
    source_sha256,
    utc_now,
    worst_case_excursion,
)

Verdict = Literal["proved", "refuted", "vacuous", "unknown"]
Q = Fraction

SCHEMA = "roscert.train-certificate/2"


SPEC_MODULES = (_params, _specs)
"""The modules a train certificate's ``specs_sha256`` names: the devices ``ProximitySensor``,
``SlowMotorQ``, the network and the CPS (``_specs``) and the safety model the proof reasons about
(``TrainParams.safety_model``, ``_params``)."""


def program_sha256() -> str:
    """sha256 of the train program's source file (``roscert/robots/train/_program.py``)."""
    return source_sha256(_program)


def params_sha256(params: TrainParams) -> str:
    """sha256 of the canonical JSON of the parameters (``TrainParams.to_dict``)."""
    return json_sha256(params.to_dict())


def property_text(params: TrainParams) -> str:
    """The claim of a train certificate, in words (the certificate's ``property``)."""
    return (f"for every behaviour ProximitySensor, SlowMotorQ (motor policy "
            f"{params.motor_policy}), the controller timing ({params.controller_timing}) and "
            f"accDelDelay allow, and every time t: |posX(t)| stays below the proved bound (so the "
            f"train's ends keep the proved clearance to the walls at ±{params.boundary} m), and "
            f"TrainSafe |posX(t)| <= {params.safe_pos}")


@dataclass
class TrainCertificate(Bound):
    """What :func:`certify` established, with the label of every claim (design §3).

    ``verdict`` (computed, never stored) — ``proved`` (the kernel's
    :class:`~roscert.verify.Proved` bound with a passing witness, and ``TrainSafe`` part of its
    claim), ``vacuous`` (``vacuity``: the kernel's proof that the specs admit no run),
    ``refuted`` (a checked counterexample), ``unknown`` (neither; ``gap`` and ``reason`` say
    what is open); ``excursion`` — the exact reachability computation (``None`` when vacuous);
    ``proof`` — the kernel's result (``None`` if the SMT rule refused);
    ``answers`` — every solver answer (tagged); ``witness`` — the witness run;
    ``campaign``/``counterexample`` — the tested / refuting runs; ``seconds`` — phase →
    nanoseconds; ``settings`` — the arguments of :func:`certify` that shape the result
    (``campaign_runs``, ``seed``, ``cross_check``, ``shrink_budget``: what ``roscert check-cert``
    re-runs with); ``binding`` — :func:`roscert.verify.binding` of the program, the specs
    (:data:`SPEC_MODULES`) and the parameters."""

    params: TrainParams
    excursion: Excursion | None
    proof: Proved[InvariantBound] | None = None
    answers: tuple[SmtAnswer, ...] = ()
    witness: TrainRun | None = None
    campaign: SearchCampaign | None = None
    counterexample: Counterexample | None = None
    seconds: dict[str, int] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    binding: dict[str, Any] = field(default_factory=dict)
    created: str = field(default_factory=utc_now)
    vacuity: Proved[SpecConflict] | None = None
    reason: str = ""
    gap: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.binding:
            self.binding = binding([_program], SPEC_MODULES, self.params.to_dict())

    @property
    def witness_ok(self) -> bool:
        """Whether a passing witness is attached to the proof (or, without a proof, whether the
        witness run passed its checks)."""
        if self.proof is not None:
            return self.proof.label == "proved"
        return self.witness is not None and _witness(self.witness).ok

    def solver_tags(self) -> list[str]:
        return sorted({a.tag for a in self.answers})

    def smt_proves(self, solver: str) -> bool | None:
        """All obligations ``unsat`` by ``solver`` (``None`` if it was not asked)."""
        ans = [a for a in self.answers if a.solver == solver]
        return None if not ans else all(a.proves for a in ans)

    @property
    def verdict(self) -> Verdict:
        """The label, computed from the kernel results (design §3): ``refuted`` with a checked
        counterexample; ``vacuous`` with the kernel's proof that the specs admit no run
        (``vacuity``); ``proved`` when the proof's own label is (a passing witness attached) and
        ``TrainSafe`` is part of the kernel's claim; else ``unknown``."""
        if self.counterexample is not None:
            return "refuted"
        if self.vacuity is not None and self.vacuity.label == "vacuous":
            return "vacuous"
        if self.proof is None or self.proof.label != "proved":
            return "unknown"
        safe = dict(self.proof.claim.properties).get("TrainSafe")
        return "proved" if safe is not None and safe <= self.params.safe_pos else "unknown"

    @property
    def conflicts(self) -> list[str]:
        """The conflicting specs the kernel's vacuity proof names (empty unless vacuous)."""
        return [] if self.vacuity is None else list(self.vacuity.claim.specs)

    def to_json(self) -> dict[str, Any]:
        """The certificate as JSON-ready data (rationals as ``p/q`` strings)."""
        e = self.excursion
        pr = self.proof
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "created": self.created,
            "versions": dict(library_versions()),
            "robot": "train",
            "verdict": self.verdict,
            "property": property_text(self.params),
            **self.binding,
            "settings": dict(self.settings),
            "assumptions": {
                "controller_timing": self.params.controller_timing,
                "controller_delay": self.params.controller_delay().render(),
                "controller_delay_spec": self.params.controller_delay().spec,
                "software_agents": "one message at a time (SwSemantics' blocks)",
                "motor_policy": self.params.motor_policy,
                "network": f"0 < delta < {self.params.net_delay}",
            },
            "reachability": {
                "label": "vacuous", "command_latency": None, "stages": {}, "sup_abs_pos": None,
                "attained": None, "min_clearance_to_wall": None,
                "TrainSafe_bound": str(self.params.safe_pos), "TrainSafe": None,
            } if e is None else {
                "label": self._label(),
                "command_latency": e.latency.render(),
                "stages": {d.name: d.render() for d in e.stages},
                "sup_abs_pos": None if e.sup_pos is None else str(e.sup_pos),
                "attained": e.attained,
                "min_clearance_to_wall": None if e.clearance is None else str(e.clearance),
                "TrainSafe_bound": str(self.params.safe_pos),
                "TrainSafe": None if e.sup_pos is None else e.sup_pos <= self.params.safe_pos,
            },
            "invariant": {
                "label": self._label(),
                "method": None if self.proof is None else self.proof.method,
                "obligations": len({a.query for a in self.answers}),
                "z3_all_unsat": self.smt_proves("z3"),
                "cvc5_all_unsat": self.smt_proves("cvc5"),
                "solvers": self.solver_tags(),
                "not_unsat": sorted({f"{a.solver}:{a.query}:{a.status}" for a in self.answers
                                     if not a.proves}),
                "sha256": {a.query: a.sha256 for a in self.answers},
            },
            "proof": None if pr is None else {
                "label": pr.label, "method": pr.method, "quantity": pr.claim.quantity,
                "bound": str(pr.claim.bound), "strict": not pr.claim.attained,
                "properties": {k: str(v) for k, v in pr.claim.properties},
                "solvers": list(pr.claim.solver_tags())},
            "seconds": {k: f"{v / 1e9:.4f}" for k, v in self.seconds.items()},
        }
        if self.witness is not None:
            w = _witness(self.witness)
            out["witness"] = {"label": "checked" if w.ok else "failed", "source": w.source,
                              "violations": {k: list(v) for k, v in w.checks.items() if v},
                              **_run_json(self.witness)}
        c = self.campaign
        if c is not None:
            out["campaign"] = {"label": "tested", "strategy": c.strategy, "runs": c.runs,
                               "infeasible_skipped": c.infeasible, "violations": c.violations,
                               "max_abs_pos": None if c.best is None else str(c.best.max_abs_pos),
                               "infeasible_reasons": list(c.notes)}
        if self.verdict == "vacuous":
            assert self.vacuity is not None
            vc = self.vacuity.claim
            out["vacuous"] = {"conflicting_specs": list(vc.specs), "reason": vc.reason,
                              "method": self.vacuity.method, "query": vc.query.name,
                              "sha256": vc.query.sha256(),
                              "solvers": sorted({a.tag for a in vc.answers})}
        if self.gap:
            out["gap"] = dict(self.gap)
        if self.reason and self.verdict != "vacuous":
            out["reason"] = self.reason
        cx = self.counterexample
        if cx is not None:
            out["counterexample"] = {
                "label": "checked", "breaks": cx.goal, "seed": cx.seed,
                "shrink_steps": cx.steps, "shrink_replays": cx.shrink.calls,
                "search_evaluations": cx.evaluations,
                "choices": [{"kind": kind, "key": [str(k) for k in key], "time": str(t)}
                            for (kind, key), t in cx.schedule.entries],
                **_run_json(cx.run, events=True)}
        return out

    def _label(self) -> str:
        """The label of the bound: the kernel proof's (``proved``, or ``unknown`` without a
        passing witness), ``refuted`` with a counterexample, else ``not proved``."""
        if self.proof is not None:
            return self.proof.label
        return "refuted" if self.counterexample is not None else "not proved"

    def summary(self) -> str:
        """Plain-text lines for the terminal."""
        e = self.excursion
        p = self.params
        lines = [f"train: {self.verdict.upper()}  (controller timing {p.controller_timing} "
                 f"{p.controller_delay().render()}, motor policy {p.motor_policy})"]
        lab = self._label()
        if self.vacuity is not None and self.verdict == "vacuous":
            vc = self.vacuity.claim
            lines.append(f"  vacuous  the specs admit no run: {vc.reason}")
            lines.append(f"           conflicting specs: {', '.join(vc.specs)} (solvers: "
                         f"{', '.join(sorted({a.tag for a in vc.answers}))}, all unsat)")
            return "\n".join(lines)
        if e is None:
            lines.append(f"  unknown  {self.reason}")
            return "\n".join(lines)
        if e.sup_pos is not None:
            rel = "<" if not e.attained else "<="
            lines.append(f"  {lab:8} sup |posX| = {e.sup_pos} ({float(e.sup_pos):.4f} m, "
                         f"{'attained' if e.attained else 'not attained'}); train end to wall "
                         f"{'>' if not e.attained else '>='} {e.clearance} m")
            if e.sup_pos <= p.safe_pos:
                lines.append(f"  {lab:8} TrainSafe |posX| {rel} {e.sup_pos} <= {p.safe_pos}")
            else:
                lines.append(f"  TrainSafe |posX| <= {p.safe_pos} is not implied (sup "
                             f"{e.sup_pos})")
        else:
            lines.append("  reachability: the excursion is unbounded under these specs")
        if self.answers:
            z, c = self.smt_proves("z3"), self.smt_proves("cvc5")
            n = len({a.query for a in self.answers})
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
            if cp.best is None:
                lines.append(f"  tested   adversarial search: every one of {cp.infeasible} runs "
                             f"was infeasible ({cp.notes[0] if cp.notes else 'no reason'})")
            else:
                lines.append(f"  tested   adversarial search: {cp.runs} runs, {cp.violations} "
                             f"violations, max |posX| {float(cp.best.max_abs_pos):.4f}"
                             + (f", {cp.infeasible} infeasible skipped" if cp.infeasible else ""))
        if self.counterexample is not None:
            cx = self.counterexample
            c_ = cx.run
            what = (f"train end {float(-c_.clearance):.4f} m beyond the wall" if cx.goal == "wall"
                    else f"|posX| reaches {float(c_.max_abs_pos):.4f} > TrainSafe's {p.safe_pos}")
            lines.append(f"  refuted  counterexample: {c_.events} events, "
                         f"{len(cx.schedule.entries)} non-nominal choices (shrunk "
                         f"in {cx.steps} steps), {what}; passes CPS.check")
        if self.gap:
            g = self.gap
            worst = g["worst_run_max_abs_pos"]
            shown = worst if worst == "none" else f"{float(Fraction(worst)):.4f}"
            lines.append(f"  gap      proved bound {g['proved_bound']}, worst admissible run "
                         f"found |posX| = {shown} (wall at "
                         f"{g['wall_at']}, TrainSafe {g['TrainSafe_bound']}); the gap lies in "
                         f"{g['where']}")
        if self.reason and self.verdict == "unknown":
            lines.append(f"  unknown  {self.reason}")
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


def _witness(run: TrainRun) -> Witness:
    """The kernel :class:`~roscert.verify.Witness` of a run: its ``CPS.check`` plus "exercises"
    (the train moves and both alert sensors sent); poses are ``(posX, 0, 0)`` at its extremes."""
    # a moving train must exercise both alert zones; a train that never moves (initial_vel = 0)
    # has the resting run as its only behaviour, which is what the witness then shows
    moving = run.params.initial_vel != 0
    exercises = () if not moving or (set(run.sides_reached) == {"left", "right"} and
                                     run.max_pos != run.min_pos) else (
        f"the train reached the alert zones {list(run.sides_reached)}, not both",)
    zero = Fraction(0)
    return checked_witness(
        train_cps(run.params, horizon=run.horizon), run.execution,
        f"roscert.sim {run.plant} plant, checked by CPS.check", extra={"exercises": exercises},
        poses={"max posX": (run.max_pos, zero, zero), "min posX": (run.min_pos, zero, zero)})


def vacuity_queries(params: TrainParams) -> list[tuple[tuple[str, ...], str, SmtQuery]]:
    """The spec conflicts that leave the train CPS no execution, each as ``(specs, reason,
    query)``: ``query`` states the spec constraints at the instant they conflict (QF_LRA, exact),
    so ``unsat`` from the solvers is the proof that no run exists; ``specs`` names the conflicting
    specs. Empty when no conflict is known (then a failed witness is **unknown**, not vacuous).

    * ``reactionTime = 0`` with a moving train: the train reaches the alert zone, the sensor must
      send, the network deliver, the controller answer ``−speed``, the motor receive it — and
      ``SlowMotorQ`` with ``reactionTime = 0`` then needs ``velX = −speed`` from that instant on
      while ``velX = +speed`` just before: a continuous velocity (``TContR``) cannot jump.
    * the controller cannot answer in time: under one message at a time the answer to the first
      alert precedes the receive of the next, which comes less than ``maxDelay + netDelay`` after
      the first alert's send, but the controller's window starts later than that
      (``swsemantics`` with ``procTime − timingAcc >= maxDelay + netDelay``), or its window
      ``(t_r, t_r + procTime)`` lies within ``minGap`` of the receive (``eventSpacing``).
    """
    p = params
    out: list[tuple[tuple[str, ...], str, SmtQuery]] = []
    if p.initial_vel == 0:
        return out   # the train never moves: nothing is ever commanded, the resting run exists
    ctl = p.controller_delay()
    n = smt_real
    chain = (f"(declare-fun te () Real)(declare-fun s () Real)(declare-fun r () Real)"
             f"(declare-fun a () Real)(declare-fun m () Real)"
             f"(assert (= te {n((p.threshold - abs(p.initial_pos)) / p.speed)}))"
             f"(assert (< te s))(assert (< s (+ te {n(p.max_delay)})))"
             f"(assert (< s r))(assert (< r (+ s {n(p.net_delay)})))"
             f"(assert ({'<' if ctl.lo_open else '<='} (+ r {n(ctl.lo)}) a))"
             f"(assert ({'<' if ctl.hi_open else '<='} a (+ r {n(ctl.hi)})))"
             f"(assert (<= (+ r {n(p.min_gap)}) a))"
             f"(assert (< a m))(assert (< m (+ a {n(p.net_delay)})))")
    if p.reaction_time == 0:
        out.append((("SlowMotorQ (reactionTime = 0)", "TContR (velX continuous)",
                     "ProximitySensor (i)", "accDelDelay", "controller timing"),
                    "reaction time 0: the motor must switch velX from +speed to -speed at the "
                    "instant it receives the reversal, and a continuous speed cannot jump",
                    SmtQuery("vacuity:reaction_time_0", "QF_LRA",
                             chain + f"(declare-fun vb () Real)(declare-fun vm () Real)"
                             f"(assert (= vb {n(p.speed)}))(assert (= vm {n(-p.speed)}))"
                             f"(assert (= vb vm))")))
    gap_lo = max(ctl.lo, p.min_gap)
    cap = p.max_delay + p.net_delay
    if gap_lo >= cap or (ctl.hi < p.min_gap or (ctl.hi == p.min_gap and ctl.hi_open)):
        out.append((("controller timing", "eventSpacing (minGap)", "ProximitySensor (i)",
                     "accDelDelay", "one message at a time"),
                    f"the controller cannot answer the first alert before the next one must be "
                    f"received (window {ctl.render()} s after the receive, minGap {p.min_gap} s, "
                    f"next receive < {cap} s after it)",
                    SmtQuery("vacuity:controller_answer", "QF_LRA",
                             chain + f"(declare-fun s2 () Real)(declare-fun r2 () Real)"
                             f"(assert (< s s2))(assert (< s2 (+ s {n(p.max_delay)})))"
                             f"(assert (< s2 r2))(assert (< r2 (+ s2 {n(p.net_delay)})))"
                             f"(assert (< r r2))(assert (< a r2))")))
    return out


def _gap(cert: TrainCertificate, best: TrainRun | None) -> dict[str, str]:
    """What an ``unknown`` certificate leaves open: the proved bound, the worst admissible run
    found and the spec where the difference lies."""
    p, e = cert.params, cert.excursion
    assert e is not None
    cap = p.max_delay + p.net_delay
    reach = p.net_delay + p.controller_delay().hi   # first alert's send to the answer
    if e.sup_pos is None:
        where = (f"SlowMotorQ (motor policy {p.motor_policy}): the reachability has no bound "
                 f"(each alert may restart the reaction window)")
    elif reach > cap - p.min_gap:
        where = (f"the controller stage: one message at a time and eventSpacing leave the answer "
                 f"less than maxDelay + netDelay - minGap = {cap - p.min_gap} s after the alert's "
                 f"send, the proof's cap is maxDelay + netDelay = {cap} s (up to minGap·speed = "
                 f"{p.min_gap * p.speed} m)")
    else:
        where = ("the alert chain's open delay ends and the motor's reaction window (the bound "
                 "is a supremum the runs approach)")
    return {"proved_bound": "unbounded" if e.sup_pos is None else str(e.sup_pos),
            "worst_run_max_abs_pos": "none" if best is None else str(best.max_abs_pos),
            "wall_at": str(p.boundary - p.half_width), "TrainSafe_bound": str(p.safe_pos),
            "where": where}


def certify(params: TrainParams, *, campaign_runs: int = 20, seed: int = 0,
            cross_check: bool = True, shrink_budget: int = 80,
            search_budget: int = 24) -> TrainCertificate:
    """Certify the train's safety for ``params`` (see the module doc for every part).

    The verdict (design §3): **vacuous** only with a solver proof that the specs conflict
    (:func:`vacuity_queries`, every answer ``unsat``); **refuted** when the reachable set passes
    the wall or ``TrainSafe`` and the proof-driven falsifier (:func:`find_counterexample`) finds a
    run that passes ``CPS.check`` and breaks it; **proved** when the kernel proves the bound, it
    implies ``TrainSafe`` and a witness passes ``CPS.check``; else **unknown** with its gap."""
    ns: dict[str, int] = {}
    cert = TrainCertificate(params, None, seconds=ns, settings={
        "campaign_runs": campaign_runs, "seed": seed, "cross_check": cross_check,
        "shrink_budget": shrink_budget, "search_budget": search_budget})
    # vacuous: a solver proof that the specs admit no run (before anything reasons about runs)
    t0 = time.perf_counter_ns()
    for specs, reason, q in vacuity_queries(params):
        # the kernel's vacuity rule asks the solvers itself; all unsat → Proved[SpecConflict]
        cert.vacuity, answers = prove_spec_conflict(
            q, specs, reason, ("z3", "cvc5") if cross_check else ("z3",))
        cert.answers += answers
        if cert.vacuity is not None:
            cert.reason = reason
            ns["vacuity"] = time.perf_counter_ns() - t0
            return cert
    ns["vacuity"] = time.perf_counter_ns() - t0
    t0 = time.perf_counter_ns()
    exc = cert.excursion = worst_case_excursion(params.safety_model())
    ns["reachability"] = time.perf_counter_ns() - t0
    # checked: a witness that the specs admit a run (a moving, alerting one if the train moves)
    t0 = time.perf_counter_ns()
    cert.witness = witness_run(params)
    ns["witness"] = time.perf_counter_ns() - t0
    safe_implied = exc.sup_pos is not None and exc.sup_pos <= params.safe_pos
    if exc.collision_possible or not safe_implied:
        t0 = time.perf_counter_ns()
        goals: list[Goal] = ["wall", "TrainSafe"] if exc.collision_possible else ["TrainSafe"]
        for goal in goals:
            cert.counterexample = find_counterexample(params, goal=goal, seed=seed,
                                                      search_budget=search_budget,
                                                      shrink_budget=shrink_budget,
                                                      seconds=max(20.0, search_budget / 2))
            if cert.counterexample is not None:
                break
        ns["counterexample"] = time.perf_counter_ns() - t0
        if cert.counterexample is not None:
            return cert
    if not exc.collision_possible:
        assert exc.sup_pos is not None
        # proved: the kernel's SMT rule on the invariant for the exact bound; TrainSafe (|posX|
        # <= safe_pos) is part of the claim only when the bound implies it (findings item 5)
        t0 = time.perf_counter_ns()
        obligations = [q for q in TrainAutomaton(params.safety_model(), exc.sup_pos).obligations()
                       if safe_implied or not q.name.startswith("TrainSafe:")]
        outcome = prove_invariant("posX", exc.sup_pos, exc.attained, obligations,
                                  {"TrainSafe": params.safe_pos} if safe_implied else {},
                                  cross_check=("cvc5",) if cross_check else ())
        cert.answers += outcome.answers
        cert.proof = outcome.proof
        ns["smt"] = time.perf_counter_ns() - t0
        if cert.proof is not None and cert.witness is not None:
            w = _witness(cert.witness)
            if w.ok:
                cert.proof = cert.proof.with_witness(w)
    if campaign_runs:
        t0 = time.perf_counter_ns()
        cert.campaign = adversarial_search(params, campaign_runs, seed=seed)
        ns["campaign"] = time.perf_counter_ns() - t0
    if cert.verdict == "proved":
        return cert
    # the gap's worst admissible run: the campaign's, or a search of the falsifier's size
    search = cert.campaign or adversarial_search(params, search_budget, seed=seed)
    cert.gap = _gap(cert, search.best)
    if cert.proof is not None and cert.proof.label != "proved":
        cert.reason = ("the bound is proved but no witness run passed CPS.check, so the specs "
                       "are not shown satisfiable (no conflict is proved either)")
    elif not safe_implied:
        cert.reason = "the reachable set passes the limit and the falsifier found no run that does"
    else:
        cert.reason = "the kernel did not prove the bound"
    return cert


def witness_run(params: TrainParams) -> TrainRun | None:
    """The certificate's witness: a nominal :mod:`roscert.sim` run over two zone visits; under
    ``motor_policy = "spacing"`` (the motor's receives more than ``reactionTime`` apart) a run
    whose delivery delays grow from alert to alert (:class:`SpacingPlant`), since midpoint delays
    bring alerts less than ``maxDelay`` apart to the motor. ``None`` when the simulator finds no
    admissible run (an outcome, not an error)."""
    plants: list[Any] = ["nominal"]
    if params.motor_policy == "spacing":
        plants.insert(0, SpacingPlant(params))
    for plant in plants:
        try:
            run = simulate_run(params, plant, visits=2)
        except InfeasibleRun:
            continue
        if run.check().ok:
            return run
    try:
        return simulate_run(params, "nominal", visits=2)
    except InfeasibleRun:
        return None


def write_counterexample_pictures(run: TrainRun, out_dir: Path) -> list[Path]:
    """Write the run's message-sequence diagram (``train-counterexample.svg``) and its position
    plot with walls and alert zones (``train-counterexample.png``) into ``out_dir``."""
    from roscert.inputs import output_dir
    from roscert.report import (
        polyline_from_execution,
        position_time_png,
        sequence_svg,
        write_atomic,
    )

    p = run.params
    out_dir = output_dir(out_dir, "out_dir")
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
