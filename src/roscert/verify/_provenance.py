"""Provenance fields every certificate carries (design §3, ``docs/certificate-format.md`` §1):
what made it (``roscert_version``, ``versions``), when (``created``), and for which program and
parameters (``program_sha256``, ``params_sha256``). Not part of the kernel: a wrong hash or
version string misnames a certificate, it cannot make a proved number wrong."""

from __future__ import annotations

import datetime
import functools
import hashlib
import inspect
import json
import platform
from types import ModuleType
from typing import Any

__all__ = ["json_sha256", "library_versions", "source_sha256", "utc_now"]


def source_sha256(module: ModuleType) -> str:
    """sha256 (hex) of a module's source file (``inspect.getsource``, UTF-8): the
    ``program_sha256`` of a certificate whose program lives in ``module``."""
    return hashlib.sha256(inspect.getsource(module).encode("utf-8")).hexdigest()


def json_sha256(data: Any) -> str:
    """sha256 (hex) of the canonical JSON of ``data`` (``sort_keys``, no spaces): the
    ``params_sha256`` of a certificate whose parameters serialise to ``data``."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def library_versions() -> dict[str, str]:
    """Versions of what a certificate's numbers depend on: the arithmetic (python-flint), the
    solvers (z3, cvc5), numpy (campaigns) and Python; ``"absent"`` for one not installed."""
    from importlib import metadata

    out: dict[str, str] = {}
    for name, dist in (("python-flint", "python-flint"), ("z3", "z3-solver"), ("cvc5", "cvc5"),
                       ("numpy", "numpy")):
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    out["python"] = platform.python_version()
    return out


def utc_now() -> str:
    """The current time, UTC, ISO 8601 to the second (a certificate's ``created``)."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
