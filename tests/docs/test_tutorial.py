"""docs/tutorial.md runs as written: its ``python`` blocks in order in one namespace (as one
script, with ``runpy``), its ``shell`` blocks through ``roscert.cli.main`` in the directory where
the blocks marked ``<!-- file: NAME -->`` were saved, and its ``python ros`` block as a separate
process against a real roscore."""

from __future__ import annotations

import os
import re
import runpy
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from roscert.cli import main

DOC = Path(__file__).resolve().parents[2] / "docs" / "tutorial.md"
_BLOCK = re.compile(r"(?:<!-- file: (?P<file>[\w.]+) -->\n)?```(?P<info>[^\n]*)\n(?P<body>.*?)```",
                    re.S)


def blocks() -> list[tuple[str, str | None, str]]:
    """(info string, file name or None, code) of every fenced block, in order."""
    return [(m["info"].strip(), m["file"], m["body"]) for m in _BLOCK.finditer(DOC.read_text())]


def test_the_tutorial_has_what_it_promises() -> None:
    bs = blocks()
    user = "".join(b for info, f, b in bs if f == "wall_robot.py")
    lines = [ln for ln in user.splitlines() if ln.strip()]
    assert len(lines) < 100                           # "under 100 lines of user code"
    kinds = [info for info, _, _ in bs]
    assert "shell" in kinds and "python ros" in kinds and kinds.count("python") >= 7
    # every fence is one of the kinds the tests below run: a ```sh or ```console block would
    # otherwise be shown to readers and silently never executed
    assert set(kinds) <= {"python", "shell", "python ros"}, kinds
    assert DOC.read_text().count("```") == 2 * len(bs)


def test_python_and_shell_blocks_run_in_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    files: dict[str, str] = {}
    for _, fname, body in blocks():
        if fname is not None:
            files[fname] = files.get(fname, "") + body + "\n"
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    ns: dict[str, object] = {}
    for k, (info, _, body) in enumerate(blocks()):
        if info == "python":
            # one namespace, block after block (runpy carries the globals forward)
            path = tmp_path / f"block_{k}.py"
            path.write_text(body)
            ns = runpy.run_path(str(path), init_globals=ns, run_name="tutorial")
        elif info == "shell":
            for line in body.splitlines():
                if not line.strip():
                    continue
                argv = shlex.split(line)
                assert argv[0] == "roscert"
                assert main(argv[1:]) == 0, line
    out = capsys.readouterr().out
    assert ns["cert"].label == "proved" and ns["bad"].label == "refuted"
    assert "wall-robot: PROVED" in out and '"label": "proved"' in out
    assert "nominal stops at x =" in out


def test_ros_block_runs_on_a_real_roscore(roscore: str, tmp_path: Path) -> None:
    user = "".join(b + "\n" for _, f, b in blocks() if f == "wall_robot.py")
    (tmp_path / "wall_robot.py").write_text(user)
    ros = [b for info, _, b in blocks() if info == "python ros"]
    assert len(ros) == 1
    (tmp_path / "on_ros.py").write_text(ros[0])
    env = {**os.environ, "ROS_MASTER_URI": roscore, "ROS_IP": "127.0.0.1"}
    r = subprocess.run([sys.executable, "on_ros.py"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "speeds heard: [0.2, 0.0]" in r.stdout
