"""The CLI starts fast: building the parser (``roscert --help``, ``--version``) loads none of the
heavy libraries; they are imported by the commands that use them (start-up is measured in
``benchmarks/startup.py``)."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numpy", "dask", "distributed", "scipy", "matplotlib", "flint", "z3", "cvc5", "rospy",
         "rclpy", "cyclonedds", "roscert.verify", "roscert.sim", "roscert.ros")


def _loaded_after(code: str) -> set[str]:
    probe = (f"import sys\n{code}\n"
             f"print('LOADED:', *(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    line = next(ln for ln in out.splitlines() if ln.startswith("LOADED:"))
    return set(line.split()[1:])


def test_importing_the_cli_loads_no_heavy_library() -> None:
    assert _loaded_after("import roscert.cli") == set()


def test_building_every_command_parser_loads_no_heavy_library() -> None:
    assert _loaded_after("import roscert.cli as c; c.build_parser()") == set()


def test_version_and_help_answer_without_heavy_imports() -> None:
    for argv in (["--version"], ["--help"], ["certify", "--help"]):
        code = ("import roscert.cli as c\ntry:\n    c.main(" + repr(argv) + ")\n"
                "except SystemExit:\n    pass")
        assert _loaded_after(code) == set(), argv


def test_eval_loads_the_reals_but_not_the_verifier() -> None:
    loaded = _loaded_after("import roscert.cli as c; c.main(['eval', '1+1'])")
    assert "flint" in loaded
    assert loaded.isdisjoint({"numpy", "dask", "roscert.verify", "scipy"}), loaded
