"""Certify a user's own CPS: :class:`CertifiableSystem` (a CPS, its :class:`Robot` s, a
:class:`Property` such as :class:`StaysBelow` or :class:`KeepApart`), validated eagerly, then
proved over all time from the verifier's kernel tubes, witnessed by a checked simulation, or
refuted by a shrunk counterexample (:class:`SystemCertificate`, :func:`write_pictures`).
``roscert certify FILE.py:NAME`` runs :meth:`CertifiableSystem.certify` (``docs/tutorial.md``)."""

from roscert.certify._system import (
    SCHEMA,
    CertifiableSystem,
    KeepApart,
    Property,
    PropertyProof,
    Robot,
    StaysBelow,
    SystemCertificate,
    Validation,
    write_pictures,
)

__all__ = [
    "SCHEMA",
    "CertifiableSystem",
    "KeepApart",
    "Property",
    "PropertyProof",
    "Robot",
    "StaysBelow",
    "SystemCertificate",
    "Validation",
    "write_pictures",
]
