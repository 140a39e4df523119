"""Provenance fields every certificate carries (design §3, ``docs/certificate-format.md`` §1):
what made it (``roscert_version``, ``versions``), when (``created``), and for which program,
specs and parameters (:func:`binding`: ``program_sha256``, ``specs_sha256``, ``params_sha256``).
Not part of the kernel: a wrong hash or version string misnames a certificate, it cannot make a
proved number wrong. ``roscert check-cert`` (:mod:`roscert.integrity`) re-derives them."""

from __future__ import annotations

import datetime
import functools
import hashlib
import inspect
import json
import platform
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["Bound", "binding", "files_sha256", "json_sha256", "library_versions", "module_label",
           "modules_sha256", "source_sha256", "utc_now"]


def files_sha256(paths: Sequence[str | Path], *, contents: Sequence[bytes] | None = None) -> str:
    """sha256 (hex) of the bytes of the files ``paths``, concatenated in that order: the one
    hash of program and spec sources (a certificate lists the files, in this order, beside it).
    ``contents`` — the files' bytes already read (what is hashed is then exactly what is run)."""
    h = hashlib.sha256()
    for data in contents if contents is not None else [Path(p).read_bytes() for p in paths]:
        h.update(data)
    return h.hexdigest()


def _source_file(module: ModuleType) -> str:
    path = inspect.getsourcefile(module)
    if path is None:  # a built-in or a module without Python source: nothing to name it by
        from roscert.errors import InputError

        raise InputError(f"module {module.__name__} has no Python source file", field="module",
                         allowed="a module loaded from a .py file")
    return path


def modules_sha256(modules: Sequence[ModuleType]) -> str:
    """:func:`files_sha256` of the modules' source files (in the order given)."""
    return files_sha256([_source_file(m) for m in modules])


def source_sha256(module: ModuleType) -> str:
    """sha256 (hex) of a module's source file (its bytes): the ``program_sha256`` of a
    certificate whose program lives in ``module`` alone."""
    return modules_sha256([module])


def is_roscert_module_name(name: str) -> bool:
    """Whether ``name`` is ``roscert`` or one of its modules (a certificate names those by module
    name, everything else by absolute path)."""
    return name == "roscert" or name.startswith("roscert.")


def module_label(module: ModuleType) -> str:
    """How a certificate names a source module: roscert's own by module name
    (``roscert.robots.train._program``, found again with ``importlib.util.find_spec``), any other
    (a user's file, loaded by path) by its absolute path."""
    name = module.__name__
    if is_roscert_module_name(name):
        return name
    return str(Path(_source_file(module)).resolve())


def _ordered(modules: Iterable[ModuleType]) -> list[ModuleType]:
    """Distinct modules sorted by :func:`module_label` (the hash must not depend on the order
    in which the modules were found)."""
    by_label = {module_label(m): m for m in modules}
    return [by_label[k] for k in sorted(by_label)]


def binding(program: Iterable[ModuleType], specs: Iterable[ModuleType],
            params: Mapping[str, Any]) -> dict[str, Any]:
    """The bound items of every certificate (``docs/certificate-format.md`` §1, "Binding"), the
    one way to make them:

    * ``roscert_version`` — ``roscert.__version__``;
    * ``program_modules`` / ``program_sha256`` — the modules of the program actually run (the
      handlers / controllers) and :func:`files_sha256` of their sources, in that order;
    * ``specs_modules`` / ``specs_sha256`` — likewise for the modules defining the specs the
      proof assumes (``HwAgent``, ``SwSemantics``, the network and physical models, and the
      instantiation that maps them to the kernel's input);
    * ``params`` / ``params_sha256`` — the parameters as canonical JSON (strings, rationals as
      ``"p/q"``) and :func:`json_sha256` of them.

    Each module list is sorted by :func:`module_label` and holds each module once."""
    from roscert import __version__

    prog, sp = _ordered(program), _ordered(specs)
    data = dict(params)
    return {"roscert_version": __version__,
            "program_modules": [module_label(m) for m in prog],
            "program_sha256": modules_sha256(prog),
            "specs_modules": [module_label(m) for m in sp],
            "specs_sha256": modules_sha256(sp),
            "params": data,
            "params_sha256": json_sha256(data)}


class Bound:
    """Mixin of every certificate class: the accessors of its :func:`binding` (held in the
    ``binding`` field, which the certificate's JSON spreads at top level). Holds no data of its
    own, so it changes neither a dataclass's fields nor any JSON."""

    binding: dict[str, Any]

    @property
    def program_sha256(self) -> str:
        """sha256 of the program's sources (``binding["program_sha256"]``)."""
        return str(self.binding["program_sha256"])

    @property
    def specs_sha256(self) -> str:
        """sha256 of the specs' sources (``binding["specs_sha256"]``)."""
        return str(self.binding["specs_sha256"])

    @property
    def params_sha256(self) -> str:
        """sha256 of the canonical JSON of the parameters (``binding["params_sha256"]``)."""
        return str(self.binding["params_sha256"])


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
