"""KERNEL — the allow-listed SMT deciders (z3, cvc5) behind one interface (design §6, the
KeYmaera X idea: external deciders are allow-listed and their results tagged).

An obligation is an :class:`SmtQuery`: an SMT-LIB 2.6 script (declarations and assertions, no
``check-sat``) whose **unsatisfiability** is the claim, e.g. "the negated inductive step of an
invariant has no model". The script text is the common exchange format, so the very same text is
given to both solvers and can be stored in a certificate and re-run by a reader.

Review notes
------------
* Only solvers in :data:`ALLOWED_SOLVERS` can be asked. An :class:`SmtAnswer` is tagged with the
  solver's name and version (read from the solver library at run time) and the exact script it
  answered (``query_text``); it can only be made by :func:`decide` (the private ``_TOKEN`` is
  checked at construction, and no module outside the kernel may import it), so code elsewhere
  cannot forge an ``unsat``.
* ``unsat`` proves the claim (the only answer that does); ``sat`` refutes it and comes with the
  solver's model (values in SMT-LIB syntax); ``unknown`` (timeout, incompleteness — cvc5
  answers ``unknown`` for satisfiable transcendental queries, ``notes/platform.md``) is evidence
  of nothing.
* The trusted surface is the parse path (z3 ``from_string``, cvc5 ``InputParser``) and the
  status mapping below. A proof is made from answers only by the rule in ``_smt_rule.py``.
* No floats: elapsed time is kept in integer nanoseconds.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

import functools
import hashlib
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import cvc5
import z3

from roscert.errors import InputError, VerificationError

SolverName = Literal["z3", "cvc5"]
Status = Literal["unsat", "sat", "unknown"]

ALLOWED_SOLVERS: tuple[SolverName, ...] = ("z3", "cvc5")
"""The deciders whose ``unsat`` roscert accepts as a proof."""

_TOKEN = object()


@dataclass(frozen=True, slots=True)
class SmtQuery:
    """One obligation: ``name`` (for reports), ``logic`` (an SMT-LIB logic, e.g. ``QF_LRA``) and
    ``script`` (SMT-LIB 2.6 declarations and assertions, without ``set-logic``/``check-sat``).
    The claim is that the conjunction of the assertions is unsatisfiable."""

    name: str
    logic: str
    script: str

    def full_text(self) -> str:
        """The complete SMT-LIB script (with ``set-logic`` and ``check-sat``) a reader can re-run."""
        return f"(set-logic {self.logic})\n{self.script}\n(check-sat)\n"

    def sha256(self) -> str:
        """sha256 (hex) of :meth:`full_text`: what an answer and a certificate refer to."""
        return hashlib.sha256(self.full_text().encode("utf-8")).hexdigest()


@dataclass(frozen=True, slots=True)
class SmtAnswer:
    """A solver's answer to an :class:`SmtQuery`, tagged with ``solver`` and ``version``.

    ``query`` is the obligation's name and ``sha256`` the hash of the exact script answered
    (:meth:`SmtQuery.full_text`); ``model`` holds the satisfying assignment for ``sat`` (name →
    SMT-LIB value text), ``reason`` the solver's explanation for ``unknown``; ``nanoseconds`` is
    the wall time.
    """

    query: str
    solver: SolverName
    version: str
    status: Status
    nanoseconds: int
    model: tuple[tuple[str, str], ...] = ()
    reason: str = ""
    sha256: str = ""
    _token: object = None

    def __post_init__(self) -> None:
        if self._token is not _TOKEN:
            raise VerificationError("an SmtAnswer can only be produced by roscert.verify.decide",
                                    field="SmtAnswer", allowed="answers from decide()")

    @property
    def proves(self) -> bool:
        """Whether this answer establishes the query's claim (``unsat`` from an allowed solver)."""
        return self.status == "unsat" and self.solver in ALLOWED_SOLVERS

    @property
    def tag(self) -> str:
        """``"<solver> <version>"``, the tag a certificate records."""
        return f"{self.solver} {self.version}"


def smt_real(q: Fraction | int) -> str:
    """An exact rational as an SMT-LIB real term (``3.0``, ``(/ 1.0 10.0)``, ``(- 2.0)``)."""
    q = Fraction(q)
    n, d = q.numerator, q.denominator
    body = f"{abs(n)}.0" if d == 1 else f"(/ {abs(n)}.0 {d}.0)"
    return f"(- {body})" if n < 0 else body


@functools.cache
def solver_version(solver: SolverName) -> str:
    """The version string of an allow-listed solver, as its library reports it."""
    if solver == "z3":
        return str(z3.get_version_string())
    if solver == "cvc5":
        tm = cvc5.TermManager()
        raw = cvc5.Solver(tm).getVersion()
        return raw.decode() if isinstance(raw, bytes) else str(raw)
    raise InputError(f"solver {solver!r} is not allow-listed", field="solver",
                     allowed=", ".join(ALLOWED_SOLVERS))


def decide(query: SmtQuery, solver: SolverName = "z3", *, timeout_ms: int = 10_000) -> SmtAnswer:
    """Ask an allow-listed ``solver`` whether ``query``'s assertions are satisfiable.

    ``timeout_ms`` (milliseconds, > 0) bounds the solver's time; running out gives ``unknown``.
    A script the solver cannot parse raises :class:`~roscert.errors.InputError`.
    """
    if solver not in ALLOWED_SOLVERS:
        raise InputError(f"solver {solver!r} is not allow-listed", field="solver",
                         allowed=", ".join(ALLOWED_SOLVERS))
    if timeout_ms <= 0:
        raise InputError(f"timeout_ms must be > 0, got {timeout_ms}", field="timeout_ms",
                         allowed="integer > 0 (milliseconds)")
    start = time.perf_counter_ns()
    if solver == "z3":
        status, model, reason = _run_z3(query, timeout_ms)
    else:
        status, model, reason = _run_cvc5(query, timeout_ms)
    return SmtAnswer(query.name, solver, solver_version(solver), status,
                     time.perf_counter_ns() - start, model, reason, query.sha256(), _TOKEN)


def decide_all(query: SmtQuery, solvers: Sequence[SolverName] = ALLOWED_SOLVERS, *,
               timeout_ms: int = 10_000) -> list[SmtAnswer]:
    """:func:`decide` with each solver in turn (the cross-check)."""
    return [decide(query, s, timeout_ms=timeout_ms) for s in solvers]


def _run_z3(query: SmtQuery, timeout_ms: int) -> tuple[Status, tuple[tuple[str, str], ...], str]:
    s = z3.SolverFor(query.logic) if query.logic != "ALL" else z3.Solver()
    s.set("timeout", timeout_ms)
    try:
        s.from_string(query.script)
    except z3.Z3Exception as exc:
        raise InputError(f"z3 cannot parse query {query.name!r}: {exc}", field="script",
                         allowed="SMT-LIB 2.6") from exc
    r = s.check()
    if r == z3.unsat:
        return "unsat", (), ""
    if r == z3.sat:
        m = s.model()
        vals = tuple(sorted((str(d.name()), m[d].sexpr()) for d in m.decls()))
        return "sat", vals, ""
    return "unknown", (), str(s.reason_unknown())


def _run_cvc5(query: SmtQuery, timeout_ms: int
              ) -> tuple[Status, tuple[tuple[str, str], ...], str]:
    tm = cvc5.TermManager()
    s = cvc5.Solver(tm)
    s.setOption("tlimit-per", str(timeout_ms))
    s.setOption("produce-models", "true")
    sm = cvc5.SymbolManager(tm)
    parser = cvc5.InputParser(s, sm)
    parser.setStringInput(cvc5.InputLanguage.SMT_LIB_2_6,
                          f"(set-logic {query.logic})\n{query.script}", query.name)
    try:
        while True:
            cmd = parser.nextCommand()
            if cmd.isNull():
                break
            cmd.invoke(s, sm)
    except RuntimeError as exc:
        raise InputError(f"cvc5 cannot parse query {query.name!r}: {exc}", field="script",
                         allowed="SMT-LIB 2.6") from exc
    r = s.checkSat()
    if r.isUnsat():
        return "unsat", (), ""
    if r.isSat():
        vals = tuple(sorted((str(t), str(s.getValue(t))) for t in sm.getDeclaredTerms()))
        return "sat", vals, ""
    return "unknown", (), str(r.getUnknownExplanation())
