"""The pair's parameter file (TOML): the iCreate parameters both robots share (the keys of
``roscert params icreate``) plus a ``[pair]`` table with the coordinator's wait and the
clearance. ``roscert params pair`` prints the defaults; ``roscert certify pair --params FILE``
reads one."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert.errors import InputError
from roscert.inputs import parse_rational, parse_toml, read_input_text
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    ICreateParams,
    params_from_mapping,
)
from roscert.robots.icreate import params_json as icreate_params_json
from roscert.robots.icreate import params_toml as icreate_params_toml
from roscert.robots.pair._system import CLEARANCE

CERTIFIED = "certified"
"""``wait`` value meaning :func:`~roscert.robots.pair.certified_wait` of the iCreate parameters."""

PAIR_KEYS: dict[str, str] = {
    "wait": f's, >= 0, or "{CERTIFIED}" — how long the coordinator waits before sending B its '
            f'target ("{CERTIFIED}": certified_wait, computed from A\'s program; 0: the mutant)',
    "clearance": "m, > 0 — KeepApart: the two bodies never come closer than this",
}
"""Keys of the ``[pair]`` table."""


@dataclass(frozen=True)
class PairParams:
    """The pair's numbers: ``icreate`` (both robots), ``wait`` (seconds; ``None``: certified),
    ``clearance`` (metres)."""

    icreate: ICreateParams = DEFAULT_PARAMS
    wait: Fraction | None = None
    clearance: Fraction = CLEARANCE

    def __post_init__(self) -> None:
        if self.wait is not None and self.wait < 0:
            raise InputError(f"pair.wait must be >= 0, got {self.wait}", field="pair.wait",
                             allowed=f'seconds >= 0 or "{CERTIFIED}"')
        if self.clearance <= 0:
            raise InputError(f"pair.clearance must be > 0, got {self.clearance}",
                             field="pair.clearance", allowed="metres > 0")


def _rational(raw: Any, name: str) -> Fraction:
    if isinstance(raw, bool) or not isinstance(raw, int | str):
        raise InputError(f"{name} = {raw!r} is not exact", field=name,
                         allowed='an integer or a string such as "1/2" (no TOML floats)')
    return Fraction(raw) if isinstance(raw, int) else parse_rational(raw, name, "rational")


def params_from_toml(text: str, source: str = "<params>") -> PairParams:
    """Parse a pair parameter file's text; ``source`` names it in errors."""
    raw = parse_toml(text, source, field="params",
                     allowed="a TOML file as printed by `roscert params pair`")
    table = raw.pop("pair", None)
    if not isinstance(table, dict):
        raise InputError(f"{source}: the [pair] table is missing", field="pair",
                         allowed="a [pair] table with " + ", ".join(PAIR_KEYS))
    for k in table:
        if k not in PAIR_KEYS:
            raise InputError(f"{source}: pair.{k}: unknown key", field=f"pair.{k}",
                             allowed=", ".join(f"pair.{e}" for e in PAIR_KEYS))
    for k in PAIR_KEYS:
        if k not in table:
            raise InputError(f"{source}: pair.{k}: missing key", field=f"pair.{k}",
                             allowed=PAIR_KEYS[k])
    w = table["wait"]
    try:
        wait = None if w == CERTIFIED else _rational(w, "pair.wait")
        return PairParams(params_from_mapping(raw, source), wait,
                          _rational(table["clearance"], "pair.clearance"))
    except InputError as exc:
        if str(exc).startswith(source):
            raise
        raise type(exc)(f"{source}: {exc}", field=exc.field, allowed=exc.allowed) from None


def load_params(path: str | Path) -> PairParams:
    """Read a pair parameter file (TOML, every key given)."""
    p = Path(path)
    text = read_input_text(p, field="--params", allowed="a readable UTF-8 TOML file")
    return params_from_toml(text, str(p))


def params_toml(params: PairParams | None = None) -> str:
    """``params`` (default: ``PairParams()``) as a commented TOML file with every key, which
    :func:`load_params` reads back to equal parameters."""
    p = PairParams() if params is None else params
    wait = f'"{CERTIFIED}"' if p.wait is None else f'"{p.wait}"'
    return "\n".join([
        "# roscert two-robot pair parameters (docs/tutorial.md; robots/pair).",
        "# Every key is required. Numbers are exact: integers or strings like \"1/2\".",
        "# Both robots use the iCreate parameters below (the keys of `roscert params icreate`).",
        "", icreate_params_toml(p.icreate, header=False).rstrip("\n"), "",
        "[pair]", f"# {PAIR_KEYS['wait']}", f"wait = {wait}", f"# {PAIR_KEYS['clearance']}",
        f'clearance = "{p.clearance}"']) + "\n"


def params_json(params: PairParams | None = None) -> dict[str, Any]:
    """``params`` (default: ``PairParams()``) as JSON: the iCreate's and the ``pair`` table."""
    p = PairParams() if params is None else params
    return {"icreate": icreate_params_json(p.icreate),
            "pair": {"wait": CERTIFIED if p.wait is None else str(p.wait),
                     "clearance": str(p.clearance)}}
