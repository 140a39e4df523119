"""Every reader of a file a user names (or a certificate names) answers a path that cannot be
read — missing, a directory, a FIFO or a device, a NUL byte in the name, not UTF-8 — with one ``InputError`` line
naming the path, never a Python exception. A NUL byte in a path raises ``ValueError`` in
``open``: the cli fuzz surface hit it in its own harness, and the review that followed found
that a certificate whose ``origin.path`` holds one crashed ``check-cert``; all readers now go
through ``roscert._io.read_input_*``."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from roscert.errors import InputError
from roscert.integrity import load_json
from roscert.loe import read_jsonl, recover_jsonl
from roscert.robots import train
from roscert.robots.icreate import load_certificate
from roscert.robots.icreate import load_params as load_icreate_params
from roscert.ros import read_bag, read_odometry_jsonl

READERS: dict[str, Callable[[str], Any]] = {
    "train params": train.load_params, "icreate params": load_icreate_params,
    "certificate": load_json, "icreate certificate": load_certificate,
    "trace": read_jsonl, "recovered trace": recover_jsonl, "odometry": read_odometry_jsonl,
}


def test_a_bag_that_is_a_fifo_is_refused_not_waited_for(tmp_path: Path) -> None:
    fifo = tmp_path / "run.bag"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        read_bag(fifo)


def _paths(tmp: Path) -> dict[str, tuple[str, str]]:
    binary = tmp / "binary.bin"
    binary.write_bytes(b"\xff\xfe\x00 not text")
    fifo = tmp / "fifo.py"
    if not fifo.exists():
        os.mkfifo(fifo)
    return {"missing": (str(tmp / "nope"), "No such file or directory"),
            "directory": (str(tmp), "not a regular file"),
            # a FIFO without a writer would block the open, /dev/zero would never end
            "FIFO": (str(fifo), "not a regular file"), "device": ("/dev/zero", "not a regular file"),
            "NUL byte": (f"{tmp}/a\x00b", "the path contains a NUL byte"),
            "binary": (str(binary), "")}


@pytest.mark.parametrize("reader", sorted(READERS))
def test_an_unreadable_path_is_one_clear_line(reader: str, tmp_path: Path) -> None:
    for case, (path, why) in _paths(tmp_path).items():
        with pytest.raises(InputError) as exc:
            READERS[reader](path)
        msg = str(exc.value)
        assert "\n" not in msg and repr(path)[1:-1] in msg, (case, msg)
        assert why in msg, (case, msg)

