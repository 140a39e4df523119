"""Checks of the integer options several commands share (``--runs``, ``--seed``, ``--count``, …):
one message format, naming the option and the allowed range, for every command."""

from __future__ import annotations

from typing import Any, Protocol

from roscert.errors import InputError

MAX_RUNS = 10_000_000
"""Largest accepted number of campaign runs (``--runs``, ``--campaign``, ``--exact-runs``): the
vectorised engine does about 3·10⁴ runs/s, so 10⁷ runs already take minutes; beyond that a typo
(an extra digit) would otherwise run for days."""


def int_option(value: int, name: str, low: int, high: int | None = None) -> int:
    """``value`` if it is an integer in ``low..high`` (no upper end when ``high`` is None), else
    an :class:`~roscert.errors.InputError` naming the option ``name`` and the range."""
    allowed = f"integer >= {low}" if high is None else f"integer {low}..{high}"
    if isinstance(value, bool) or not isinstance(value, int) or value < low or (
            high is not None and value > high):
        raise InputError(f"{name} = {value} is out of range", field=name, allowed=allowed)
    return value


def check_runs(value: int, name: str = "--runs", low: int = 1) -> int:
    """A number of campaign runs: ``low..MAX_RUNS``."""
    return int_option(value, name, low, MAX_RUNS)


def check_seed(value: int, name: str = "--seed") -> int:
    """A campaign seed: an integer >= 0 (run ``i`` uses seed ``value + i``)."""
    return int_option(value, name, 0)


def print_json(data: object, *, ensure_ascii: bool = True) -> None:
    """Print ``data`` as the command's machine-readable output: indented JSON and a newline on
    stdout (the only thing a ``--json`` command writes there)."""
    import json
    import sys

    json.dump(data, sys.stdout, indent=2, ensure_ascii=ensure_ascii)
    sys.stdout.write("\n")


class _Certificate(Protocol):
    """What ``roscert certify`` prints: every robot's certificate (and ``docs/tutorial.md``'s)."""

    def summary(self) -> str: ...

    def to_json(self) -> dict[str, Any]: ...


def print_certificate(cert: _Certificate, files: list[str], *, as_json: bool,
                      files_under: tuple[str, ...] = ()) -> None:
    """Print a ``roscert certify`` result: with ``as_json`` the certificate's ``to_json()`` (the
    written picture ``files``, if any, added as ``"files"`` in the object reached by the keys
    ``files_under``), else its ``summary()`` and one ``wrote FILE`` line per picture."""
    if as_json:
        data = cert.to_json()
        if files:
            place = data
            for key in files_under:
                place = place[key]
            place["files"] = files
        print_json(data)
    else:
        print(cert.summary())
        for f in files:
            print(f"  wrote {f}")
