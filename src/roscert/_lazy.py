"""Names of a package loaded on first use (PEP 562), for parts whose imports are heavy (the
verifier, DDS): ``import roscert.cli`` and ``roscert --help`` stay fast."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_names(package: str, module: str, names: frozenset[str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package``: each of ``names`` comes from
    ``package.module``, imported when one of them is first used."""

    def __getattr__(name: str) -> Any:
        if name in names:
            return getattr(importlib.import_module(f"{package}.{module}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
