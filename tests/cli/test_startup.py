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


def test_the_command_table_names_the_module_that_registers_each_command() -> None:
    """``roscert CMD`` builds only ``COMMANDS[CMD]``'s sub-parser: the table must match what the
    modules register, or a command would parse differently alone than in the full parser."""
    import argparse
    import importlib

    import roscert.cli as cli

    registered: dict[str, str] = {}
    for name in cli._COMMAND_MODULES:
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(name).register(sub)
        for cmd in sub.choices:
            registered[cmd] = name
    assert registered == cli.COMMANDS
    for cmd, module in cli.COMMANDS.items():
        alone = cli.build_parser(cmd)
        action = next(a for a in alone._actions if isinstance(a, argparse._SubParsersAction))
        assert cmd in action.choices  # and only what its module registers
        assert set(action.choices) == {c for c, m in registered.items() if m == module}
