"""Machine load for the timing benchmarks (``ros.py``, ``ros_dds.py``): the load average to print
beside each timing table, and optional CPU stress so a figure can be measured with the machine
saturated as well as without.

:class:`CpuStress` starts ``n`` busy-loop processes (plain ``SCHED_OTHER``, nice 0: ordinary
competing work, like the other jobs of a shared machine) and stops them by their pids. Each burner
also dies with the benchmark (Linux ``PR_SET_PDEATHSIG``) and after ``limit_s`` seconds in any
case, so none can outlive a crashed run.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
from types import TracebackType

_BURN = ("import time\n"
         "end = time.monotonic() + {limit}\n"
         "while time.monotonic() < end:\n"
         "    pass\n")


def load_text() -> str:
    """``load 2.41/2.80/3.00 (1/5/15 min), 2 cores``."""
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f}/{five:.2f}/{fifteen:.2f} (1/5/15 min), {os.cpu_count()} cores"


def _die_with_parent() -> None:  # runs in the child between fork and exec
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG


class CpuStress:
    """``with CpuStress(n):`` — ``n`` CPU-bound processes for the duration of the block
    (``n = 0``: nothing). ``limit_s`` (seconds) bounds their life if the block never ends."""

    def __init__(self, n: int, limit_s: float = 900.0) -> None:
        if n < 0:
            raise ValueError(f"stress process count must be >= 0, got {n}")
        self.n = n
        self.limit_s = limit_s
        self._procs: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> CpuStress:
        code = _BURN.format(limit=self.limit_s)
        for _ in range(self.n):
            self._procs.append(subprocess.Popen([sys.executable, "-c", code],
                                                stdin=subprocess.DEVNULL,
                                                preexec_fn=_die_with_parent))
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for p in self._procs:
            p.kill()
        for p in self._procs:
            p.wait(5)
        self._procs.clear()
