"""Certificates issued before the binding (``roscert.verify.binding``: module lists,
``specs_sha256``; a system certificate had no ``origin`` or ``params`` either) are refused by
``roscert check-cert`` with one line, exit 2, naming the missing binding field and saying the
certificate must be re-issued. The files are real ones: ``pre-binding-*`` were written by
``roscert certify train|pair --json`` at the commit before the binding (71acc67^), ``valid-8ffb…``
by ``certify_target`` before it too."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roscert.cli import main

CORPUS = Path(__file__).resolve().parents[1] / "corpus" / "cert"
OLD = {"train": "pre-binding-train-*.json", "pair": "pre-binding-pair-*.json",
       "icreate": "valid-8ffb39a75823.json"}


def _check(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(["check-cert", str(path)])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("kind,first", [("train", "program_modules"),
                                        ("pair", "roscert_version"),
                                        ("icreate", "program_modules")])
def test_a_certificate_from_before_the_binding_must_be_reissued(
        capsys: pytest.CaptureFixture[str], kind: str, first: str) -> None:
    (path,) = CORPUS.glob(OLD[kind])
    data = json.loads(path.read_text())
    assert "specs_sha256" not in data and "program_sha256" in data  # what old ones looked like
    code, out, err = _check(path, capsys)
    assert (code, out) == (2, ""), (out, err)
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"roscert: error: certificate field {first}: missing (also "), err
    assert "specs_sha256" in err.split("(allowed")[0], err
    assert "predates the binding" in err and "re-issue it with roscert certify" in err, err


def test_a_current_certificate_missing_one_binding_field_is_just_missing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (path,) = CORPUS.glob("valid-pair-*.json")
    data = json.loads(path.read_text())
    del data["params_sha256"]
    p = tmp_path / "cert.json"
    p.write_text(json.dumps(data))
    code, _, err = _check(p, capsys)
    assert code == 2 and "params_sha256: missing" in err and "predates" not in err, err
