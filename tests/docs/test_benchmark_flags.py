"""Every flag that ``benchmarks/run_all`` passes, and every flag the docs show on a
``benchmarks/<name>.py`` command line, is one that benchmark accepts (``run_all --quick`` once
failed because ``faults.py`` rejected ``--quick``)."""

from __future__ import annotations

import importlib.machinery
import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def _run_all() -> ModuleType:
    loader = importlib.machinery.SourceFileLoader("run_all", str(ROOT / "benchmarks" / "run_all"))
    spec = importlib.util.spec_from_loader("run_all", loader)
    assert spec is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["run_all"] = mod
    loader.exec_module(mod)
    return mod


def test_run_all_passes_only_flags_each_benchmark_accepts() -> None:
    run_all = _run_all()
    for bench in run_all.BENCHES:
        for quick in (False, True):
            assert run_all.unknown_flags(bench, quick) == [], (bench.module, quick)


def test_flags_shown_in_the_docs_are_accepted() -> None:
    run_all = _run_all()
    shown: dict[str, set[str]] = {}
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for m in re.finditer(r"benchmarks/(\w+)\.py((?: +--?[\w-]+(?: +[\w./]+)?)*)",
                             doc.read_text()):
            shown.setdefault(m[1], set()).update(re.findall(r"(--[\w-]+)", m[2]))
    assert shown, "the docs name no benchmark command line"
    for module, flags in shown.items():
        assert (ROOT / "benchmarks" / f"{module}.py").exists(), module
        if flags:
            missing = flags - run_all.accepted_flags(module)
            assert not missing, (module, missing)
