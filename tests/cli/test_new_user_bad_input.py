"""Bad input found by a new-user QA pass: each is exit 2 with one stderr line naming the option and
what is allowed, before any long work (no proof, campaign, ROS master or DDS participant is
needed for any of these, so they take milliseconds)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from roscert.cli import main


def _error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2, argv
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("roscert: error:") and err.count("\n") == 1, err
    assert "Traceback" not in err and captured.out == "", captured
    return err


@pytest.mark.parametrize("argv, fragments", [
    # a command group without its sub-command: one line, not the top-level help on stdout
    (["certify"], ("required", "ROBOT")),
    (["simulate"], ("required", "ROBOT")),
    (["params"], ("required", "ROBOT")),
    (["trace"], ("required", "ACTION")),
    # counts: upper ends (a typo would run for days) and the same seed rule everywhere
    (["simulate", "icreate", "--target", "1,1", "--runs", "10000001"], ("--runs", "1..10000000")),
    (["simulate", "train", "--seed", "-1"], ("--seed", "integer >= 0")),
    (["simulate", "pair", "--seed", "-1"], ("--seed", "integer >= 0")),
    (["certify", "train", "--campaign", "99999999999"], ("--campaign", "0..10000000")),
    (["demo", "--exact-runs", "0"], ("--exact-runs", "allowed:")),
    (["simulate", "icreate", "--target", "1,1", "--workers", "100000"], ("--workers", "per core")),
    # options of --region given with --target were silently ignored
    (["certify", "icreate", "--target", "1,1", "--workers", "2"], ("--workers", "--region")),
    (["certify", "icreate", "--target", "1,1", "--min-radius", "1"], ("--min-radius", "--region")),
    # roscert run: checked before connecting to a master (none runs here)
    (["run", "icreate", "--ros1", "--duration", "nan"], ("--duration", "allowed:")),
    (["run", "icreate", "--ros1", "--duration", "-1"], ("--duration", "allowed:")),
    (["run", "icreate", "--ros1", "--duration", "inf"], ("--duration", "allowed:")),
    (["run", "icreate", "--ros1", "--rate", "1e400"], ("--rate", "<= 1000")),
    (["run", "icreate", "--ros1", "--calibration", "0"], ("--calibration", "allowed:")),
    (["run", "icreate", "--ros1", "--seed", "-1"], ("--seed", "allowed:")),
    (["run", "icreate", "--ros1", "--odom-box", "1,0,0,1"], ("--odom-box", "XLO <= XHI")),
    (["run", "icreate", "--ros1", "--sim-robot", "--plant", "bogus"], ("plant", "nominal")),
    (["run", "icreate", "--ros1", "--trace", "/nonexistent-dir/t.jsonl"], ("--trace", "exist")),
    # roscert dds: non-finite data and out-of-range numbers, before any participant exists
    (["dds", "pub", "/x", "geometry_msgs/Twist", '{"linear": {"x": NaN}}'], ("data", "finite")),
    (["dds", "pub", "/x", "geometry_msgs/Twist", '{"linear": {"x": 1e999}}'], ("data", "finite")),
    (["dds", "pub", "/x", "geometry_msgs/Twist", "{}", "--timeout", "inf"], ("--timeout",)),
    (["dds", "pub", "/x", "geometry_msgs/Twist", "{}", "--rate", "1e-300"], ("--rate",)),
    (["dds", "echo", "/x", "geometry_msgs/Twist", "--count", "99999999999"], ("--count",)),
    # a non-ASCII digit is not a number (fmpz raised UnicodeEncodeError)
    (["eval", "١٢"], ("unexpected character",)),
])
def test_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], argv: list[str],
                               fragments: tuple[str, ...]) -> None:
    err = _error(capsys, argv)
    for f in fragments:
        assert f in err, (f, err)


def test_eval_accepts_an_expression_starting_with_minus(capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    assert main(["eval", "-pi", "-d", "5"]) == 0
    assert main(["eval", "-sqrt(2)", "--digits", "3"]) == 0
    assert capsys.readouterr().out == "-3.14159\n-1.414\n"


def test_run_rejects_an_existing_record_and_a_malformed_master_uri(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "run.bag").write_bytes(b"")
    assert "exists" in _error(capsys, ["run", "icreate", "--ros1", "--record",
                                       str(tmp_path / "run.bag")])
    monkeypatch.setenv("ROS_MASTER_URI", "garbage")
    assert "ROS_MASTER_URI" in _error(capsys, ["run", "icreate", "--ros1", "--duration", "1"])


def _params(tmp_path: Path, key: str, value: str) -> str:
    from roscert.robots.icreate import DEFAULT_PARAMS, params_toml

    lines = [f'{key} = "{value}"' if ln.startswith(f"{key} = ") else ln
             for ln in params_toml(DEFAULT_PARAMS).splitlines()]
    path = tmp_path / f"{key}.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_huge_parameters_are_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a 1e400 m/s speed: the ThetaErrLe90 message did float() of a 400-digit rational
    err = _error(capsys, ["certify", "icreate", "--target", "1,1", "--params",
                          _params(tmp_path, "linspeed", "1e400")])
    assert "ThetaErrLe90" in err and "> 10^6" in err
    # a minGap longer than the goal's send time made the CPS ill-formed: SpecError, exit 1
    err = _error(capsys, ["certify", "icreate", "--target", "1,1", "--params",
                          _params(tmp_path, "min_gap", "1e3")])
    assert "params" in err and "minGap" in err
    (tmp_path / "binary.toml").write_bytes(bytes(range(128, 256)))
    assert "UTF-8" in _error(capsys, ["certify", "train", "--params",
                                      str(tmp_path / "binary.toml")])


def test_output_directories_are_checked_before_the_work(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("")
    for argv in (["demo", "--out", str(a_file / "sub")],
                 ["certify", "icreate", "--target", "1,1", "--report", str(a_file / "sub")],
                 ["certify", "pair", "--out", str(a_file)]):
        err = _error(capsys, argv)
        assert str(a_file) in err and "allowed:" in err
    # a directory this process may not write into (root ignores modes: fake the answer)
    ro = tmp_path / "ro"
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if Path(p) == ro else real_access(p, m))
    err = _error(capsys, ["demo", "--out", str(ro)])
    assert "cannot write into" in err and "--out" in err


@pytest.mark.parametrize("source, fragment", [
    ("import sys\nsys.exit(3)\n", "SystemExit"),
    ("class S:\n    def certify(self):\n        raise ValueError('inner')\nSYS = S()\n",
     "SYS is a S, not a CertifiableSystem"),
    ("class S:\n    def certify(self):\n        return 42\nSYS = S()\n", "not a CertifiableSystem"),
])
def test_a_users_file_that_misbehaves(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                      source: str, fragment: str) -> None:
    f = tmp_path / "mine.py"
    f.write_text(source)
    assert fragment in _error(capsys, ["certify", f"{f}:SYS"])


def test_an_os_error_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                 monkeypatch: pytest.MonkeyPatch) -> None:
    import roscert.cli._eval as ev

    def full(*_a: object) -> None:
        raise OSError(28, "No space left on device", str(tmp_path / "x"))

    monkeypatch.setattr(ev, "format_decimal", full)
    err = _error(capsys, ["eval", "1"])
    assert "No space left on device" in err and str(tmp_path / "x") in err
