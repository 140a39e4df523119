"""KERNEL — the only place a **proved** result can be created (design §3, §6: KeYmaera X's
``Provable`` with a private constructor). TRUSTED (``docs/trusted-base.md``).

Review notes
------------
* ``_KERNEL_TOKEN`` is a private object. :class:`Proved` refuses to be constructed without it, and
  only modules of ``roscert.verify._kernel`` may import it (``tests/verify/test_kernel_token.py``
  scans the whole source tree). Python cannot make forging impossible; the rule plus the test make
  every construction site reviewable: ``grep _KERNEL_TOKEN`` lists them all.
* A :class:`Proved` is immutable. Attaching a :class:`Witness` returns a new object, made here,
  after the claim itself has checked that the witness does not contradict it (a witness outside a
  proved box means the kernel is wrong or the witness is not an execution of the same specs: both
  are reported as :class:`~roscert.errors.VerificationError`, never silently accepted).
* Non-vacuity (``spec/findings.md``): a proof about specs no execution satisfies is worthless, so
  :attr:`Proved.label` is ``"proved"`` only when a witness execution is attached whose checks all
  passed. Without one it is ``"unknown"`` (issue 12: a missing witness proves no conflict), and
  ``"vacuous"`` only for the vacuity rule's ``SpecConflict`` (``_vacuity.py``: every solver
  answered ``unsat`` to the spec constraints).
* A :class:`Witness` is made only by :func:`checked_witness`, which runs ``CPS.check`` on the
  execution itself (the caller can only *add* checks, which can only make it fail), so a witness
  cannot be written by hand: ``Witness("made up", {"nothing": ()})`` is refused.
* Forging by the ordinary means is refused (``docs/soundness-audit.md`` §4): neither class can
  be subclassed (``__init_subclass__``), and every use checks that the object was made by
  ``__init__`` with the token (private registries of issued objects), so an instance made by
  ``object.__new__`` with its slots filled in is rejected. ``copy.copy``/``deepcopy`` return the
  object itself (it is immutable).
* No transport (issue 11): neither class can be pickled (``__reduce__`` refuses), so nothing
  rebuilds a kernel result from a tuple. A Dask worker returns *data* (its sub-box and what it
  found) and the coordinator's own kernel proves the claim again
  (``roscert.robots.icreate.certify_region``).
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, Generic, Protocol, TypeVar

from roscert.errors import VerificationError

__all__ = ["Claim", "Proved", "Witness", "checked_witness"]

_KERNEL_TOKEN: object = object()


class Witness:
    """Evidence that the specs behind a proof are satisfiable: one concrete execution that passed
    ``CPS.check``. Made only by :func:`checked_witness`.

    * ``source`` — how it was produced (e.g. ``"roscert.sim nominal plant"``);
    * ``checks`` — checker name → the violations it reported (as text): every checker of
      ``CPS.check`` and the caller's extra checks; the witness counts only if all are empty;
    * ``poses`` — instant name (as in the claim, e.g. ``"mt3"``, ``"rest"``) → enclosures
      ``(x, y, θ)`` of the witness's pose then (arb balls or exact rationals; metres, radians);
    * ``execution`` — the execution itself, for reports (not inspected by the kernel).
    """

    __slots__ = ("_source", "_checks", "_poses", "_execution", "__weakref__")

    _source: str
    _checks: Mapping[str, tuple[str, ...]]
    _poses: Mapping[str, tuple[Any, Any, Any]]
    _execution: Any

    def __init_subclass__(cls, **kwargs: Any) -> None:
        raise TypeError("Witness cannot be subclassed: only checked_witness makes one")

    def __init__(self, source: str, checks: Mapping[str, Sequence[str]],
                 poses: Mapping[str, tuple[Any, Any, Any]] | None = None, execution: Any = None,
                 token: object = None) -> None:
        if token is not _KERNEL_TOKEN:
            raise VerificationError("a Witness is made only by roscert.verify.checked_witness "
                                    "(which runs CPS.check itself)", field="witness",
                                    allowed="checked_witness(cps, execution, source)")
        object.__setattr__(self, "_source", str(source))
        object.__setattr__(self, "_checks", MappingProxyType(
            {str(k): tuple(str(v) for v in vs) for k, vs in checks.items()}))
        object.__setattr__(self, "_poses", MappingProxyType(dict(poses or {})))
        object.__setattr__(self, "_execution", execution)
        _WITNESSES.add(self)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Witness is immutable")

    def _issued(self) -> bool:
        return self in _WITNESSES

    @property
    def source(self) -> str:
        return self._source if self._issued() else "<not made by checked_witness>"

    @property
    def checks(self) -> Mapping[str, tuple[str, ...]]:
        return self._checks if self._issued() else MappingProxyType({})

    @property
    def poses(self) -> Mapping[str, tuple[Any, Any, Any]]:
        return self._poses if self._issued() else MappingProxyType({})

    @property
    def execution(self) -> Any:
        return self._execution if self._issued() else None

    @property
    def ok(self) -> bool:
        """Whether the execution passed every check (and at least one check ran)."""
        return self._issued() and bool(self._checks) and not any(self._checks.values())

    def __copy__(self) -> Witness:
        return self

    def __deepcopy__(self, memo: Any) -> Witness:
        return self

    def __reduce__(self) -> Any:
        raise TypeError("a Witness is not transported between processes")

    def __repr__(self) -> str:
        return f"Witness({self.source!r}, ok={self.ok})"


def checked_witness(cps: Any, execution: Any, source: str, *,
                    extra: Mapping[str, Sequence[str]] | None = None,
                    poses: Mapping[str, tuple[Any, Any, Any]] | None = None) -> Witness:
    """A :class:`Witness`: :meth:`roscert.cps.CPS.check` of ``execution`` (run here, as
    ``CPS.check`` itself, so an overriding ``check`` cannot pass a run) plus the caller's
    ``extra`` checks (name → problems found, e.g. ``"exercises"``: the run does not reach what
    the claim is about; they can only make the witness fail), and the ``poses`` a claim compares
    with its boxes (metres, radians)."""
    from roscert.cps import CPS

    if not isinstance(cps, CPS):
        raise VerificationError(f"a witness needs a roscert.cps.CPS, not a {type(cps).__name__}",
                                field="cps", allowed="a roscert.cps.CPS")
    rep = CPS.check(cps, execution)
    checks: dict[str, tuple[str, ...]] = {
        k: tuple(str(v) for v in vs) for k, vs in rep.violations.items()}
    for name, problems in (extra or {}).items():
        if name in checks:
            raise VerificationError(f"extra check {name!r} would replace a CPS.check result",
                                    field="extra", allowed="names other than "
                                    + ", ".join(checks))
        checks[name] = tuple(str(p) for p in problems)
    return Witness(source, checks, poses, execution, _KERNEL_TOKEN)


class Claim(Protocol):
    """What a kernel proof establishes (e.g. :class:`~roscert.verify.UnicycleReach`). It must
    say which parts of a witness contradict it (empty list: none)."""

    def witness_conflicts(self, witness: Witness) -> list[str]: ...


C = TypeVar("C", bound=Claim)


class Proved(Generic[C]):
    """A claim established for **all** behaviours its specs allow, with exact rationals and
    outward-rounded arb balls (design §3, label ``proved``). Only the kernel can create one.

    ``claim`` is the statement (e.g. the reachable boxes), ``method`` names the kernel rule that
    produced it, ``witness`` is the attached non-vacuity evidence (or ``None``)."""

    __slots__ = ("_claim", "_method", "_witness", "__weakref__")

    _claim: C
    _method: str
    _witness: Witness | None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # a subclass could fill the slots in its own __init__ and pass isinstance checks
        raise TypeError("Proved cannot be subclassed: only roscert.verify's kernel makes proofs")

    def __init__(self, claim: C, method: str, token: object, witness: Witness | None = None):
        if token is not _KERNEL_TOKEN:
            raise VerificationError("a Proved result can only be created by roscert.verify's "
                                    "kernel", field="token", allowed="the kernel's private token")
        object.__setattr__(self, "_claim", claim)
        object.__setattr__(self, "_method", method)
        object.__setattr__(self, "_witness", witness)
        _ISSUED.add(self)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Proved is immutable")

    def _issued(self) -> None:
        """Refuse an object that did not come from ``__init__`` with the token."""
        if self not in _ISSUED:
            raise VerificationError("this Proved was not made by roscert.verify's kernel "
                                    "(constructed around __init__)", field="proof",
                                    allowed="a result of a kernel rule")

    @property
    def claim(self) -> C:
        self._issued()
        return self._claim

    @property
    def method(self) -> str:
        self._issued()
        return self._method

    @property
    def witness(self) -> Witness | None:
        self._issued()
        return self._witness

    @property
    def label(self) -> str:
        """``"proved"`` when a passing witness execution is attached; ``"vacuous"`` for a proof
        that the specs admit no run (``SpecConflict``); else ``"unknown"`` (the specs might admit
        no execution at all, and no conflict is proved; spec/findings.md)."""
        self._issued()
        from roscert.verify._kernel._vacuity import SpecConflict  # it imports this module

        if type(self._claim) is SpecConflict:
            return "vacuous"
        return "proved" if self._witness is not None and self._witness.ok else "unknown"

    def with_witness(self, witness: Witness) -> Proved[C]:
        """This proof with ``witness`` attached. Raises :class:`VerificationError` if the witness
        was not made by :func:`checked_witness` or contradicts the claim (e.g. its pose lies
        outside a proved box)."""
        self._issued()
        if not isinstance(witness, Witness) or witness not in _WITNESSES:
            raise VerificationError("only a witness made by checked_witness can be attached",
                                    field="witness", allowed="checked_witness(cps, execution, …)")
        conflicts = self._claim.witness_conflicts(witness)
        if conflicts:
            raise VerificationError(
                f"witness from {witness.source} contradicts the proved claim ({self._method}): "
                + "; ".join(conflicts)
                + " — either the witness is not an execution of the same specs or the kernel "
                  "is wrong", field="witness", allowed="an execution of the proved specs")
        return Proved(self._claim, self._method, _KERNEL_TOKEN, witness)

    def __reduce__(self) -> Any:
        # no pickled tuple ever becomes a kernel result (review notes: no transport)
        raise TypeError("a Proved result is not transported between processes: send the data "
                        "and let the receiving kernel prove it again")

    def __copy__(self) -> Proved[C]:
        return self

    def __deepcopy__(self, memo: Any) -> Proved[C]:
        return self

    def __repr__(self) -> str:
        if self not in _ISSUED:
            return "Proved(<not made by the kernel>)"
        return f"Proved({self._method}, label={self.label})"


_ISSUED: weakref.WeakSet[Proved[Any]] = weakref.WeakSet()
"""Every :class:`Proved` made by ``__init__`` with the token (weak: proofs still die normally)."""

_WITNESSES: weakref.WeakSet[Witness] = weakref.WeakSet()
"""Every :class:`Witness` made by :func:`checked_witness`."""
