"""The kernel's SMT rule: every obligation unsat -> a Proved bound (unknown until a witness)."""

from __future__ import annotations

import functools
from fractions import Fraction as F
from typing import Any

import pytest

from roscert.errors import InputError, VerificationError
from roscert.verify import Proved, SmtQuery, Witness, checked_witness, prove_invariant

# |x| <= 2 is inductive for x' = x/2 from x0 = 2 (init, step, bound): three obligations
DECL = "(declare-const x Real)(declare-const x2 Real)"
OBS = [
    SmtQuery("init", "QF_LRA", "(declare-const x Real)(assert (= x 2.0))"
                               "(assert (not (<= (- 2.0) x 2.0)))"),
    SmtQuery("step", "QF_LRA", f"{DECL}(assert (<= (- 2.0) x 2.0))(assert (= x2 (/ x 2.0)))"
                               "(assert (not (<= (- 2.0) x2 2.0)))"),
    SmtQuery("bound", "QF_LRA", "(declare-const x Real)(assert (<= (- 2.0) x 2.0))"
                                "(assert (> x 3.0))"),
]


@functools.cache
def _run() -> tuple[Any, Any]:
    """A real checked execution (the iCreate's nominal run) to carry the test poses."""
    from roscert.geometry import Cart2D
    from roscert.robots.icreate import DEFAULT_PARAMS, icreate_cps
    from roscert.sim import simulate

    cps = icreate_cps(Cart2D(F(1), F(1)), DEFAULT_PARAMS)
    return cps, simulate(cps, "nominal")


def _witness(x: F, ok: bool = True) -> Witness:
    cps, ex = _run()
    return checked_witness(cps, ex, "test run", extra={"check": () if ok else ("broken",)},
                           poses={"max x": (x, F(0), F(0))})


def test_all_unsat_gives_a_kernel_proof_labelled_by_its_witness() -> None:
    out = prove_invariant("x", F(2), True, OBS, {"below 3": F(3)})
    assert isinstance(out.proof, Proved) and out.proof.label == "unknown"
    claim = out.proof.claim
    assert claim.bound == 2 and claim.properties == (("below 3", F(3)),)
    assert {a.solver for a in out.answers} == {"z3", "cvc5"} and len(out.answers) == 6
    assert len(claim.solver_tags()) == 2 and all(a.sha256 for a in out.answers)
    assert out.proof.with_witness(_witness(F(2))).label == "proved"
    assert out.proof.with_witness(_witness(F(1), ok=False)).label == "unknown"
    with pytest.raises(VerificationError, match="beyond the proved"):
        out.proof.with_witness(_witness(F(5, 2)))
    strict = prove_invariant("x", F(2), False, OBS, cross_check=()).proof
    assert strict is not None and len(strict.claim.answers) == 3
    with pytest.raises(VerificationError, match="< 2"):
        strict.with_witness(_witness(F(-2)))   # a bound that is not attained excludes it


def test_a_sat_obligation_gives_no_proof() -> None:
    wrong = SmtQuery("bound", "QF_LRA", "(declare-const x Real)(assert (<= (- 2.0) x 2.0))"
                                        "(assert (> x 1.0))")
    out = prove_invariant("x", F(1), True, [*OBS[:2], wrong])
    assert out.proof is None
    assert [a.status for a in out.answers] == ["unsat", "unsat", "sat"]
    assert all(a.solver == "z3" for a in out.answers)   # no cross-check without a proof


def test_the_rule_validates_its_inputs() -> None:
    with pytest.raises(InputError, match="obligations"):
        prove_invariant("x", F(2), True, [])
    with pytest.raises(InputError, match="unique"):
        prove_invariant("x", F(2), True, [OBS[0], OBS[0]])
    with pytest.raises(InputError, match="allow-listed"):
        prove_invariant("x", F(2), True, OBS, primary="yices")  # type: ignore[arg-type]
