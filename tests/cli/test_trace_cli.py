from __future__ import annotations

import dataclasses
from fractions import Fraction as F
from pathlib import Path

import pytest

from roscert.cli import main
from roscert.loe import Event, EventKind, Topic, mk_imm_mesg, write_jsonl

T = Topic("ping", bool)


def _events() -> list[Event]:
    return [Event("a", i, F(1 + i), EventKind.SEND, mk_imm_mesg(T, True), start_index=0)
            for i in range(3)]


def test_check_good_and_bad(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "good.jsonl"
    write_jsonl(_events(), good)
    assert main(["trace", "check", str(good), "--min-gap", "1/2"]) == 0
    assert "all event axioms hold" in capsys.readouterr().out
    bad = tmp_path / "bad.jsonl"
    evs = _events()
    evs[2] = dataclasses.replace(evs[2], time=F(21, 10))
    write_jsonl(evs, bad)
    assert main(["trace", "check", str(bad), "--min-gap", "1/2", "--horizon", "5"]) == 1
    out = capsys.readouterr().out
    assert "eventSpacing" in out and "1 violation(s)" in out


def test_bad_input_is_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trace", "check", str(tmp_path / "none.jsonl"), "--min-gap", "1"]) == 2
    f = tmp_path / "t.jsonl"
    write_jsonl(_events(), f)
    # decimals are exact rationals like everywhere else (issue 15: 0.001 was refused)
    assert main(["trace", "check", str(f), "--min-gap", "0.001"]) == 0
    capsys.readouterr()
    for bad in ("-1/2", "0", "1e-٩", "nan", "1/" + "9" * 5000):
        assert main(["trace", "check", str(f), "--min-gap", bad]) == 2, bad
        err = capsys.readouterr().err
        assert "--min-gap" in err and len(err.splitlines()) == 1 and len(err) < 400, err
