"""Every code block of the README and of ``docs/*.md`` runs as written (``docs/tutorial.md`` has
its own runner, ``test_tutorial.py``).

A fenced block is one of: ``sh``/``shell`` (run with bash, line by line, in a fresh directory),
``python`` (run with this Python in that directory), or ``text``/``json`` (output and data,
shown, not run). A ``shell ros2`` block runs with the ROS 2 venv first on ``PATH``
(``ROSCERT_ROS2_PYTHON``, set by scripts/test: ROS 2's wheels shadow ROS 1's packages). A line whose comment says ``exit N`` must exit with N (``exit 0, or 1 if …``: either,
for a live run whose monitor may void the certificate on a loaded machine); every other line
must exit 0. ROS lines run against their own real ``roscore`` (the block starts it; the port is
swapped for a free one so parallel runs cannot collide).

The few lines that are not run are listed in :data:`NOT_RUN` with the reason, and
:data:`INSTEAD` lists the one line run in a shorter form.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md")
                                    if p.name != "tutorial.md")]
RUN = {"sh", "shell", "python"}
SHOWN = {"text", "json"}
_FENCE = re.compile(r"^```(?P<info>[^\n]*)\n(?P<body>.*?)^```$", re.S | re.M)

NOT_RUN: dict[str, str] = {
    "./scripts/test": "it is the command that runs this test",
    "benchmarks/run_all": "minutes long; its flags are checked by test_benchmark_flags.py",
    "python benchmarks/icreate.py": "a benchmark (benchmarks/, not a test); flags checked",
    "pytest -q": "these tests are part of the suite that runs this one",
}
"""Line prefix -> why a line starting with it is not run here."""

INSTEAD: dict[str, str] = {
    "pip install . && roscert demo": "roscert demo",  # the test command installed roscert
}
"""Lines run in another form: the package under test is already installed."""


def fenced(path: Path) -> list[tuple[str, str]]:
    """(info string, body) of every fenced block of ``path``."""
    return [(m["info"].strip(), m["body"]) for m in _FENCE.finditer(path.read_text())]


def _commands(body: str) -> list[str]:
    """The block's logical lines (backslash continuations joined), blank lines dropped."""
    out: list[str] = []
    for ln in body.replace("\\\n", " ").splitlines():
        if ln.strip():
            out.append(ln)
    return out


def _expected_exits(line: str) -> list[int]:
    """The exit codes a line's comment allows (``exit 1``; ``exit 0, or 1 if …``); else 0."""
    m = re.search(r"#.*?\bexit (\d+)((?:,? or \d+)*)", line)
    return [int(m[1]), *map(int, re.findall(r"\d+", m[2]))] if m else [0]


def _script(body: str, port: int) -> str:
    """A bash script that runs each line and fails naming the first line with the wrong exit."""
    lines = []
    for i, cmd in enumerate(_commands(body), 1):
        cmd = INSTEAD.get(cmd.split("  #")[0].strip(), cmd)
        if any(cmd.lstrip().startswith(p) for p in NOT_RUN):
            continue
        cmd = cmd.replace("11311", str(port))
        if cmd.rstrip().endswith("&") or re.search(r"&\s+export ", cmd):
            lines.append(cmd)  # a background job: started, waited for by the block itself
            continue
        want = _expected_exits(cmd)
        said = shlex.quote(f"doc line {i} (wanted exit {want}): {cmd[:70]}")
        ok = " || ".join(f"[ $rc -eq {w} ]" for w in want)
        lines.append(f"{cmd}\nrc=$?; if ! {{ {ok}; }}; then echo {said} exited $rc >&2; "
                     f"kill $(jobs -p) 2>/dev/null; exit 1; fi")
    return "\n".join(lines) + "\n"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _workdir(tmp_path: Path) -> Path:
    """A fresh directory with the repository's benchmarks, tests and a copy of docs/ (commands
    that rewrite a doc rewrite the copy)."""
    for name in ("benchmarks", "tests", "scripts"):
        (tmp_path / name).symlink_to(ROOT / name)
    shutil.copytree(ROOT / "docs", tmp_path / "docs")
    return tmp_path


def _env(tmp_path: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["ROS_HOME"] = str(tmp_path / "ros_home")
    env["MPLBACKEND"] = "Agg"
    env.pop("ROS_MASTER_URI", None)  # the block starts its own master where it needs one
    return env


def _ros2_env(env: dict[str, str], tmp_path: Path) -> dict[str, str]:
    """``env`` with the ROS 2 venv's commands first, this tree's roscert, a graph of its own."""
    exe = os.environ.get("ROSCERT_ROS2_PYTHON") or str(ROOT / ".venv-ros2" / "bin" / "python")
    if not Path(exe).exists():
        pytest.fail(f"no ROS 2 Python at {exe}: run scripts/test or set ROSCERT_ROS2_PYTHON")
    out = dict(env, PATH=f"{Path(exe).parent}{os.pathsep}{env['PATH']}",
               PYTHONPATH=str(ROOT / "src"), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=str(200 + os.getpid() % 30), ROS_LOG_DIR=str(tmp_path / "roslog"))
    return out


def test_every_block_is_run_or_marked_as_output() -> None:
    for doc in [*DOCS, ROOT / "docs" / "tutorial.md"]:
        text = doc.read_text()
        blocks = fenced(doc)
        assert text.count("\n```") + text.startswith("```") == 2 * len(blocks), doc.name
        for info, _ in blocks:
            assert info.split()[0] if info else "", f"{doc.name}: a block without a kind"
            assert info.split()[0] in RUN | SHOWN, (doc.name, info)
        # a command indented as a code block would be shown and never run
        bad = [ln for ln in text.splitlines() if re.match(r"    (roscert|rostopic|python) ", ln)]
        assert not bad, (doc.name, bad)


RUNNABLE = [d for d in DOCS if any(i.split()[0] in RUN for i, _ in fenced(d) if i)]


@pytest.mark.slow
@pytest.mark.parametrize("doc", RUNNABLE, ids=[d.name for d in RUNNABLE])
def test_the_blocks_of_each_doc_run_as_written(doc: Path, tmp_path: Path) -> None:
    work = _workdir(tmp_path)
    env = _env(tmp_path)
    for n, (info, body) in enumerate(fenced(doc), 1):
        kind = info.split()[0] if info else ""
        if kind == "python":
            r = subprocess.run([sys.executable, "-c", body], cwd=work, env=env,
                               capture_output=True, text=True, timeout=300)
        elif kind in ("sh", "shell"):
            block_env = _ros2_env(env, tmp_path) if info.split()[1:] == ["ros2"] else env
            r = subprocess.run(["bash", "-c", _script(body, _free_port())], cwd=work,
                               env=block_env, capture_output=True, text=True, timeout=300,
                               stdin=subprocess.DEVNULL)
        else:
            continue
        assert r.returncode == 0, (f"{doc.name} block {n} ({kind}) failed:\n"
                                   f"{r.stderr[-3000:]}\n{r.stdout[-2000:]}")


def test_the_experiments_page_regenerates_as_committed(tmp_path: Path) -> None:
    """docs/experiments.md's own command rewrites its generated block: to the same bytes."""
    work = _workdir(tmp_path)
    subprocess.run([sys.executable, "-c", "from roscert.robots.icreate import "
                    "write_experiments_doc; write_experiments_doc('docs/experiments.md')"],
                   cwd=work, env=_env(tmp_path), check=True, timeout=600)
    assert (work / "docs" / "experiments.md").read_text() == (
        ROOT / "docs" / "experiments.md").read_text()
