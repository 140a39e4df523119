"""KERNEL — the only place a **proved** result can be created (design §3, §6: KeYmaera X's
``Provable`` with a private constructor).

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
  passed, and ``"vacuous"`` otherwise.
* Forging by the ordinary means is refused (``docs/soundness-audit.md`` §4): ``Proved`` cannot
  be subclassed (``__init_subclass__``), and every accessor checks that the object was made by
  ``__init__`` with the token (a private registry of issued results), so an instance made by
  ``object.__new__`` with its slots filled in is rejected on first use. ``copy.copy`` /
  ``deepcopy`` go through ``__reduce__`` and give a valid copy of the same claim.
* Transport (``__reduce__``): a :class:`Proved` made by this kernel in a worker process of the
  same run (``roscert.distributed``: Dask workers import this same package) is rebuilt here on
  arrival by :func:`_restore` — the one construction site besides the rules themselves.
  Deserialising is only ever done by Dask on results of roscert's own tasks.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar

from roscert.errors import VerificationError

__all__ = ["Claim", "Proved", "Witness"]

_KERNEL_TOKEN: object = object()


@dataclass(frozen=True)
class Witness:
    """Evidence that the specs behind a proof are satisfiable: one concrete execution.

    * ``source`` — how it was produced (e.g. ``"roscert.sim nominal plant"``);
    * ``checks`` — checker name → the violations it reported (as text); the witness counts only
      if there is at least one checker and every list is empty (``CPS.check`` passed);
    * ``poses`` — instant name (as in the claim, e.g. ``"mt3"``, ``"rest"``) → enclosures
      ``(x, y, θ)`` of the witness's pose then (arb balls or exact rationals; metres, radians);
    * ``execution`` — the execution itself, for reports (not inspected by the kernel).
    """

    source: str
    checks: Mapping[str, tuple[str, ...]]
    poses: Mapping[str, tuple[Any, Any, Any]] = field(default_factory=dict)
    execution: Any = None

    @property
    def ok(self) -> bool:
        """Whether the execution passed every check (and at least one check ran)."""
        return bool(self.checks) and not any(self.checks.values())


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
        """``"proved"`` when a passing witness execution is attached, else ``"vacuous"``
        (the specs might admit no execution at all; spec/findings.md)."""
        self._issued()
        return "proved" if self._witness is not None and self._witness.ok else "vacuous"

    def with_witness(self, witness: Witness) -> Proved[C]:
        """This proof with ``witness`` attached. Raises :class:`VerificationError` if the witness
        contradicts the claim (e.g. its pose lies outside a proved box)."""
        self._issued()
        conflicts = self._claim.witness_conflicts(witness)
        if conflicts:
            raise VerificationError(
                f"witness from {witness.source} contradicts the proved claim ({self._method}): "
                + "; ".join(conflicts)
                + " — either the witness is not an execution of the same specs or the kernel "
                  "is wrong", field="witness", allowed="an execution of the proved specs")
        return Proved(self._claim, self._method, _KERNEL_TOKEN, witness)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # immutable slots defeat the default protocol; see the transport note above
        self._issued()
        return (_restore, (self._claim, self._method, self._witness))

    def __repr__(self) -> str:
        if self not in _ISSUED:
            return "Proved(<not made by the kernel>)"
        return f"Proved({self._method}, label={self.label})"


_ISSUED: weakref.WeakSet[Proved[Any]] = weakref.WeakSet()
"""Every :class:`Proved` made by ``__init__`` with the token (weak: proofs still die normally)."""


def _restore(claim: Any, method: str, witness: Witness | None) -> Proved[Any]:
    """A kernel result arriving from a worker process of this run (see the review notes)."""
    return Proved(claim, method, _KERNEL_TOKEN, witness)
