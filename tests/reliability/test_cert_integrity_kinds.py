"""Certificate integrity for every kind besides the iCreate target (issue 7 item 2): the train,
the two-robot pair, a user's CPS (the tutorial's ``wall_robot.py``) and an iCreate region. A
fresh certificate checks; changing the program source, the specs, a parameter, the roscert
version or a recorded result fails naming the field; malformed certificates are one line, exit 2.
Each certificate is made once per module; check-cert's re-runs are cached per inputs."""

from __future__ import annotations

import contextlib
import copy
import io
import json
import re
import signal
import subprocess
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
import test_cert_integrity
from test_cert_integrity import _tampered, edit_installed

from roscert.cli import main
from roscert.integrity import check_certificate
from roscert.robots.icreate import certify_region

ROOT = Path(__file__).resolve().parents[2]
_SOURCE: list[Path] = []  # the user CPS's folder, once the fixture wrote it


def _check(tmp_path: Path, data: Any, capsys: pytest.CaptureFixture[str],
           *options: str) -> tuple[int, str, str]:
    """check-cert on ``data``; a user's CPS certificate with ``--trust-source`` its folder
    unless ``options`` say otherwise."""
    user = isinstance(data, dict) and isinstance(data.get("origin"), dict) and \
        data["origin"].get("kind") == "file"
    if user and "--trust-source" not in options:
        options = (*options, "--trust-source", str(_SOURCE[0]))
    return test_cert_integrity._check(tmp_path, data, capsys, *options)


def _certify(argv: list[str]) -> dict[str, Any]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        main(["certify", *argv, "--json"])
    data: dict[str, Any] = json.loads(out.getvalue())
    return data


@pytest.fixture(scope="module")
def wall_robot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tutorial's user CPS, written out as the tutorial says (its ``file:`` blocks)."""
    text = (ROOT / "docs" / "tutorial.md").read_text()
    blocks = re.findall(r"<!-- file: wall_robot.py -->\n```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 4
    path = tmp_path_factory.mktemp("user") / "wall_robot.py"
    path.write_text("\n".join(blocks))
    _SOURCE[:] = [path.parent]
    return path


@pytest.fixture(scope="module")
def certs(wall_robot: Path) -> dict[str, dict[str, Any]]:
    return {"train": _certify(["train"]), "pair": _certify(["pair"]),
            "mutant": _certify(["pair", "--mutant"]),
            "user": _certify([f"{wall_robot}:SYSTEM"]),
            "region": certify_region(1, Fraction(11, 10), 1, Fraction(11, 10),
                                     splits=1).to_json()}  # the CLI's --region, one sub-box


def _invalid(out: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith("INVALID: ")]


@pytest.mark.parametrize("kind,name,label", [
    ("train", "train", "proved"), ("pair", "pair", "proved"), ("mutant", "pair", "refuted"),
    ("user", "user CPS", "proved"), ("region", "icreate region", "proved"),
])
def test_a_fresh_certificate_checks(tmp_path: Path, certs: dict[str, dict[str, Any]],
                                    capsys: pytest.CaptureFixture[str], kind: str, name: str,
                                    label: str) -> None:
    code, out, err = _check(tmp_path, certs[kind], capsys)
    assert (code, err) == (0, ""), out
    assert out.startswith(f"certificate checked ({name}): ") and out.endswith(
        f"label {label}\n"), out


def test_every_certificate_binds_the_same_items(certs: dict[str, dict[str, Any]]) -> None:
    from roscert import __version__
    from roscert.verify import json_sha256

    for kind, c in certs.items():
        assert c["roscert_version"] == __version__, kind
        assert c["params_sha256"] == json_sha256(c["params"]), kind
        for part in ("program", "specs"):
            assert re.fullmatch(r"[0-9a-f]{64}", c[f"{part}_sha256"]), kind
            labels = c[f"{part}_modules"]
            assert len(labels) == len(set(labels)), kind
            # sorted by absolute path when hashed; a user's files are then named relative to
            # their folder, in the same order
            assert kind == "user" or labels == sorted(labels), kind
    assert certs["train"]["program_modules"] == ["roscert.robots.train._program"]
    assert "roscert.robots.pair._system" in certs["pair"]["program_modules"]
    assert "roscert.robots.icreate._program" in certs["pair"]["program_modules"]
    assert "roscert.robots.icreate._specs" in certs["pair"]["specs_modules"]
    user = certs["user"]
    assert user["origin"]["path"] == "wall_robot.py"  # no absolute path anywhere
    assert user["origin"]["path"] in user["program_modules"]
    assert user["origin"]["path"] in user["specs_modules"]
    assert str(_SOURCE[0]) not in json.dumps(user)


# (kind, path, value, reason): each bound item and a recorded result, per kind
CHANGES = [
    *[(k, "program_sha256", "0" * 64, "program_sha256: the program source changed")
      for k in ("train", "pair", "user", "region")],
    *[(k, "specs_sha256", "0" * 64, "specs_sha256: the specs' source changed")
      for k in ("train", "pair", "user", "region")],
    *[(k, "roscert_version", "0.0.9", "roscert_version: issued by roscert '0.0.9'")
      for k in ("train", "pair", "user", "region")],
    ("train", "params.alert_dist", "20", "params_sha256: the parameters do not hash"),
    ("pair", "params.sample_step", "1/8", "params_sha256: the parameters do not hash"),
    ("user", "params.robots.MOTOR.radius", "1/10", "params_sha256: the parameters do not hash"),
    ("region", "params.linspeed", "1/5", "params_sha256: the parameters do not hash"),
    ("train", "reachability.sup_abs_pos", "90", "reachability.sup_abs_pos: certificate says"),
    ("train", "proof.bound", "90", "proof.bound"),
    ("train", "verdict", "refuted", "verdict"),
    ("train", "invariant.z3_all_unsat", False, "invariant.z3_all_unsat"),
    ("pair", "proof.margin_m", "1", "proof.margin_m: certificate says '1'"),
    ("pair", "receive_times.MOVABLEBASE_A.0.1", "1", "receive_times.MOVABLEBASE_A[0][1]"),
    ("mutant", "label", "proved", "label: certificate says 'proved', re-derived 'refuted'"),
    ("user", "proof.margin_m", "1", "proof.margin_m"),
    ("user", "label", "vacuous", "label"),
    ("region", "distance_m.exact", "1/1000", "distance_m.exact"),
]


@pytest.mark.parametrize("kind,path,value,reason", CHANGES)
def test_a_changed_item_fails_naming_the_field(tmp_path: Path, certs: dict[str, dict[str, Any]],
                                               capsys: pytest.CaptureFixture[str], kind: str,
                                               path: str, value: Any, reason: str) -> None:
    code, out, err = _check(tmp_path, _tampered(certs[kind], path, value), capsys)
    assert code == 1, out
    assert any(reason in line for line in _invalid(out)), out
    assert len(err.splitlines()) == 1 and "INVALID" in err


@pytest.mark.parametrize("kind,path,value,result", [
    ("train", "params.alert_dist", "20", "reachability.sup_abs_pos"),
    ("pair", "params.sample_step", "1/8", "params.sample_step"),  # the pair is one system
])
def test_rehashed_params_still_fail_on_the_results(tmp_path: Path,
                                                   certs: dict[str, dict[str, Any]],
                                                   capsys: pytest.CaptureFixture[str], kind: str,
                                                   path: str, value: Any, result: str) -> None:
    from roscert.verify import json_sha256

    c = _tampered(certs[kind], path, value)
    c["params_sha256"] = json_sha256(c["params"])  # consistent hash: the results must betray it
    code, out, _ = _check(tmp_path, c, capsys, "--all")
    fields = {line.split(":")[1].strip() for line in _invalid(out)}
    assert code == 1 and "params_sha256" not in fields and result in fields, out


@pytest.mark.parametrize("kind,module,field", [
    ("train", "roscert.robots.train._program", "program_sha256"),
    ("train", "roscert.robots.train._specs", "specs_sha256"),
    ("pair", "roscert.robots.pair._system", "program_sha256"),
    ("pair", "roscert.robots.icreate._specs", "specs_sha256"),
    ("region", "roscert.robots.icreate._region_schedule", "specs_sha256"),
])
def test_a_changed_installed_source_fails(tmp_path: Path, certs: dict[str, dict[str, Any]],
                                          capsys: pytest.CaptureFixture[str],
                                          monkeypatch: pytest.MonkeyPatch, kind: str,
                                          module: str, field: str) -> None:
    edit_installed(monkeypatch, tmp_path, module)
    code, out, _ = _check(tmp_path, certs[kind], capsys)
    assert code == 1 and any(line.startswith(f"INVALID: {field}: ") for line in _invalid(out))


def test_an_edited_user_file_is_not_run(tmp_path: Path, certs: dict[str, dict[str, Any]],
                                        capsys: pytest.CaptureFixture[str]) -> None:
    c = copy.deepcopy(certs["user"])
    src = (_SOURCE[0] / "wall_robot.py").read_text()
    folder = tmp_path / "src"
    folder.mkdir()
    edited = folder / "wall_robot.py"  # the same system, plus a line that would show if run
    marker = tmp_path / "ran"
    edited.write_text(src + f"\nopen({str(marker)!r}, 'w').close()\n")
    code, out, _ = _check(tmp_path, c, capsys, "--trust-source", str(folder))
    assert code == 1 and "INVALID: program_sha256: " in out, out
    assert not marker.exists()
    # the hash updated to match the edit: the program and specs hashes still name the old file
    from roscert.verify import files_sha256

    c["origin"]["sha256"] = files_sha256([edited])
    code, out, _ = _check(tmp_path, c, capsys, "--trust-source", str(folder))
    assert code == 1 and "INVALID: program_sha256: " in out, out
    assert not marker.exists()


@pytest.mark.parametrize("kind,path,value,field", [
    ("train", "reachability", ["a"], "reachability"),
    ("train", "settings.campaign_runs", "20", "settings.campaign_runs"),
    ("train", "params.speed", "fast", "speed"),
    ("train", "proof.bound", "ninety", "proof.bound"),
    ("pair", "origin.kind", "robot", "origin.kind"),
    ("pair", "origin.mutant", "no", "origin.mutant"),
    ("pair", "receive_times.MOVABLEBASE_A.0", ["1"], "receive_times.MOVABLEBASE_A[0]"),
    ("user", "origin.path", "/tmp/wall_robot.py", "origin.path"),
    ("user", "origin.path", "../wall_robot.py", "origin.path"),
    ("user", "origin.path", "wall_robot.txt", "origin.path"),
    ("user", "origin.sha256", 7, "origin.sha256"),
    ("user", "specs_modules", {}, "specs_modules"),
    ("region", "region.x", ["1"], "region.x"),
    ("region", "refinement.splits", 0, "refinement.splits"),
])
def test_a_malformed_certificate_is_one_line_exit_2(tmp_path: Path,
                                                   certs: dict[str, dict[str, Any]],
                                                   capsys: pytest.CaptureFixture[str], kind: str,
                                                   path: str, value: Any, field: str) -> None:
    code, out, err = _check(tmp_path, _tampered(certs[kind], path, value), capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1, (out, err)
    assert err.startswith("roscert: error:") and field in err, err


@pytest.mark.parametrize("kind,key", [("train", "settings"), ("pair", "origin"),
                                      ("user", "params_sha256"), ("train", "witness"),
                                      ("pair", "proof")])
def test_a_missing_field_is_exit_2(tmp_path: Path, certs: dict[str, dict[str, Any]],
                                   capsys: pytest.CaptureFixture[str], kind: str,
                                   key: str) -> None:
    c = copy.deepcopy(certs[kind])
    del c[key]
    code, _, err = _check(tmp_path, c, capsys)
    assert code == 2 and f"{key}: missing" in err and len(err.splitlines()) == 1, err


def test_max_seconds_gives_up_on_a_certificate_whose_budgets_take_long(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a region certificate asking a 10^6-proof refinement to a 10^-10 m tolerance: hours of
    # re-run, which --max-seconds cuts short without judging the certificate
    slow = copy.deepcopy(certify_region(1, Fraction(11, 10), 1, Fraction(11, 10), splits=1,
                                        budget=2, batch=1).to_json())
    slow["refinement"].update(budget=10**6, tolerance_m="1/10000000000")
    p = tmp_path / "slow.json"
    p.write_text(json.dumps(slow))
    # the command as a user runs it: exactly one line on each stream
    r = subprocess.run([sys.executable, "-m", "roscert", "check-cert", str(p), "--max-seconds",
                        "1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 3, r.stderr
    assert r.stdout == ("NOT CHECKED: the check took longer than --max-seconds 1; the "
                        "certificate is neither confirmed nor refuted\n")
    assert r.stderr == "roscert: certificate not checked\n"
    # in-process (stderr may also hold lines of other tests' threads: not compared exactly),
    # leaving the timer off and the previous SIGALRM handler in place
    before = signal.getsignal(signal.SIGALRM)
    assert main(["check-cert", str(p), "--max-seconds", "1"]) == 3
    out = capsys.readouterr()
    assert out.out.startswith("NOT CHECKED: the check took longer than --max-seconds 1;")
    assert "roscert: certificate not checked" in out.err.splitlines()
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) is before
    # the timer is gone afterwards, and a quick certificate checks under the same limit
    fast = tmp_path / "fast.json"
    fast.write_text(json.dumps(certify_region(1, Fraction(11, 10), 1, Fraction(11, 10),
                                              splits=1, budget=2, batch=1).to_json()))
    assert main(["check-cert", str(fast), "--max-seconds", "60"]) == 0
    assert main(["check-cert", str(fast), "--max-seconds", "0"]) == 2
    assert "--max-seconds = 0 is out of range (allowed: integer 1..86400)" in capsys.readouterr().err


def test_a_user_certificate_naming_a_path_with_a_nul_byte_is_malformed(
        tmp_path: Path, certs: dict[str, dict[str, Any]],
        capsys: pytest.CaptureFixture[str]) -> None:
    # open() raises ValueError on a NUL byte; check-cert once crashed on it (see
    # test_input_files.py for every reader); a certificate's file names are ASCII now
    from roscert.errors import InputError

    cert = copy.deepcopy(certs["user"])
    cert["origin"]["path"] = "a\x00.py"
    with pytest.raises(InputError, match="origin.path"):
        check_certificate(cert, trust_source=_SOURCE[0])
    code, out, err = _check(tmp_path, cert, capsys)
    assert code == 2 and out == "" and "origin.path" in err and len(err.splitlines()) == 1
