"""Shared helpers of the benchmarks: one figure (:class:`Row`), tables as text and markdown, and
the description of the machine a run was measured on.

A benchmark module that ``benchmarks/run_all`` collects exposes a function returning
``list[Row]`` (or :class:`Table`); each row is one figure for roscert and, measured in the same
run, for the named peer. ``ratio = roscert / peer``; ``better`` says which way is good for roscert
(``"lower"`` for times and errors, ``"higher"`` for throughputs).
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from importlib import metadata
from typing import IO, Any


@dataclass
class Row:
    """One benchmark figure: roscert's value and the peer's (``None``: no peer for this figure),
    both in ``unit``."""

    figure: str
    unit: str
    roscert: float
    peer: float | None = None
    peer_name: str = ""
    better: str = "lower"
    note: str = ""

    @property
    def ratio(self) -> float | None:
        if self.peer is None:
            return None
        return self.roscert / self.peer if self.peer else float("inf")

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Row:
        return cls(**{k: data[k] for k in ("figure", "unit", "roscert", "peer", "peer_name",
                                             "better", "note") if k in data})


@dataclass
class Table:
    """A titled group of rows plus free-text notes (targets, caveats, what the peer is)."""

    title: str
    rows: list[Row] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"title": self.title, "rows": [r.to_json() for r in self.rows],
                "notes": list(self.notes)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Table:
        return cls(data["title"], [Row.from_json(r) for r in data["rows"]], list(data["notes"]))


def fmt(value: float | None) -> str:
    """A figure with 3–4 significant digits (thousands separated for large values)."""
    if value is None:
        return "—"
    if value == float("inf"):
        return "∞"
    a = abs(value)
    if a >= 1e5:
        return f"{value:,.0f}"
    if a >= 100:
        return f"{value:.0f}"
    if a >= 1:
        return f"{value:.3g}" if a < 10 else f"{value:.1f}"
    if a == 0:
        return "0"
    return f"{value:.3g}"


def markdown(table: Table, level: int = 3) -> str:
    """``table`` as a GitHub markdown section (heading, table, notes)."""
    out = [f"{'#' * level} {table.title}", ""]
    if table.rows:
        out += ["| figure | unit | roscert | peer | peer is | ratio | better |",
                "|---|---|---:|---:|---|---:|---|"]
        for r in table.rows:
            ratio = r.ratio
            out.append(f"| {r.figure}{f' ({r.note})' if r.note else ''} | {r.unit} | "
                       f"{fmt(r.roscert)} | {fmt(r.peer)} | {r.peer_name or '—'} | "
                       f"{'—' if ratio is None else f'{ratio:.3g}'} | {r.better} |")
        out.append("")
    for n in table.notes:
        out.append(n if n.startswith(("```", "    ", "|")) else f"* {n}")
    if table.notes:
        out.append("")
    return "\n".join(out)


def print_rows(rows: list[Row], out: IO[str] | None = None) -> None:
    """``rows`` as an aligned plain-text table (the benchmarks' console output)."""
    out = out if out is not None else sys.stdout
    if not rows:
        return
    w = max(len(r.figure) for r in rows)
    uw = max(len(r.unit) for r in rows)
    out.write(f"{'figure':<{w}}  {'unit':<{uw}}  {'roscert':>10}  {'peer':>10}  {'ratio':>7}  "
              f"peer is\n")
    for r in rows:
        ratio = r.ratio
        out.write(f"{r.figure:<{w}}  {r.unit:<{uw}}  {fmt(r.roscert):>10}  {fmt(r.peer):>10}  "
                  f"{'—' if ratio is None else f'{ratio:.3g}':>7}  {r.peer_name}\n")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _ram_gib() -> float | None:
    try:
        with open("/proc/meminfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) / 2**20
    except OSError:
        pass
    return None


LIBRARIES = ("roscert", "python-flint", "mpmath", "gmpy2", "numpy", "scipy", "z3-solver", "cvc5",
             "dask", "distributed", "rich", "cyclonedds", "rosbags", "mcap")


def _version_of(cmd: list[str]) -> str | None:
    if shutil.which(cmd[0]) is None:
        return None
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.strip().splitlines()[0] if out.strip() else None


def machine() -> dict[str, Any]:
    """CPU model, cores, RAM, OS, Python and the versions of the libraries the benchmarks use."""
    libs = {}
    for name in LIBRARIES:
        try:
            libs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            libs[name] = "not installed"
    ros = _version_of(["dpkg-query", "-W", "-f=${Version}", "python3-rospy"])
    ros = f"Debian python3-rospy {ros}" if ros else "not installed"
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "ram_gib": _ram_gib(),
            "os": platform.platform(), "python": sys.version.split()[0],
            "python_impl": platform.python_implementation(), "libraries": libs,
            "ros1": ros, "coqc": _version_of(["coqc", "--version"]) or "not installed"}


def machine_markdown(m: dict[str, Any]) -> str:
    ram = f"{m['ram_gib']:.1f} GiB" if m.get("ram_gib") else "unknown"
    libs = ", ".join(f"{k} {v}" for k, v in m["libraries"].items())
    return "\n".join([
        f"* CPU: {m['cpu']} — {m['cores']} logical cores; RAM {ram}",
        f"* OS: {m['os']}",
        f"* Python: {m['python_impl']} {m['python']}",
        f"* Libraries: {libs}",
        f"* ROS 1: {m['ros1']}; Coq: {m['coqc']}",
    ])
