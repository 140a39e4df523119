"""``roscert simulate train --scheduler ADDR`` returns what the single-process run returns."""

from __future__ import annotations

import json
from typing import Any

import pytest

from roscert.cli import main


def _simulate(capsys: pytest.CaptureFixture[str], *extra: str) -> dict[str, Any]:
    assert main(["simulate", "train", "--runs", "5", "--plant", "random", "--seed", "3",
                 "--json", *extra]) == 0
    data: dict[str, Any] = json.loads(capsys.readouterr().out)
    data.pop("runs_per_second")
    return data


def test_train_campaign_on_cluster_equals_single_process(client: Any,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    one = _simulate(capsys)
    two = _simulate(capsys, "--scheduler", client.scheduler.address)
    assert [r["seed"] for r in one["runs"]] == [3, 4, 5, 6, 7]
    assert one == two


def test_workers_and_scheduler_are_exclusive(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "train", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])
    assert exc.value.code == 2
    assert "not allowed with" in capsys.readouterr().err
