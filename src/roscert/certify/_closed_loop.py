"""Certifying a sampled-data feedback loop (a CPS with a :class:`~roscert.cps.PeriodicSensor`):
the same verdicts as every user system (:mod:`roscert.certify._system`), from the kernel's
closed-loop rule (:func:`roscert.verify.prove_closed_loop`) instead of the open-loop tubes.

* **proved** — the property's margin from the closed-loop tube is ≥ 0 and a nominal simulation
  passes ``CPS.check`` (the witness);
* **refuted** — the margin is negative and the falsifier found a run that passes ``CPS.check``
  and breaks the property (shrunk);
* **unknown** — neither: the reason says the gap (the proved margin) or which part of the CPS the
  closed-loop rule does not model (never an error);
* **vacuous** — conflicting specs, or no execution.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from roscert.cps import DeviceAgent, Execution, validate
from roscert.errors import RoscertError, VerificationError
from roscert.loe import Loc
from roscert.physics import PiecewisePolynomial
from roscert.verify import ClosedLoopTube, Proved, Witness, closed_loop, prove_closed_loop

if TYPE_CHECKING:
    from roscert.certify._system import CertifiableSystem, Robot, SystemCertificate

Q = Fraction


def certify_closed_loop(system: CertifiableSystem, cert: SystemCertificate, *, refute: bool,
                        search_budget: int, shrink_budget: int) -> SystemCertificate:
    """Fill ``cert`` for ``system`` (module doc)."""
    from roscert.certify._system import _sample_times

    t_all = time.perf_counter()
    conflicts = [str(c) for c in validate(system.cps)]
    robots = system._robots()
    system._check_evaluable(robots)
    cert.seconds["validate"] = time.perf_counter() - t_all
    if conflicts:
        cert.label, cert.conflicts = "vacuous", conflicts
        cert.reason = "the specs admit no execution; nothing was verified"
        return cert
    t0 = time.perf_counter()
    try:
        if len(system.robots) != 1:
            raise VerificationError(f"{len(system.robots)} robots in a closed loop",
                                    field="robots", allowed="one robot (its sensor loop)")
        r = system.robots[0]
        def fails(partial: Proved[ClosedLoopTube]) -> bool:
            # the property already fails on a prefix: the rest cannot mend the proof
            return not system.property.prove({r.loc: partial}, robots).holds  # type: ignore

        proof = prove_closed_loop(closed_loop(system.cps, r.loc, r.position), stop=fails)
        pp = system.property.prove({r.loc: proof}, robots)  # type: ignore[dict-item]
    except VerificationError as exc:
        cert.label = "unknown"
        cert.reason = f"the closed-loop rule does not apply: {exc}"
        cert.seconds["prove"] = time.perf_counter() - t0
        return cert
    cert.proof = pp
    claim = proof.claim
    cert.seconds["prove"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    from roscert.sim import InfeasibleRun, simulate

    try:
        ex = simulate(system.cps, "nominal")
    except InfeasibleRun as exc:
        cert.label, cert.conflicts = "vacuous", [str(exc)]
        cert.reason = "the simulator found no execution of these specs"
        return cert
    rep = system.cps.check(ex)
    checks: dict[str, tuple[str, ...]] = {
        f"CPS.check {k}": tuple(str(x) for x in vs) for k, vs in rep.violations.items()}
    ts = [t for t in _sample_times(ex, system.sample_step, Q(1)) if claim.covered(t)]
    bad = [f"margin may be < 0 at t = {t}" for t in ts
           if system.property.margin_at(ex, robots, t)[0] < 0]
    checks["property"] = tuple(bad[:5])
    poses: dict[str, tuple[Any, Any, Any]] = {}
    path = r.position(ex.physics)
    for t in ts[::4]:
        if isinstance(path, PiecewisePolynomial):
            poses[f"t={t}"] = (path.enclose(t), Q(0), Q(0))
    w = Witness(f"roscert.sim nominal plant, checked by CPS.check; property checked at "
                f"{len(ts)} sampled instants", checks, poses, ex)
    cert.witness, cert.witness_execution = w, ex
    cert.seconds["witness"] = time.perf_counter() - t0
    span = ("for all time" if claim.horizon is None else
            f"up to the horizon t = {float(claim.horizon):g} s")
    if pp.holds:
        try:
            attached = pp.proof.with_witness(w)
        except RoscertError as exc:
            cert.label, cert.reason = "unknown", str(exc)
            return cert
        cert.label = attached.label
        cert.reason = (f"closed loop: {claim.samples} samples, at most {claim.cells} cells, "
                       f"{span}" + (f", invariant from t = {float(claim.invariant_at):g} s"
                                    if claim.invariant_at is not None else ""))
        if cert.label == "vacuous":
            cert.reason = "no witness execution passed every check"
        cert.seconds["total"] = time.perf_counter() - t_all
        return cert
    if refute:
        t0 = time.perf_counter()
        _push_to_violation(system, cert, robots, shrink_budget)
        if cert.counterexample is None:
            system._refute(cert, robots, search_budget, shrink_budget)
        cert.seconds["refute"] = time.perf_counter() - t0
    if cert.counterexample is None:
        cert.reason = (f"the closed-loop margin is only >= {float(pp.margin):.4f} m ({span}) "
                       f"and no counterexample was found: the gap is unresolved")
    cert.seconds["total"] = time.perf_counter() - t_all
    return cert


def _push_to_violation(system: CertifiableSystem, cert: SystemCertificate,
                       robots: Mapping[Loc, Robot], shrink_budget: int) -> None:
    """The adversary of design §3a aimed at the property: the robot's driven signals pushed to
    one edge of their envelope (both directions), every time choice late, then early; the first
    run that passes ``CPS.check`` and breaks the property is shrunk and kept."""
    from roscert.sim import AdversarialPlant, InfeasibleRun, Objective, Schedule, shrink

    def fails(ex: Execution) -> bool:
        return system._violation(ex, robots) is not None and system.cps.check(ex).ok

    driven: list[str] = []
    for r in system.robots:
        a = system.cps.agents[r.loc]
        if isinstance(a, DeviceAgent):
            driven += list(a.drives.values())
    for sign in (1, -1):
        for timing in (1, -1):
            def base(sign: int = sign, timing: int = timing) -> AdversarialPlant:
                return AdversarialPlant(Objective({s: sign for s in driven}, timing), seed=0)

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
            cert.counterexample = final
            cert.counterexample_at, cert.counterexample_margin = found
            cert.shrink_steps = sr.steps
            cert.label = "refuted"
            cert.reason = ""
            return
