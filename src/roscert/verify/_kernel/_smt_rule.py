"""KERNEL — the SMT rule: an inductive-invariant argument whose every obligation an allow-listed
solver answered ``unsat`` becomes a :class:`~roscert.verify.Proved` bound (design §3, §6).

Review notes
------------
* The rule asks the solvers itself (:func:`decide`, the only maker of an ``SmtAnswer``), so every
  answer it counts is fresh, tagged with solver and version, and bound to the exact script by
  its sha256. The proof rests on ``primary``'s answers: every one must be ``unsat``.
* Cross-check solvers are asked the same text. ``unsat`` is recorded beside the primary's;
  ``unknown`` is evidence of nothing (recorded, harmless); ``sat`` means the solvers contradict
  each other — one of them is wrong — and the rule refuses with a
  :class:`~roscert.errors.VerificationError` instead of choosing.
* What the obligations *mean* is the instantiation's, not the rule's: the caller states the
  bound (normally the exact supremum of a reachability computation) and the obligations that
  establish ``|quantity| <= bound`` and each named property. Those encodings are trusted code
  (``docs/trusted-base.md``); this rule only certifies that every obligation was refuted.
* A witness counts only if it does not contradict the bound: ``|x| > bound``, or ``= bound`` when
  the bound is not attained, is a conflict (the witness is not a run of the same specs, or the
  argument is wrong).

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

from roscert.errors import InputError, VerificationError
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._smt import ALLOWED_SOLVERS, SmtAnswer, SmtQuery, SolverName, decide

__all__ = ["InvariantBound", "SmtOutcome", "prove_invariant"]


@dataclass(frozen=True)
class InvariantBound:
    """Proved: for every behaviour the specs allow and every time, ``|quantity| <= bound``
    (``< bound`` when not ``attained``), and every ``properties`` entry ``(name, b)`` —
    ``|quantity| <= b`` — too; established by ``obligations``, all answered ``unsat``
    (``answers``: the primary solver's first, then the cross-checks').

    Witness poses are read as ``(quantity value, ·, ·)`` (e.g. the train's ``posX`` at its
    extremes; metres)."""

    quantity: str
    bound: Fraction
    attained: bool
    properties: tuple[tuple[str, Fraction], ...]
    obligations: tuple[SmtQuery, ...]
    answers: tuple[SmtAnswer, ...]

    def solver_tags(self) -> tuple[str, ...]:
        """``"<solver> <version>"`` of every solver that answered ``unsat`` to all obligations."""
        tags = []
        for tag in dict.fromkeys(a.tag for a in self.answers):
            mine = [a for a in self.answers if a.tag == tag]
            if len(mine) == len(self.obligations) and all(a.proves for a in mine):
                tags.append(tag)
        return tuple(tags)

    def witness_conflicts(self, witness: Witness) -> list[str]:
        out = []
        for name, pose in witness.poses.items():
            x = Fraction(pose[0])
            if abs(x) > self.bound or (abs(x) == self.bound and not self.attained):
                out.append(f"{name}: |{self.quantity}| = {abs(x)} beyond the proved "
                           f"{'<=' if self.attained else '<'} {self.bound}")
        return out


@dataclass(frozen=True)
class SmtOutcome:
    """What :func:`prove_invariant` got: the ``proof`` (``None`` unless the primary solver
    answered ``unsat`` to every obligation) and every ``answers`` given."""

    proof: Proved[InvariantBound] | None
    answers: tuple[SmtAnswer, ...]


def prove_invariant(quantity: str, bound: Fraction, attained: bool,
                    obligations: Sequence[SmtQuery],
                    properties: Mapping[str, Fraction] | None = None, *,
                    primary: SolverName = "z3", cross_check: Sequence[SolverName] = ("cvc5",),
                    timeout_ms: int = 10_000) -> SmtOutcome:
    """The SMT rule (module doc): ask ``primary`` (and each ``cross_check`` solver) every
    obligation; all ``unsat`` by ``primary`` gives a :class:`Proved` :class:`InvariantBound`
    (label ``unknown`` until a passing witness is attached). Raises :class:`VerificationError` when a
    cross-check answers ``sat`` where ``primary`` answered ``unsat``."""
    obs = tuple(obligations)
    if not obs:
        raise InputError("an invariant argument needs obligations", field="obligations",
                         allowed="a non-empty sequence of SmtQuery")
    names = [q.name for q in obs]
    if len(set(names)) != len(names):
        raise InputError("obligation names must be unique", field="obligations",
                         allowed="distinct SmtQuery names")
    for s in (primary, *cross_check):
        if s not in ALLOWED_SOLVERS:
            raise InputError(f"solver {s!r} is not allow-listed", field="solver",
                             allowed=", ".join(ALLOWED_SOLVERS))
    first = [decide(q, primary, timeout_ms=timeout_ms) for q in obs]
    answers = list(first)
    if not all(a.proves and a.sha256 == q.sha256() for a, q in zip(first, obs, strict=True)):
        return SmtOutcome(None, tuple(answers))
    for s in cross_check:
        for q in obs:
            a = decide(q, s, timeout_ms=timeout_ms)
            if a.status == "sat":
                raise VerificationError(
                    f"{a.tag} finds a model of {q.name!r}, which {first[0].tag} answered unsat: "
                    f"the solvers contradict each other", field=q.name,
                    allowed="no sat answer to an obligation another solver refuted")
            answers.append(a)
    claim = InvariantBound(quantity, Fraction(bound), attained,
                           tuple((k, Fraction(v)) for k, v in (properties or {}).items()), obs,
                           tuple(answers))
    return SmtOutcome(Proved(claim, f"smt inductive invariant ({len(obs)} obligations, "
                                    f"{first[0].tag})", _KERNEL_TOKEN), tuple(answers))
