"""The kernel's vacuity rule: vacuous only when every solver answers unsat to the spec
constraints (issue 12), with the conflicting specs named; never from a missing witness."""

from __future__ import annotations

from fractions import Fraction as F

import pytest

from roscert.errors import InputError, VerificationError
from roscert.geometry import Cart2D
from roscert.robots.icreate import DEFAULT_PARAMS, icreate_cps
from roscert.sim import simulate
from roscert.verify import (
    Proved,
    SmtQuery,
    SpecConflict,
    checked_witness,
    prove_spec_conflict,
    smt_real,
)

# the device says v(0) in [0, 0], the physics says v(0) = 1/10
CONFLICT = SmtQuery("conflict:v0", "QF_LRA",
                    f"(declare-fun v () Real)(assert (= v {smt_real(F(1, 10))}))"
                    f"(assert (<= {smt_real(0)} v))(assert (<= v {smt_real(0)}))")
# the same constraints with a band that contains 1/10: a run exists
NO_CONFLICT = SmtQuery("conflict:none", "QF_LRA",
                       f"(declare-fun v () Real)(assert (= v {smt_real(F(1, 10))}))"
                       f"(assert (<= {smt_real(F(-1, 5))} v))(assert (<= v {smt_real(F(1, 5))}))")


def test_every_solver_unsat_gives_a_vacuous_kernel_result_naming_the_specs() -> None:
    proof, answers = prove_spec_conflict(CONFLICT, ("MOTOR initial v", "physics initial v"),
                                         "they disagree at time 0")
    assert isinstance(proof, Proved) and isinstance(proof.claim, SpecConflict)
    assert proof.label == "vacuous"
    assert proof.claim.specs == ("MOTOR initial v", "physics initial v")
    assert {a.solver for a in answers} == {"z3", "cvc5"} and all(a.proves for a in answers)
    assert all(a.sha256 == CONFLICT.sha256() for a in proof.claim.answers)


def test_a_satisfiable_query_gives_no_result() -> None:
    proof, answers = prove_spec_conflict(NO_CONFLICT, ("MOTOR initial v",), "no conflict")
    assert proof is None and answers and not any(a.proves for a in answers)


def test_no_witness_can_be_attached_to_a_conflict() -> None:
    proof, _ = prove_spec_conflict(CONFLICT, ("a", "b"), "r", ("z3",))
    assert proof is not None
    cps = icreate_cps(Cart2D(F(1), F(1)), DEFAULT_PARAMS)
    w = checked_witness(cps, simulate(cps, "nominal"), "nominal run")
    with pytest.raises(VerificationError, match="do not conflict"):
        proof.with_witness(w)


def test_the_rule_needs_named_specs_and_z3() -> None:
    with pytest.raises(InputError, match="specs"):
        prove_spec_conflict(CONFLICT, (), "r")
    with pytest.raises(InputError, match="z3"):
        prove_spec_conflict(CONFLICT, ("a",), "r", ("cvc5",))
