"""``roscert params icreate|train|pair`` print complete, commented TOML files that the examples'
``--params`` read back to the defaults, and a mutant written from them is certified as such."""

from __future__ import annotations

import json
import tomllib
from dataclasses import fields
from pathlib import Path

import pytest

from roscert.cli import main
from roscert.errors import InputError
from roscert.robots.icreate import DEFAULT_PARAMS
from roscert.robots.icreate import load_params as load_icreate
from roscert.robots.pair import PAIR_KEYS, PairParams
from roscert.robots.pair import load_params as load_pair
from roscert.robots.train import TrainParams
from roscert.robots.train import load_params as load_train
from roscert.robots.train._paramsfile import KEYS as TRAIN_KEYS


def _printed(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main(["params", *argv]) == 0
    return capsys.readouterr().out


def _file(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(("robot", "load", "default"), [
    ("icreate", load_icreate, DEFAULT_PARAMS), ("train", load_train, TrainParams()),
    ("pair", load_pair, PairParams())])
def test_each_printed_file_reads_back_to_the_defaults(
        robot: str, load: object, default: object, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    text = _printed(capsys, robot)
    assert load(_file(tmp_path, f"{robot}.toml", text)) == default  # type: ignore[operator]
    # every key has a comment line just above it, in words, not a Python name
    lines = text.splitlines()
    for i, ln in enumerate(lines):
        if " = " in ln and not ln.startswith("#"):
            assert lines[i - 1].startswith("# "), ln
    assert "MOTOR_PREC_KEYS" not in text and "KEYS" not in text
    assert json.loads(_printed(capsys, robot, "--json"))


def test_every_train_parameter_is_documented_and_printed(capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    names = {f.name for f in fields(TrainParams)}
    assert set(TRAIN_KEYS) == names
    assert set(tomllib.loads(_printed(capsys, "train"))["train"]) == names


def test_the_pair_file_has_every_icreate_key_and_its_own_table(
        capsys: pytest.CaptureFixture[str]) -> None:
    raw = tomllib.loads(_printed(capsys, "pair"))
    assert set(raw.pop("pair")) == set(PAIR_KEYS)
    assert set(raw) == set(tomllib.loads(_printed(capsys, "icreate")))


def test_a_train_mutant_from_the_printed_file_is_read(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    text = _printed(capsys, "train").replace("alert_dist = 16", "alert_dist = 7")
    assert load_train(_file(tmp_path, "mutant.toml", text)) == TrainParams(alert_dist=7)


def test_a_pair_mutant_that_does_not_wait_is_refuted(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    text = _printed(capsys, "pair").replace('wait = "certified"', "wait = 0")
    path = _file(tmp_path, "mutant.toml", text)
    assert load_pair(path).wait == 0
    assert main(["certify", "pair", "--params", str(path), "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["label"] == "refuted"


def test_bad_pair_files_name_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = _printed(capsys, "pair")
    cases = {"wait": good.replace('wait = "certified"', 'wait = "-1"'),
             "clearance": good.replace('clearance = "1/10"', "clearance = 0.1"),
             "pair.extra": good + "extra = 1\n",
             "pair": good.replace("[pair]", "[pear]")}
    for field, text in cases.items():
        with pytest.raises(InputError) as exc:
            load_pair(_file(tmp_path, "bad.toml", text))
        assert field in str(exc.value), (field, str(exc.value))
    assert main(["certify", "pair", "--params", str(_file(tmp_path, "b.toml", cases["wait"]))]) == 2
