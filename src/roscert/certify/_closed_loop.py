"""TRUSTED (the map to the property rules) — certifying a sampled-data feedback loop (a CPS with a :class:`~roscert.cps.PeriodicSensor`):
the same pipeline and verdicts as every user system (:func:`roscert.certify.certify_system`),
with the kernel's closed-loop rule (:func:`roscert.verify.prove_closed_loop`) in place of the
open-loop schedules.

* **proved** — the closed-loop tube covers all time (the loop comes to rest, or an inductive
  invariant closes it) and the property's kernel rule holds on it, with the pipeline's own
  passing witness;
* **refuted** — a run that passes ``CPS.check`` and breaks the property (an adversary aimed at
  the property first, then the falsifier), shrunk;
* **unknown** — neither: the reason gives the gap (the margin over the covered time) or which
  part of the CPS the closed-loop rule does not model; never an error;
* **vacuous** / **tested** — as for every system.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from roscert.certify._rules import AllOf, StaysAbove, StaysBelow, _rule_proof, is_kernel_rule
from roscert.cps import CPS, DeviceAgent, Execution
from roscert.errors import VerificationError
from roscert.loe import Loc
from roscert.verify import (
    ClosedLoopTube,
    SmtQuery,
    closed_loop,
    closed_loop_sweep,
    prove_closed_loop,
    prove_spec_conflict,
)

if TYPE_CHECKING:
    from roscert.certify._rules import PropertyProof, Robot
    from roscert.certify._system import CertifiableSystem, SystemCertificate, _Refutation


def _fails_on(prop: Any, tube: ClosedLoopTube, robots: Mapping[Loc, Robot]) -> bool:
    """Whether a coordinate property already fails on a prefix of the tube (to stop early; this
    decides nothing about the certificate)."""
    if type(prop) is AllOf:
        return any(_fails_on(p, tube, robots) for p in prop.parts)
    if type(prop) not in (StaysBelow, StaysAbove):
        return False
    r = robots[prop.robot]
    ex, ey = tube.extent(r.placement)
    iv = ex if prop.axis == "x" else ey
    if type(prop) is StaysBelow:
        return bool(iv.hi + r.radius > prop.bound)
    return bool(iv.lo - r.radius < prop.bound)


def certify_closed_loop(system: CertifiableSystem, base: SystemCertificate, *, refute: bool,
                        search_budget: int, shrink_budget: int) -> SystemCertificate:
    """The pipeline for a feedback loop (module doc), from ``base`` (binding filled in)."""
    from roscert.certify._system import witness_step  # _system calls this module

    t_all = time.perf_counter()
    seconds = base.seconds
    v = system.validate()
    robots = system._robots()
    seconds["validate"] = time.perf_counter() - t_all
    if v.conflicts:   # as certify_system: vacuous only with the kernel's proof of a conflict
        results = [prove_spec_conflict(SmtQuery(f"conflict:{i}", "QF_LRA", c.smt), c.specs,
                                       c.reason)[0]
                   for i, c in enumerate(v.conflicts) if c.smt]
        proved = tuple(pr for pr in results if pr is not None)
        if proved:
            return dataclasses.replace(
                base, vacuity=proved, reason="the specs admit no execution; nothing was verified")
        return dataclasses.replace(base, reason=(
            "validation found conflicting specs but no conflict is proved: "
            + "; ".join(map(str, v.conflicts))))
    t0 = time.perf_counter()
    pp: PropertyProof | None = None
    reason = ""
    try:
        if len(system.robots) != 1:
            raise VerificationError(f"{len(system.robots)} robots in a closed loop",
                                    field="robots", allowed="one robot (its sensor loop)")
        r = system.robots[0]
        proof = prove_closed_loop(closed_loop(system.cps, r.loc, r.position),
                                  stop=lambda tube: _fails_on(system.property, tube, robots))
        claim = proof.claim
        if claim.horizon is not None:
            x, _ = claim.extent(r.placement)
            reason = (f"the closed-loop tube covers t <= {float(claim.horizon):g} s only (the "
                      f"robot may still move; position in [{float(x.lo):.5f}, "
                      f"{float(x.hi):.5f}] m until then)")
        elif is_kernel_rule(system.property):
            pp = _rule_proof(system.property, {r.loc: closed_loop_sweep(proof)}, robots)
            reason = (f"closed loop: {claim.samples} samples, at most {claim.cells} cells"
                      + (f", invariant from t = {float(claim.invariant_at):g} s"
                         if claim.invariant_at is not None else
                         f", at rest from t = {float(claim.rest_time):g} s"))
    except VerificationError as exc:
        reason = f"the closed-loop rule does not apply: {exc}"
    seconds["prove"] = time.perf_counter() - t0
    base, done = witness_step(system, base, pp, {}, robots, seconds, t_all,
                              "no witness execution passed every check", reason)
    if done:
        return base
    found: _Refutation | None = None
    runs = 0
    if refute:
        t0 = time.perf_counter()
        found, runs = _push_to_violation(system, robots, shrink_budget)
        if found is None:
            found, more, outcome = system._refute(robots, search_budget, shrink_budget)
            runs += more
            if outcome:
                reason = f"{reason}; {outcome}" if reason else outcome
        seconds["refute"] = time.perf_counter() - t0
    seconds["total"] = time.perf_counter() - t_all
    if found is not None:
        return dataclasses.replace(base, counterexample=found.execution,
                                   counterexample_at=found.at, counterexample_margin=found.margin,
                                   shrink_steps=found.steps, falsifier_runs=runs, reason="")
    if pp is not None:
        reason = (f"the closed-loop margin is only >= {float(pp.margin):.4f} m and {runs} "
                  f"falsifier runs found no violation: the gap is unresolved")
    return dataclasses.replace(base, falsifier_runs=runs, reason=reason)


def _push_to_violation(system: CertifiableSystem, robots: Mapping[Loc, Robot],
                       shrink_budget: int) -> tuple[_Refutation | None, int]:
    """The adversary of design §3a aimed at the property: the robot's driven signals pushed to
    one edge of their envelope (both directions), every time choice late, then early; the first
    run that passes ``CPS.check`` and breaks the property is shrunk. Returns it and the runs."""
    from roscert.certify._system import _Refutation
    from roscert.sim import AdversarialPlant, InfeasibleRun, Objective, Schedule, shrink

    def fails(ex: Execution) -> bool:
        # CPS.check itself, as certify_system's falsifier: an overriding check cannot refute
        return system._violation(ex, robots) is not None and CPS.check(system.cps, ex).ok

    driven: list[str] = []
    for r in system.robots:
        a = system.cps.agents[r.loc]
        if isinstance(a, DeviceAgent):
            driven += list(a.drives.values())
    runs = 0
    for sign in (1, -1):
        for timing in (1, -1):
            def base(sign: int = sign, timing: int = timing) -> AdversarialPlant:
                return AdversarialPlant(Objective({s: sign for s in driven}, timing), seed=0)

            runs += 1
            try:
                sched, ex = Schedule.of(system.cps, base(), base=base)
            except InfeasibleRun:
                continue
            if not fails(ex):
                continue
            sr = shrink(sched, fails, budget=shrink_budget)
            final = sr.execution if sr.execution is not None else ex
            found = system._violation(final, robots)
            assert found is not None
            return _Refutation(final, found[0], found[1], sr.steps), runs + sr.steps
    return None, runs
