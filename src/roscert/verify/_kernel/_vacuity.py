"""KERNEL — the vacuity rule: specs that admit no run (design §3; issue 12). TRUSTED
(``docs/trusted-base.md``).

Review notes
------------
* **vacuous** needs a proof that the specs admit no run, never the absence of a run found by a
  simulator. The caller states the spec constraints at the instant they conflict as one
  :class:`SmtQuery`; the rule asks every listed solver itself (:func:`decide_all`, so each
  answer is fresh and bound to this exact script by its sha256) and issues
  ``Proved[SpecConflict]`` only when **all** answered ``unsat`` (at least one solver, ``z3``
  among them). ``sat`` or ``unknown`` from any of them: no result.
* What the query *means* is the instantiation's (e.g. the train's ``vacuity_queries``, the
  ``smt`` of a :class:`roscert.cps.Conflict`): those encodings are reviewed with their code.
* A run contradicts the claim, so no witness can be attached (``with_witness`` refuses it: the
  encoding or a checker is wrong). The label of the result is ``vacuous``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from roscert.errors import InputError
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._smt import ALLOWED_SOLVERS, SmtAnswer, SmtQuery, SolverName, decide_all

__all__ = ["SpecConflict", "prove_spec_conflict"]


@dataclass(frozen=True)
class SpecConflict:
    """Proved: the ``specs`` (their names) admit no run together (``reason`` in plain words);
    ``query`` is the conflict as SMT-LIB, ``answers`` every solver's ``unsat`` to it."""

    specs: tuple[str, ...]
    reason: str
    query: SmtQuery
    answers: tuple[SmtAnswer, ...]

    def witness_conflicts(self, witness: Witness) -> list[str]:
        return [f"a run ({witness.source}) exists, so the specs {', '.join(self.specs)} do "
                f"not conflict: the encoding of {self.query.name!r} is wrong"]


def prove_spec_conflict(query: SmtQuery, specs: Sequence[str], reason: str,
                        solvers: Sequence[SolverName] = ALLOWED_SOLVERS, *,
                        timeout_ms: int = 10_000
                        ) -> tuple[Proved[SpecConflict] | None, tuple[SmtAnswer, ...]]:
    """The vacuity rule (module doc): the result (``None`` unless every solver answered
    ``unsat``) and every answer."""
    names = tuple(str(s) for s in specs)
    if not names or "z3" not in solvers or any(s not in ALLOWED_SOLVERS for s in solvers):
        raise InputError(f"specs {names!r}, solvers {tuple(solvers)!r}", field="specs/solvers",
                         allowed="at least one spec name; allow-listed solvers including z3")
    answers = tuple(decide_all(query, solvers, timeout_ms=timeout_ms))
    if not all(a.proves and a.sha256 == query.sha256() for a in answers):
        return None, answers
    return Proved(SpecConflict(names, str(reason), query, answers), "spec-conflict (smt unsat)",
                  _KERNEL_TOKEN), answers
