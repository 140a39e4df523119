"""roscert certify/simulate/params icreate: JSON contents, reports, campaigns (in-process and on a
2-worker cluster), and bad input — one line naming the field and the allowed range, exit 2."""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
import tomllib
from fractions import Fraction as Q
from pathlib import Path
from typing import Any

import pytest

from roscert.cli import main
from roscert.geometry import Polar2D
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    load_params,
    params_sha256,
    params_toml,
    program_sha256,
)


def _json(capsys: pytest.CaptureFixture[str], argv: list[str], code: int = 0) -> dict[str, Any]:
    assert main(argv) == code
    data: dict[str, Any] = json.loads(capsys.readouterr().out)
    return data


def test_certify_json(capsys: pytest.CaptureFixture[str]) -> None:
    js = _json(capsys, ["certify", "icreate", "--target", "1,1", "--json"])
    assert js["label"] == "proved" and js["schema"] == "roscert.icreate-certificate/1"
    assert [(c["topic"], Q(c["delay"]), Q(c["linear"]), Q(c["angular"])) for c in js["commands"]] \
        == [("VELOCITY", Q(0), Q(0), Q(1, 2)), ("VELOCITY", Q(1571, 1000), Q(0), Q(0)),
            ("VELOCITY", Q(1), Q(1, 10), Q(0)), ("VELOCITY", Q(7071, 500), Q(0), Q(0))]
    for c in js["commands"]:
        for k in ("delay", "linear", "angular"):
            assert "." not in c[k]                      # exact rationals "p/q", never decimals
    for key, instant in (("final_box", "rest"), ("mt3_box", "mt3"), ("paper_box", "mt3")):
        box = js[key]
        assert box["instant"] == instant
        for coord in ("x", "y", "theta"):
            lo, hi = box[coord]
            exact = [Q(v) for v in box["exact"][coord]]
            assert Q(lo) <= exact[0] <= exact[1] <= Q(hi)        # decimals rounded outward
            assert len(lo.split(".")[1]) == 9
    assert js["program_sha256"] == program_sha256()
    assert js["params_sha256"] == params_sha256(DEFAULT_PARAMS)
    assert js["params"]["rotspeed"] == "1/2" and isinstance(js["seconds"], float)
    assert js["roscert_version"] and set(js["versions"]) == {"python-flint", "z3", "cvc5",
                                                             "numpy", "python"}
    created = datetime.datetime.fromisoformat(js["created"])
    assert created.utcoffset() == datetime.timedelta(0)
    assert abs((datetime.datetime.now(datetime.UTC) - created).total_seconds()) < 600


def test_certify_negative_target_text_and_report(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["certify", "icreate", "--target", "-1,1", "--report", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "iCreate go to (-1, 1): proved" in out
    assert "589/125" in out and "rest box [proved]" in out and "paper box at mt3 [paper]" in out
    page = (tmp_path / "index.html").read_text()
    assert "data:image/png;base64," in page
    assert "adversarial (bang-bang corners + directed search)" in page    # the campaign's table
    assert "adversarial (bang-bang corners), exact engine" in page
    saved = json.loads((tmp_path / "certificate.json").read_text())
    assert saved["target"] == ["-1", "1"] and saved["label"] == "proved"
    # --target=X,Y and exact rational text give the same certificate numbers
    js = _json(capsys, ["certify", "icreate", "--target=-1,1", "--json"])
    js2 = _json(capsys, ["certify", "icreate", "--target", "-2/2,1.0", "--json"])
    assert js["final_box"]["exact"] == js2["final_box"]["exact"] == saved["final_box"]["exact"]


def test_simulate_exact_json(capsys: pytest.CaptureFixture[str]) -> None:
    js = _json(capsys, ["simulate", "icreate", "--target", "1,-1", "--runs", "6", "--plant",
                        "adversarial", "--seed", "3", "--json"])
    assert js["engine"] == "exact" and js["runs"] == 6 and js["seed"] == 3
    assert js["label"] == "tested" and js["escapes"] == js["undecided"] == 0
    assert js["spec_failures"] == 0 and js["certificate_label"] == "proved"
    box = js["proved_final_box"]["exact"]
    for coord in ("x", "y", "theta", "xp", "yp", "phi"):
        obs = js["observed"]["rest"][coord]
        assert float(Q(box[coord][0])) <= obs["min"] <= obs["max"] <= float(Q(box[coord][1]))
        assert js["tightness"]["rest"][coord] >= 1
    assert set(js["observed"]) == {"rest", "mt3"}


def test_simulate_vectorised_text(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "icreate", "--target", "1,1", "--runs", "3000", "--plant",
                 "adversarial", "--engine", "vectorised"]) == 0
    out = capsys.readouterr().out
    assert "observed min" in out and "no run left the proved box [tested]" in out
    assert "3000 + 416 directed adversarial runs (vectorised engine)" in out


def test_simulate_on_a_cluster_equals_single_process(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["simulate", "icreate", "--target", "1,1", "--runs", "4", "--plant", "random",
            "--seed", "5", "--json"]
    one, two = _json(capsys, argv), _json(capsys, [*argv, "--workers", "2"])
    for d in (one, two):
        for k in ("seconds", "runs_per_second"):
            d.pop(k)
        d["proved_final_box"].pop("seconds", None)
    assert one == two


def test_params_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params", "icreate"]) == 0
    text = capsys.readouterr().out
    assert text == params_toml(DEFAULT_PARAMS)
    raw = tomllib.loads(text)
    assert raw["motor_prec"] == {"kind": "wheels", "wheel_base": "13/50", "rho": "1/50"}
    for line in text.splitlines():                      # every key is documented above it
        if "=" in line and not line.startswith("#"):
            assert text.splitlines()[text.splitlines().index(line) - 1].startswith("#"), line
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert params_sha256(load_params(f)) == params_sha256(DEFAULT_PARAMS)
    js = _json(capsys, ["certify", "icreate", "--target", "1,1", "--params", str(f), "--json"])
    assert js["params_sha256"] == params_sha256(DEFAULT_PARAMS)
    js = _json(capsys, ["params", "icreate", "--json"])
    assert js["delay"] == "1" and js["motor_prec"]["kind"] == "affine"


def test_params_kinds(tmp_path: Path) -> None:
    base = params_toml(DEFAULT_PARAMS).split("[motor_prec]")[0]
    f = tmp_path / "p.toml"
    f.write_text(base + '[motor_prec]\nkind = "affine"\nlin_per_lin = "1/50"\n'
                 'lin_per_ang = "13/5000"\nang_per_lin = "2/13"\nang_per_ang = "1/50"\n')
    assert params_sha256(load_params(f)) == params_sha256(DEFAULT_PARAMS)
    f.write_text(base + '[motor_prec]\nkind = "table"\ntable = [["0", "0", "0", "0"], '
                 '["0", "1/2", "1/1000", "1/100"], ["1/10", "0", "1/500", "1/65"], '
                 '["0", "-1/2", "1/1000", "1/100"]]\n')
    p = load_params(f)
    assert p.eps(Polar2D(Q(1, 10), Q(0))) == (Q(1, 500), Q(1, 65))
    assert params_toml(p).count("[") >= 5 and params_sha256(load_params(f)) == params_sha256(p)


# -- bad input -----------------------------------------------------------------------------------

TARGETS = [
    ("nan,1", "--target X", "finite"), ("1,inf", "--target Y", "finite"),
    ("-Infinity,1", "--target X", "finite"), ("abc,1", "--target X", "not a rational number"),
    ("1/0,1", "--target X", "not a rational number"), ("1", "--target", "two numbers"),
    ("1,2,3", "--target", "two numbers"), (",", "--target X", "not a rational number"),
    ("5.01,0", "--target X", "outside the workspace"), ("0,-6", "--target Y", "workspace"),
    ("1e400,0", "--target X", "outside the workspace"), ("0,0", "--target", "nztp"),
    ("0.0,-0/3", "--target", "start"), ("1" * 41 + ",1", "--target X", "characters"),
]


def _error_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("roscert: error:") and err.count("\n") == 1, err
    assert "Traceback" not in err and captured.out == ""
    return err


@pytest.mark.parametrize(("text", "field", "fragment"), TARGETS)
@pytest.mark.parametrize("command", ["certify", "simulate"])
def test_bad_targets(command: str, text: str, field: str, fragment: str,
                     capsys: pytest.CaptureFixture[str]) -> None:
    err = _error_line(capsys, [command, "icreate", f"--target={text}"])
    assert field in err and fragment in err and "allowed:" in err and "[-5, 5]" in err


def _file(tmp_path: Path, text: str) -> str:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    return str(f)


_OK = params_toml(DEFAULT_PARAMS)
PARAMS = [
    ("missing", _OK.replace('delay = "1"\n', ""), "delay", "missing key"),
    ("missing motor key", _OK.replace('rho = "1/50"\n', ""), "motor_prec.rho", "missing key"),
    ("unknown", _OK.replace('delay = "1"', 'delay = "1"\nspeed = "1"'), "speed", "unknown key"),
    ("unknown motor key", _OK.replace('rho = "1/50"', 'rho = "1/50"\ngain = "2"'),
     "motor_prec.gain", "unknown key"),
    ("float", _OK.replace('rotspeed = "1/2"', "rotspeed = 0.5"), "rotspeed", "TOML float"),
    ("bool", _OK.replace('rotspeed = "1/2"', "rotspeed = true"), "rotspeed", "boolean"),
    ("text", _OK.replace('rotspeed = "1/2"', 'rotspeed = "fast"'), "rotspeed", "not a rational"),
    ("list", _OK.replace('rotspeed = "1/2"', "rotspeed = [1, 2]"), "rotspeed", "must be a rational"),
    ("non-integer", _OK.replace("del_res = 1000", 'del_res = "1/2"'), "del_res", "not an integer"),
    ("zero", _OK.replace("del_res = 1000", "del_res = 0"), "del_res", "positive integer"),
    ("negative", _OK.replace('reac_time = "1/10"', 'reac_time = "-1/10"'), "reac_time", ">= 0"),
    ("positive", _OK.replace('linspeed = "1/10"', 'linspeed = "0"'), "linspeed", "> 0"),
    ("delayLargeEnough", _OK.replace('delay = "1"', 'delay = "1/10"'), "delay", "delayLargeEnough"),
    ("speedTransErrTrans", _OK.replace('rho = "1/50"', 'rho = "2"'), "motor_prec",
     "speedTransErrTrans"),
    ("kind", _OK.replace('kind = "wheels"', 'kind = "magic"'), "motor_prec.kind", "unknown"),
    ("motorPrec0", _OK.split("[motor_prec]")[0] + '[motor_prec]\nkind = "table"\n'
     'table = [["0", "1/2", "0", "0"]]\n', "motor_prec", "not known for the command"),
    ("syntax", _OK.replace('delay = "1"', "delay = "), "params", "not valid TOML"),
]


@pytest.mark.parametrize(("name", "text", "field", "fragment"), PARAMS, ids=[p[0] for p in PARAMS])
def test_bad_params_files(name: str, text: str, field: str, fragment: str, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    err = _error_line(capsys, ["certify", "icreate", "--target", "1,1", "--params",
                               _file(tmp_path, text)])
    assert f"{field}:" in err or f"{field} " in err, err
    assert fragment in err and "(allowed:" in err and "bad.toml" in err


def test_target_breaking_an_assumption_of_these_params(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """ThetaErrLe90 depends on the target: large actuation errors allow only near targets."""
    text = _OK.replace('rho = "1/50"', 'rho = "1/5"')
    err = _error_line(capsys, ["certify", "icreate", "--target", "5,5", "--params",
                               _file(tmp_path, text)])
    assert "ThetaErrLe90" in err and "target" in err and "allowed:" in err


def test_missing_params_file_and_bad_runs(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error_line(capsys, ["certify", "icreate", "--target", "1,1", "--params",
                               "/nonexistent/p.toml"])
    assert "cannot read" in err and "params" in err
    err = _error_line(capsys, ["simulate", "icreate", "--target", "1,1", "--runs", "0"])
    assert "--runs" in err and "integer 1..10000000" in err
    err = _error_line(capsys, ["simulate", "icreate", "--target", "1,1", "--seed", "-2"])
    assert "--seed" in err


def test_no_traceback_in_a_real_process() -> None:
    proc = subprocess.run([sys.executable, "-m", "roscert", "certify", "icreate", "--target",
                           "nan,1"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "--target X = 'nan' is not a finite number" in proc.stderr
