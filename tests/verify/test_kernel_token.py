"""Only the kernel can make a Proved result (design §6, KeYmaera X's private constructor)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import roscert
from roscert.errors import VerificationError
from roscert.verify import Proved, Witness

SRC = Path(roscert.__file__).resolve().parent
KERNEL = SRC / "verify" / "_kernel"


PUBLIC = {"Claim", "Proved", "Witness", "checked_witness"}


def _offences(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    out = ["mentions _KERNEL_TOKEN"] if "_KERNEL_TOKEN" in text else []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "roscert.verify._kernel._proved"):
            out += [f"imports {a.name}" for a in node.names if a.name not in PUBLIC]
        elif isinstance(node, ast.Import):
            out += [f"imports module {a.name}" for a in node.names
                    if a.name.startswith("roscert.verify._kernel")]
        elif isinstance(node, ast.ImportFrom) and node.module == "roscert.verify._kernel":
            out += [f"imports module {a.name}" for a in node.names]
    return out


def test_nothing_outside_the_kernel_touches_the_token() -> None:
    offenders = {}
    for path in SRC.rglob("*.py"):
        if KERNEL in path.parents:
            continue
        found = _offences(path)
        if found:
            offenders[str(path.relative_to(SRC))] = found
    assert offenders == {}


def test_the_scan_detects_a_forger(tmp_path: Path) -> None:
    forger = tmp_path / "forger.py"
    forger.write_text("from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved\n")
    assert _offences(forger) == ["mentions _KERNEL_TOKEN", "imports _KERNEL_TOKEN"]


def test_the_token_is_used_in_the_kernel() -> None:
    # The scan above must be able to fail: the token does live in these files.
    users = [p.name for p in KERNEL.glob("*.py") if "_KERNEL_TOKEN" in p.read_text("utf-8")]
    assert "_proved.py" in users and "_reach.py" in users


class _Claim:
    def witness_conflicts(self, witness: Witness) -> list[str]:
        return []


def test_proved_cannot_be_forged_without_the_token() -> None:
    with pytest.raises(VerificationError, match="kernel"):
        Proved(_Claim(), "forged", object())
    with pytest.raises(VerificationError):
        Proved(_Claim(), "forged", None)
