"""Certify a user's own CPS: :class:`CertifiableSystem` (a CPS, its :class:`Robot` s, a
:class:`Property`), validated eagerly, then proved over all time by the kernel's property rules
(:class:`StaysBelow`, :class:`StaysAbove`, :class:`KeepApart`, :class:`RestsWithin`,
:class:`AllOf` of them), witnessed
by a checked simulation, or refuted by a shrunk counterexample; a property of your own class is
tested or refuted, never proved (:func:`certify_system` → :class:`SystemCertificate`, whose
label is computed; :func:`write_pictures`). ``roscert certify FILE.py:NAME`` runs
:func:`certify_system` on the named system (``docs/tutorial.md``)."""

from roscert.certify._rules import (
    AllOf,
    KeepApart,
    Property,
    PropertyProof,
    RestsWithin,
    Robot,
    StaysAbove,
    StaysBelow,
    is_kernel_rule,
    prove_property,
)
from roscert.certify._system import (
    SCHEMA,
    CertifiableSystem,
    SystemCertificate,
    Validation,
    certify_system,
    write_pictures,
)

__all__ = [
    "SCHEMA",
    "AllOf",
    "CertifiableSystem",
    "KeepApart",
    "Property",
    "PropertyProof",
    "RestsWithin",
    "Robot",
    "StaysAbove",
    "StaysBelow",
    "SystemCertificate",
    "Validation",
    "certify_system",
    "is_kernel_rule",
    "prove_property",
    "write_pictures",
]
