"""Robot examples are built only from the public API (design §2, issue 11): no module under
``roscert/robots/<name>/`` and no Python example in ``docs/`` imports a private module or name of
another package (a path segment or an imported name starting with ``_``). A robot's own private
modules are its business."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import roscert

SRC = Path(roscert.__file__).resolve().parent
DOCS = SRC.parents[1] / "docs"
BLOCK = re.compile(r"^```python[^\n]*\n(.*?)^```", re.MULTILINE | re.DOTALL)


def private_imports(text: str, own: str | None) -> list[str]:
    """Imported roscert modules/names with a private part outside the package ``own``."""
    out = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] != "roscert" or (own is not None and
                                         (name + ".").startswith(own + ".")):
                continue
            if any(p.startswith("_") and p != "__version__" for p in parts[1:]):
                out.append(name)
    return out


def test_the_scan_finds_a_private_import() -> None:
    text = ("from roscert.verify._kernel._proved import Proved\nimport roscert._io\n"
            "from roscert.verify import _format\nfrom roscert.robots.pair._system import x\n"
            "from roscert.verify import Proved\nfrom roscert import __version__\n")
    assert private_imports(text, "roscert.robots.pair") == [
        "roscert.verify._kernel._proved.Proved", "roscert._io", "roscert.verify._format"]


@pytest.mark.parametrize("robot", sorted(p.name for p in (SRC / "robots").iterdir()
                                         if (p / "__init__.py").is_file()))
def test_a_robot_imports_only_public_api(robot: str) -> None:
    own = f"roscert.robots.{robot}"
    found = {str(p.relative_to(SRC)): bad for p in sorted((SRC / "robots" / robot).rglob("*.py"))
             if (bad := private_imports(p.read_text(encoding="utf-8"), own))}
    assert found == {}


def test_the_docs_examples_import_only_public_api() -> None:
    found = {}
    for doc in sorted(DOCS.glob("*.md")):
        for i, block in enumerate(BLOCK.findall(doc.read_text(encoding="utf-8"))):
            try:
                bad = private_imports(block, None)
            except SyntaxError:   # a fragment (e.g. a signature), not a runnable example
                continue
            if bad:
                found[f"{doc.name} block {i}"] = bad
    assert found == {}
