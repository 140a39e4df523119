"""Certificate integrity (issue 7 item 2): ``roscert check-cert`` accepts a fresh certificate and
rejects, naming the reason, one whose program, specs, parameters, numbers or roscert version no
longer match what roscert re-derives."""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import roscert.integrity as integrity
from roscert.cli import main
from roscert.robots.icreate import certify_target, params_sha256
from roscert.robots.icreate._check_run import params_from_json


@pytest.fixture(scope="module")
def cert() -> dict[str, Any]:
    return certify_target((Fraction(1), Fraction(1))).to_json()


def edit_installed(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, module: str) -> None:
    """As if the installed ``module`` had been edited: check-cert reads an edited copy."""
    real = integrity.label_path
    edited = tmp_path / "edited.py"

    def fake(label: str) -> Path | None:
        p = real(label)
        if label != module or p is None:
            return p
        edited.write_bytes(p.read_bytes() + b"# edited\n")
        return edited

    monkeypatch.setattr(integrity, "label_path", fake)


def _check(tmp_path: Path, data: Any, capsys: pytest.CaptureFixture[str],
           *options: str) -> tuple[int, str, str]:
    p = tmp_path / "cert.json"
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    code = main(["check-cert", str(p), *options])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_fresh_certificate_is_valid(tmp_path: Path, cert: dict[str, Any],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _check(tmp_path, cert, capsys)
    assert (code, err) == (0, "")
    assert out == ("certificate checked (icreate target): program, specs, parameters and roscert "
                   "version match, and the re-run gives the recorded results; label proved\n")


def _tampered(cert: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    c = copy.deepcopy(cert)
    node: Any = c
    *head, last = path.split(".")
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return c


@pytest.mark.parametrize("path,value,reason", [
    ("program_sha256", "0" * 64, "program_sha256: the program source changed"),
    ("specs_sha256", "0" * 64, "specs_sha256: the specs' source changed"),
    ("roscert_version", "0.0.9", "roscert_version: issued by roscert '0.0.9'"),
    ("params.rotspeed", "1/3", "params_sha256: the parameters do not hash"),
    ("assumptions.5", "HwAgent without reacTime", "assumptions[5]"),
    ("property", "the robot ends anywhere", "property: certificate says"),
    ("final_box.exact.x.1", "2", "final_box.exact.x[1]"),
    ("commands.0.linear", "1/2", "commands[0].linear"),
    ("label", "proved-by-hand", "label"),
])
def test_a_changed_certificate_is_invalid_with_the_reason(tmp_path: Path, cert: dict[str, Any],
                                                         capsys: pytest.CaptureFixture[str],
                                                         path: str, value: Any,
                                                         reason: str) -> None:
    code, out, err = _check(tmp_path, _tampered(cert, path, value), capsys)
    assert code == 1, out
    assert any(line.startswith("INVALID: ") and reason in line for line in out.splitlines()), out
    assert len(err.strip().splitlines()) == 1 and "INVALID" in err


def test_consistently_rehashed_params_still_fail_on_the_numbers(
        tmp_path: Path, cert: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    c = _tampered(cert, "params.linspeed", "1/5")  # a faster robot, hash recomputed to match
    c["params_sha256"] = params_sha256(params_from_json(c["params"]))
    code, out, _ = _check(tmp_path, c, capsys, "--all")
    assert code == 1
    fields = {line.split(":")[1].strip().split(".")[0].split("[")[0]
              for line in out.splitlines() if line.startswith("INVALID")}
    assert "params_sha256" not in fields and {"commands", "final_box"} <= fields, out


@pytest.mark.parametrize("module,field", [
    ("roscert.robots.icreate._program", "program_sha256"),
    ("roscert.robots.icreate._specs", "specs_sha256"),
])
def test_a_changed_installed_source_invalidates(tmp_path: Path, cert: dict[str, Any],
                                                capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch, module: str,
                                                field: str) -> None:
    edit_installed(monkeypatch, tmp_path, module)  # the handler / a spec was edited
    code, out, _ = _check(tmp_path, cert, capsys)
    assert code == 1 and f"INVALID: {field}: " in out and "changed since" in out, out


@pytest.mark.parametrize("text,field", [
    ("not json", "not JSON"), ('{"schema": "x"}', "schema"), ("[1, 2]", "schema"),
    ('{"schema": NaN}', "not JSON"), ("[" * 100000, "not JSON"),
])
def test_a_non_certificate_is_bad_input(tmp_path: Path, text: str, field: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _check(tmp_path, text, capsys)
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_malformed_fields_are_bad_input(tmp_path: Path, cert: dict[str, Any],
                                        capsys: pytest.CaptureFixture[str]) -> None:
    for path, value in (("params.rotspeed", "fast"), ("target", "1,1"), ("params", []),
                        ("final_box", "a box"), ("final_box.exact.x", "1"),
                        ("final_box.exact.x.0", "low"), ("final_box.exact", ["1", "2"]),
                        ("program_modules", "roscert"), ("program_modules.0", "../x.py"),
                        ("program_modules.0", "roscertevil.py"),
                        ("specs_sha256", "abc"), ("roscert_version", 1),
                        ("commands.0.linear", 0)):
        code, out, err = _check(tmp_path, _tampered(cert, path, value), capsys)
        assert code == 2 and err.startswith("roscert: error:") and out == "", (path, err)
        assert len(err.splitlines()) == 1, err
    c = copy.deepcopy(cert)
    del c["final_box"]["exact"]
    code, _, err = _check(tmp_path, c, capsys)
    assert code == 2 and "final_box.exact: missing" in err, err
    c = copy.deepcopy(cert)
    c["final_box"]["exact"]["x"] = ["1"]
    code, _, err = _check(tmp_path, c, capsys)
    assert code == 2 and "final_box.exact.x" in err, err


def test_an_edited_target_is_named_first_and_the_output_stays_short(
        tmp_path: Path, cert: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    """An edited ``target`` changes the program's commands and every box after them: check-cert
    names ``target`` first (the root cause), then a few of its consequences, the rest counted."""
    bad = copy.deepcopy(cert)
    bad["target"] = ["1", "2"]
    code, out, err = _check(tmp_path, bad, capsys)
    lines = out.splitlines()
    assert code == 1 and lines[0].startswith("INVALID: target or params: ") and "commands" in lines[0]
    assert len(lines) <= 10 and "more" in lines[-1] and "--all" in lines[-1]
    assert "first: target or params" in err
    code, out, _ = _check(tmp_path, bad, capsys, "--all")
    assert code == 1 and len(out.splitlines()) > 20


def test_an_edited_box_alone_is_not_blamed_on_the_target(
        tmp_path: Path, cert: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    bad = copy.deepcopy(cert)
    bad["final_box"]["exact"]["xp"][0] = "0"
    code, out, _ = _check(tmp_path, bad, capsys)
    assert code == 1 and out.splitlines()[0].startswith("INVALID: final_box.exact.xp[0]")
    assert "INVALID: target" not in out and out.count("INVALID") == 1
