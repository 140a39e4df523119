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

import roscert.robots.icreate as icreate
from roscert.cli import main
from roscert.robots.icreate import certify_target, params_sha256
from roscert.robots.icreate._check_run import params_from_json


@pytest.fixture(scope="module")
def cert() -> dict[str, Any]:
    return certify_target((Fraction(1), Fraction(1))).to_json()


def _check(tmp_path: Path, data: Any, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    p = tmp_path / "cert.json"
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    code = main(["check-cert", str(p)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_fresh_certificate_is_valid(tmp_path: Path, cert: dict[str, Any],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _check(tmp_path, cert, capsys)
    assert (code, err) == (0, "") and out.startswith("certificate valid")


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
    code, out, _ = _check(tmp_path, c, capsys)
    assert code == 1
    fields = {line.split(":")[1].strip().split(".")[0].split("[")[0]
              for line in out.splitlines() if line.startswith("INVALID")}
    assert "params_sha256" not in fields and {"commands", "final_box"} <= fields, out


def test_a_changed_installed_program_invalidates(tmp_path: Path, cert: dict[str, Any],
                                                 capsys: pytest.CaptureFixture[str],
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(icreate, "program_sha256", lambda: "f" * 64)  # the handler was edited
    code, out, _ = _check(tmp_path, cert, capsys)
    assert code == 1 and "INVALID: program_sha256" in out


@pytest.mark.parametrize("text,field", [
    ("not json", "not JSON"), ('{"schema": "x"}', "schema"), ("[1, 2]", "schema"),
])
def test_a_non_certificate_is_bad_input(tmp_path: Path, text: str, field: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _check(tmp_path, text, capsys)
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_malformed_fields_are_bad_input(tmp_path: Path, cert: dict[str, Any],
                                        capsys: pytest.CaptureFixture[str]) -> None:
    for path, value in (("params.rotspeed", "fast"), ("target", "1,1"), ("params", [])):
        code, _, err = _check(tmp_path, _tampered(cert, path, value), capsys)
        assert code == 2 and err.startswith("roscert: error:"), (path, err)
