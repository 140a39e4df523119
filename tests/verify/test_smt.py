"""The allow-listed SMT deciders: unsat proves, sat refutes with a model, answers are tagged."""

import pytest

from roscert.errors import InputError, VerificationError
from roscert.verify import ALLOWED_SOLVERS, SmtAnswer, SmtQuery, decide, decide_all

TRUE_CLAIM = SmtQuery("x2<=x", "QF_NRA", "(declare-const x Real)(assert (>= x 0.0))"
                      "(assert (<= x 1.0))(assert (> (* x x) x))")
FALSE_CLAIM = SmtQuery("x<1", "QF_LRA", "(declare-const x Real)(assert (> x 1.0))"
                       "(assert (< x (/ 3.0 2.0)))")


@pytest.mark.parametrize("solver", ALLOWED_SOLVERS)
def test_unsat_proves_and_is_tagged(solver):
    a = decide(TRUE_CLAIM, solver)
    assert a.status == "unsat" and a.proves
    assert a.tag.startswith(solver + " ") and a.version
    assert a.nanoseconds > 0


@pytest.mark.parametrize("solver", ALLOWED_SOLVERS)
def test_sat_refutes_with_a_model(solver):
    a = decide(FALSE_CLAIM, solver)
    assert a.status == "sat" and not a.proves
    assert dict(a.model)["x"]


def test_cross_check_asks_every_solver():
    assert [a.solver for a in decide_all(TRUE_CLAIM)] == list(ALLOWED_SOLVERS)


def test_cvc5_transcendental_unsat():
    q = SmtQuery("sin", "ALL", "(declare-const x Real)(assert (> x 0.0))(assert (< x 1.0))"
                 "(assert (> (sin x) x))")
    assert decide(q, "cvc5").proves


def test_only_allow_listed_solvers_and_no_forged_answers():
    with pytest.raises(InputError, match="solver"):
        decide(TRUE_CLAIM, "yices")  # type: ignore[arg-type]
    with pytest.raises(VerificationError):
        SmtAnswer("q", "z3", "1", "unsat", 1)
    with pytest.raises(InputError, match="script"):
        decide(SmtQuery("bad", "QF_LRA", "(assert (> y"), "z3")
