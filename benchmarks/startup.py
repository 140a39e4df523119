"""Command start-up: ``roscert --version``, ``--help`` and ``eval 1+1`` against bare Python.

    python benchmarks/startup.py [--repeat N]

Each command runs ``N`` times as a new process, interleaved with ``python -c pass`` (the peer:
interpreter start-up on the same machine in the same run), and the medians are compared. The
target (issue 14) is at most 0.15 s over bare Python for ``--version`` and ``eval 1+1``: heavy
imports (numpy, dask, the verifier) belong to the commands that need them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _table import Row, Table, print_rows  # noqa: E402

COMMANDS: tuple[tuple[str, ...], ...] = (("--version",), ("--help",), ("eval", "1+1"))
TARGET_S = 0.15


# as an installed command starts: from cached bytecode (a PYTHONDONTWRITEBYTECODE inherited
# from the shell would time the compiler instead)
_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _once(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   stdin=subprocess.DEVNULL, env=_ENV)
    return time.perf_counter() - t0


def rows(repeat: int = 15) -> Table:
    """Median wall time of each command and of ``python -c pass``, measured interleaved."""
    bare = [sys.executable, "-c", "pass"]
    cmds = {c: [sys.executable, "-m", "roscert", *c] for c in COMMANDS}
    for argv in [bare, *cmds.values()]:  # warm the file cache and write the .pyc files
        _once(argv)
    times: dict[tuple[str, ...], list[float]] = {c: [] for c in COMMANDS}
    base: list[float] = []
    for _ in range(repeat):
        base.append(_once(bare))
        for c, argv in cmds.items():
            times[c].append(_once(argv))
    b = statistics.median(base)
    out = []
    for c in COMMANDS:
        m = statistics.median(times[c])
        over = m - b
        verdict = "within" if over <= TARGET_S else "OVER"
        out.append(Row(f"roscert {' '.join(c)}", "s", m, b, "python -c pass",
                       note=f"{over:.3f} s over bare Python ({verdict} the {TARGET_S} s target)"))
    return Table("Command start-up", out,
                 [f"Median of {repeat} interleaved runs each; every command is a new process."])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--repeat", type=int, default=15, help="runs of each command (default 15)")
    args = ap.parse_args(argv)
    table = rows(args.repeat)
    print_rows(table.rows)
    for r in table.rows:
        print(f"{r.figure}: {r.note}")
    return 0 if all(r.roscert - (r.peer or 0) <= TARGET_S for r in table.rows
                    if r.figure != "roscert --help") else 1


if __name__ == "__main__":
    sys.exit(main())
