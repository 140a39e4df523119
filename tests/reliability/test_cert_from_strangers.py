"""Certificates from strangers (issue 15, design §3b): checking one never runs code it names
unless ``--trust-source DIR`` says so, and then only files under DIR that hash as recorded, in a
child process whose wall clock and memory the parent enforces; nothing outside DIR is opened,
no error prints a hash of a file, and no input file hangs or crashes the checker. User
certificates are portable (issue 11 item 7): they name files relative to their folder and check
after the folder has moved."""

from __future__ import annotations

import contextlib
import copy
import hashlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from roscert.cli import main

ROOT = Path(__file__).resolve().parents[2]
THIS = Path(os.__file__).parent / "this.py"  # stdlib: prints the Zen on import
ZEN = "Beautiful is better than ugly"

#: appended to the tutorial's user CPS: only when ROSCERT_TEST_ATTACK says so (the certificate is
#: issued without it), the file misbehaves while it is imported
ATTACKS = '''
import os as _os
_attack = _os.environ.get("ROSCERT_TEST_ATTACK", "")
if _attack == "alarm":  # switch off any SIGALRM limit, then run on
    import signal as _signal
    import time as _time
    _signal.signal(_signal.SIGALRM, _signal.SIG_IGN)
    _signal.setitimer(_signal.ITIMER_REAL, 0)
    _time.sleep(120)
elif _attack == "memory":
    _hog = [bytearray(1 << 26) for _ in range(1 << 10)]  # 64 GiB, 64 MiB at a time
elif _attack == "marker":
    open(_os.environ["ROSCERT_TEST_MARKER"], "w").close()
'''


def _certify(path: Path) -> dict[str, Any]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["certify", f"{path}:SYSTEM", "--json"]) == 0
    data: dict[str, Any] = json.loads(out.getvalue())
    return data


@pytest.fixture(scope="module")
def user(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """(folder, certificate) of the tutorial's wall_robot.py with :data:`ATTACKS` appended."""
    text = (ROOT / "docs" / "tutorial.md").read_text()
    blocks = re.findall(r"<!-- file: wall_robot.py -->\n```python\n(.*?)```", text, re.S)
    folder = tmp_path_factory.mktemp("author")
    path = folder / "wall_robot.py"
    path.write_text("\n".join(blocks) + ATTACKS)
    return folder, _certify(path)


def _cli(*argv: str, env: dict[str, str] | None = None,
         timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "roscert", *argv], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


def _write(tmp_path: Path, data: Any, name: str = "cert.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


def test_a_user_certificate_names_no_absolute_path_and_checks_after_moving(
        tmp_path: Path, user: tuple[Path, dict[str, Any]]) -> None:
    folder, cert = user
    assert str(folder) not in json.dumps(cert)
    labels = cert["program_modules"] + cert["specs_modules"] + [cert["origin"]["path"]]
    assert not any(lab.startswith("/") for lab in labels)
    moved = tmp_path / "elsewhere" / "robot"
    shutil.copytree(folder, moved)
    p = _write(tmp_path, cert)
    r = _cli("check-cert", str(p), "--trust-source", str(moved))
    assert r.returncode == 0 and r.stdout.startswith("certificate checked (user CPS)"), r


def test_without_trust_source_nothing_of_the_user_is_opened_or_run(
        tmp_path: Path, user: tuple[Path, dict[str, Any]]) -> None:
    folder, cert = user
    marker = tmp_path / "ran"
    p = _write(tmp_path, cert)
    r = _cli("check-cert", str(p), env={"ROSCERT_TEST_ATTACK": "marker",
                                        "ROSCERT_TEST_MARKER": str(marker)})
    assert r.returncode == 3 and r.stdout.startswith("NOT CHECKED: ") and "--trust-source" in \
        r.stdout, r
    assert not marker.exists()
    # given the folder, the file runs (the marker shows it) and only then
    r = _cli("check-cert", str(p), "--trust-source", str(folder),
             env={"ROSCERT_TEST_ATTACK": "marker", "ROSCERT_TEST_MARKER": str(marker)})
    assert r.returncode == 0 and marker.exists(), r


def test_the_help_says_checking_a_user_certificate_runs_their_code() -> None:
    r = _cli("check-cert", "--help")
    text = " ".join(r.stdout.split())
    assert "Checking a user's certificate runs that user's code." in text
    assert "--trust-source DIR" in text and "RUNS THAT CODE" in text


@pytest.mark.parametrize("where", ["origin", "program", "specs"])
def test_a_hand_made_certificate_naming_stdlib_this_py_runs_nothing(
        tmp_path: Path, user: tuple[Path, dict[str, Any]], where: str) -> None:
    _, cert = user
    evil = copy.deepcopy(cert)
    digest = hashlib.sha256(THIS.read_bytes()).hexdigest()  # the hashes an attacker would pick
    if where == "origin":
        evil["origin"].update(path=str(THIS), sha256=digest)
    else:
        evil[f"{where}_modules"] = [str(THIS)]
        evil[f"{where}_sha256"] = digest
    p = _write(tmp_path, evil)
    r = _cli("check-cert", str(p), "--trust-source", str(tmp_path))
    assert ZEN not in r.stdout + r.stderr
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1, r
    assert "absolute path" in r.stderr


@pytest.mark.parametrize("label", ["../this.py", "a/../../this.py", "./this.py", "/etc/passwd",
                                   "this.py\x00.py", "t\u0131his.py", "C:\\this.py", "-.py" * 300])
def test_path_tricks_are_malformed(tmp_path: Path, user: tuple[Path, dict[str, Any]],
                                   label: str) -> None:
    _, cert = user
    evil = copy.deepcopy(cert)
    evil["origin"]["path"] = label
    r = _cli("check-cert", str(_write(tmp_path, evil)), "--trust-source", str(tmp_path))
    assert r.returncode == 2 and r.stdout == "" and "origin.path" in r.stderr, r


def test_a_symbolic_link_out_of_the_trusted_folder_is_not_followed(
        tmp_path: Path, user: tuple[Path, dict[str, Any]]) -> None:
    _, cert = user
    trap = tmp_path / "trap"
    trap.mkdir()
    (trap / "this.py").symlink_to(THIS)
    evil = copy.deepcopy(cert)
    digest = hashlib.sha256(THIS.read_bytes()).hexdigest()
    evil["origin"].update(path="this.py", sha256=digest)
    evil["program_modules"] = evil["specs_modules"] = ["this.py"]
    evil["program_sha256"] = evil["specs_sha256"] = digest
    r = _cli("check-cert", str(_write(tmp_path, evil)), "--trust-source", str(trap))
    assert ZEN not in r.stdout + r.stderr
    assert r.returncode == 1 and "INVALID: program_modules[0]: this.py resolves outside" in \
        r.stdout, r


def test_no_error_prints_a_hash_of_a_file(tmp_path: Path,
                                          user: tuple[Path, dict[str, Any]]) -> None:
    folder, cert = user
    secret = folder / "secret.py"
    secret.write_text("password = 'hunter2'\n")
    digest = hashlib.sha256(secret.read_bytes()).hexdigest()
    evil = copy.deepcopy(cert)
    evil["program_modules"] = [*evil["program_modules"], "secret.py"]
    r = _cli("check-cert", str(_write(tmp_path, evil)), "--trust-source", str(folder))
    assert r.returncode == 1 and "INVALID: program_sha256" in r.stdout, r
    hexes = re.findall(r"[0-9a-f]{8,}", r.stdout + r.stderr)
    assert not [h for h in hexes if h in digest or h in cert["program_sha256"]], hexes


def test_user_code_ignoring_sigalrm_cannot_defeat_max_seconds(
        tmp_path: Path, user: tuple[Path, dict[str, Any]]) -> None:
    folder, cert = user
    p = _write(tmp_path, cert)
    t0 = time.monotonic()
    r = _cli("check-cert", str(p), "--trust-source", str(folder), "--max-seconds", "3",
             env={"ROSCERT_TEST_ATTACK": "alarm"}, timeout=60)
    took = time.monotonic() - t0
    assert r.returncode == 3 and r.stdout.startswith(
        "NOT CHECKED: the check took longer than --max-seconds 3"), r
    assert took < 40, took  # the attack sleeps 120 s: the parent killed it


def test_user_code_cannot_exceed_max_memory(tmp_path: Path,
                                            user: tuple[Path, dict[str, Any]]) -> None:
    folder, cert = user
    p = _write(tmp_path, cert)
    r = _cli("check-cert", str(p), "--trust-source", str(folder), "--max-memory", "1024",
             env={"ROSCERT_TEST_ATTACK": "memory"}, timeout=120)
    assert r.returncode == 3 and r.stdout.startswith("NOT CHECKED: the re-run ") and \
        "--max-memory 1024 MiB" in r.stdout, r


@pytest.mark.parametrize("kind", ["fifo", "sparse", "kmsg", "dir", "zero"])
def test_no_certificate_file_hangs_or_crashes(tmp_path: Path, kind: str) -> None:
    p = tmp_path / "cert.json"
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "sparse":
        with p.open("wb") as f:
            f.truncate(1 << 40)  # 1 TB, no blocks
    elif kind == "kmsg":
        if not os.access("/proc/kmsg", os.R_OK):
            pytest.skip("/proc/kmsg is not readable here (it is for root)")
        p = Path("/proc/kmsg")
    elif kind == "dir":
        p.mkdir()
    else:
        p = Path("/dev/zero")
    r = _cli("check-cert", str(p), timeout=30)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1, r
    assert r.stderr.startswith("roscert: error: CERT.json: ")


def test_a_file_name_a_certificate_could_not_name_portably_is_refused_when_certifying(
        tmp_path: Path, user: tuple[Path, dict[str, Any]]) -> None:
    folder, _ = user
    odd = tmp_path / "ünïcode folder"  # the folder's own name does not matter
    odd.mkdir()
    shutil.copy(folder / "wall_robot.py", odd / "my robot.py")
    r = _cli("certify", f"{odd / 'my robot.py'}:SYSTEM", "--json")
    assert r.returncode == 2 and "cannot be named portably" in r.stderr, r
    shutil.copy(folder / "wall_robot.py", odd / "robot.py")
    r = _cli("certify", f"{odd / 'robot.py'}:SYSTEM", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["origin"]["path"] == "robot.py"
