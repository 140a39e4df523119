"""The train certificate (design §3): **proved** (a kernel proof with a witness), **checked** (the
witness run), **tested** (an adversarial search), **refuted** (a shrunk counterexample), or
**vacuous** (a proof but no witness).

* proved: the kernel's SMT rule (:func:`roscert.verify.prove_invariant`) over the obligations of
  :class:`roscert.verify.TrainAutomaton` for the exact bound of
  :func:`roscert.verify.worst_case_excursion` (the supremum of ``|posX|`` over all behaviours the
  specs allow) — every obligation ``unsat`` by z3, cross-checked by cvc5; the result is a
  :class:`roscert.verify.Proved` ``InvariantBound`` (``|posX| < sup``, and ``TrainSafe``).
* checked: a nominal :mod:`roscert.sim` run that passes ``CPS.check`` and in which the train
  moves and reaches both alert zones, attached to the proof as its :class:`~roscert.verify.Witness`
  (without one the proof's label is ``vacuous``, findings "lesson").
* tested: ``campaign_runs`` simulations of :func:`roscert.sim.search_extreme`, each checked.
* refuted: when the exact reachable set touches a wall, a run that passes ``CPS.check`` and
  collides, shrunk by :func:`roscert.sim.shrink`.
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
    SearchCampaign,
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
    TrainAutomaton,
    Witness,
    binding,
    checked_witness,
    json_sha256,
    library_versions,
    prove_invariant,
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
    claim), ``vacuous`` (a proof but no witness), ``refuted`` (a checked counterexample),
    ``unknown`` (neither); ``excursion`` — the exact reachability
    computation; ``proof`` — the kernel's result (``None`` if the SMT rule refused);
    ``answers`` — every solver answer (tagged); ``witness`` — the witness run;
    ``campaign``/``counterexample`` — the tested / refuting runs; ``seconds`` — phase →
    nanoseconds; ``settings`` — the arguments of :func:`certify` that shape the result
    (``campaign_runs``, ``seed``, ``cross_check``, ``shrink_budget``: what ``roscert check-cert``
    re-runs with); ``binding`` — :func:`roscert.verify.binding` of the program, the specs
    (:data:`SPEC_MODULES`) and the parameters."""

    params: TrainParams
    excursion: Excursion
    proof: Proved[InvariantBound] | None = None
    answers: tuple[SmtAnswer, ...] = ()
    witness: TrainRun | None = None
    campaign: SearchCampaign | None = None
    counterexample: Counterexample | None = None
    seconds: dict[str, int] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    binding: dict[str, Any] = field(default_factory=dict)
    created: str = field(default_factory=utc_now)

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
        """The label, computed from the kernel result (design §3): ``refuted`` with a checked
        counterexample; the proof's ``proved``/``vacuous`` when ``TrainSafe`` is part of the
        kernel's claim (else ``unknown``); ``unknown`` without a proof."""
        if self.counterexample is not None:
            return "refuted"
        if self.proof is None:
            return "unknown"
        if self.proof.label == "vacuous":
            return "vacuous"
        safe = dict(self.proof.claim.properties).get("TrainSafe")
        return "proved" if safe is not None and safe <= self.params.safe_pos else "unknown"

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
                "motor_policy": self.params.motor_policy,
                "network": f"0 < delta < {self.params.net_delay}",
            },
            "reachability": {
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

    def _label(self) -> str:
        """The label of the bound: the kernel proof's (``proved``/``vacuous``), ``refuted`` with a
        counterexample, else ``not proved``."""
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


def _witness(run: TrainRun) -> Witness:
    """The kernel :class:`~roscert.verify.Witness` of a run: its ``CPS.check`` plus "exercises"
    (the train moves and both alert sensors sent); poses are ``(posX, 0, 0)`` at its extremes."""
    exercises = () if set(run.sides_reached) == {"left", "right"} and \
        run.max_pos != run.min_pos else (
        f"the train reached the alert zones {list(run.sides_reached)}, not both",)
    zero = Fraction(0)
    return checked_witness(
        train_cps(run.params, horizon=run.horizon), run.execution,
        f"roscert.sim {run.plant} plant, checked by CPS.check", extra={"exercises": exercises},
        poses={"max posX": (run.max_pos, zero, zero), "min posX": (run.min_pos, zero, zero)})


def certify(params: TrainParams, *, campaign_runs: int = 20, seed: int = 0,
            cross_check: bool = True, shrink_budget: int = 80) -> TrainCertificate:
    """Certify the train's safety for ``params`` (see the module doc for every part)."""
    ns: dict[str, int] = {}
    t0 = time.perf_counter_ns()
    model = params.safety_model()
    exc = worst_case_excursion(model)
    ns["reachability"] = time.perf_counter_ns() - t0
    cert = TrainCertificate(params, exc, seconds=ns, settings={
        "campaign_runs": campaign_runs, "seed": seed, "cross_check": cross_check,
        "shrink_budget": shrink_budget})
    # checked: a witness that the specs admit a moving, alerting train
    t0 = time.perf_counter_ns()
    try:
        cert.witness = simulate_run(params, "nominal", visits=2)
    except InfeasibleRun:
        cert.witness = None
    ns["witness"] = time.perf_counter_ns() - t0
    if exc.collision_possible:
        t0 = time.perf_counter_ns()
        cert.counterexample = find_counterexample(params, shrink_budget=shrink_budget, seed=seed)
        ns["counterexample"] = time.perf_counter_ns() - t0
        return cert
    assert exc.sup_pos is not None
    # proved: the kernel's SMT rule on the invariant for the exact bound; TrainSafe (|posX| <=
    # safe_pos) is part of the claim only when the bound implies it (findings item 5)
    t0 = time.perf_counter_ns()
    safe = exc.sup_pos <= params.safe_pos
    obligations = [q for q in TrainAutomaton(model, exc.sup_pos).obligations()
                   if safe or not q.name.startswith("TrainSafe:")]
    outcome = prove_invariant("posX", exc.sup_pos, exc.attained, obligations,
                              {"TrainSafe": params.safe_pos} if safe else {},
                              cross_check=("cvc5",) if cross_check else ())
    cert.answers = outcome.answers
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
    return cert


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
