"""iCreate parameter files (TOML): :func:`load_params` reads one, :func:`params_toml` writes one
(``roscert params icreate`` prints the defaults to start from).

A file gives **every** key of :data:`KEYS` and of its ``[motor_prec]`` table — a missing key, an
unknown key, a wrong type or a value that breaks an assumption is an
:class:`~roscert.errors.InputError` (:class:`~roscert.errors.AssumptionError`) naming the key and
the allowed range; nothing is defaulted or clamped silently. Numbers are exact rationals: a TOML
integer, or a string such as ``"1/2"``, ``"0.005"`` or ``"1e-3"`` (read exactly). TOML floats are
refused, because ``0.1`` in binary is not 1/10.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert.errors import InputError
from roscert.inputs import parse_rational, parse_toml, read_input_text
from roscert.robots.icreate._params import (
    DEFAULT_PARAMS,
    AffineMotorPrec,
    ICreateParams,
    TableMotorPrec,
)

KEYS: dict[str, str] = {
    "rotspeed": "rad/s, > 0 — turning speed (ROSCoq rotspeed)",
    "linspeed": "m/s, > 0 — driving speed (ROSCoq linspeed, paper: speed)",
    "del_res": "integer >= 1 — the program's delays have denominator del_res (delRes; 1000 = ms)",
    "del_eps": "> 0 — precision of tapprox's real-to-integer approximation (delEps)",
    "delay": "s, > reac_time + 2(send_time_acc + deliv_delay_var) — pause between stopping the "
             "turn and driving (delay; delayLargeEnough)",
    "reac_time": "s, >= 0 — the robot obeys a command within this time (reacTime)",
    "proc_time": "s, >= 0 — the controller's nominal processing time (procTime)",
    "send_time_acc": "s, > 0 — sends happen within this of their nominal time (sendTimeAcc)",
    "expected_deliv_delay": "s, > 0 — nominal delivery delay (expectedDelivDelay)",
    "deliv_delay_var": "s, > 0 — every delivery delay is within this of the nominal one "
                       "(delivDelayVar)",
    "min_gap": "s, > 0 — events at one location are at least this far apart (network model)",
    "motor_prec": "table — actuation accuracy per command (motorPrec): its kind and that "
                  "kind's keys, below",
}
"""Every top-level key of a parameter file, with its unit and allowed range."""

MOTOR_PREC_KEYS: dict[str, dict[str, str]] = {
    "wheels": {"wheel_base": "m, > 0 — distance between the two wheels",
               "rho": ">= 0 — each wheel's speed is within rho·|its set point|"},
    "affine": {"lin_per_lin": ">= 0 — ε_v per m/s of |v|", "lin_per_ang": ">= 0 — ε_v per rad/s "
               "of |ω|", "ang_per_lin": ">= 0 — ε_ω per m/s of |v|",
               "ang_per_ang": ">= 0 — ε_ω per rad/s of |ω|"},
    "table": {"table": "list of [v, ω, ε_v, ε_ω] rows (m/s, rad/s) — one per command used, "
                       "including [0, 0, 0, 0]"},
}
"""``[motor_prec]`` keys besides ``kind`` for each ``kind``: ``wheels`` (a differential drive,
:meth:`AffineMotorPrec.from_wheels`), ``affine`` (:class:`AffineMotorPrec`) or ``table``
(:class:`TableMotorPrec`)."""

_RATIONAL = "an integer or a string such as \"1/2\" or \"0.005\" (exact; no TOML floats)"


def _rational(value: Any, name: str) -> Fraction:
    if isinstance(value, bool):
        raise InputError(f"{name} must be a rational, got the boolean {value!r}", field=name,
                         allowed=_RATIONAL)
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, float):
        raise InputError(f"{name} = {value!r} is a TOML float; write it as a string "
                         f"(e.g. \"{value!r}\") so that it is read exactly", field=name,
                         allowed=_RATIONAL)
    if isinstance(value, str):
        return parse_rational(value, name, _RATIONAL)
    raise InputError(f"{name} must be a rational, got {type(value).__name__} {value!r}",
                     field=name, allowed=_RATIONAL)


def _integer(value: Any, name: str) -> int:
    q = _rational(value, name)
    if q.denominator != 1:
        raise InputError(f"{name} = {q} is not an integer", field=name, allowed="integer >= 1")
    return q.numerator


def _keys(table: Mapping[str, Any], expected: Mapping[str, str], where: str) -> None:
    for k in table:
        if k not in expected:
            raise InputError(f"{where}{k}: unknown key", field=f"{where}{k}",
                             allowed="keys " + ", ".join(f"{where}{e}" for e in expected))
    for k in expected:
        if k not in table:
            raise InputError(f"{where}{k}: missing key", field=f"{where}{k}",
                             allowed=expected[k])


def _motor_prec(raw: Any) -> Any:
    if not isinstance(raw, Mapping):
        raise InputError(f"motor_prec must be a table ([motor_prec]), got {raw!r}",
                         field="motor_prec", allowed="a TOML table with kind = "
                                                     + " | ".join(MOTOR_PREC_KEYS))
    kind = raw.get("kind")
    if not isinstance(kind, str) or kind not in MOTOR_PREC_KEYS:
        raise InputError(f"motor_prec.kind = {kind!r} is unknown or missing", field="motor_prec.kind",
                         allowed=", ".join(repr(k) for k in MOTOR_PREC_KEYS))
    expected = {"kind": "the model", **MOTOR_PREC_KEYS[kind]}
    _keys(raw, expected, "motor_prec.")
    if kind == "wheels":
        return AffineMotorPrec.from_wheels(_rational(raw["wheel_base"], "motor_prec.wheel_base"),
                                           _rational(raw["rho"], "motor_prec.rho"))
    if kind == "affine":
        return AffineMotorPrec(*(_rational(raw[k], f"motor_prec.{k}")
                                 for k in MOTOR_PREC_KEYS["affine"]))
    rows = raw["table"]
    if not isinstance(rows, list) or not rows:
        raise InputError("motor_prec.table must be a non-empty list of [v, ω, ε_v, ε_ω] rows",
                         field="motor_prec.table", allowed=MOTOR_PREC_KEYS["table"]["table"])
    table: dict[tuple[Fraction, Fraction], tuple[Fraction, Fraction]] = {}
    for i, row in enumerate(rows):
        name = f"motor_prec.table[{i}]"
        if not isinstance(row, list) or len(row) != 4:
            raise InputError(f"{name} must be [v, ω, ε_v, ε_ω], got {row!r}", field=name,
                             allowed="4 rationals (m/s, rad/s, m/s, rad/s)")
        v, w, ev, ew = (_rational(x, name) for x in row)
        if ev < 0 or ew < 0:
            raise InputError(f"{name}: accuracies must be >= 0, got ({ev}, {ew})", field=name,
                             allowed="ε_v >= 0 and ε_ω >= 0")
        if (v, w) in table:
            raise InputError(f"{name}: the command ({v}, {w}) is listed twice", field=name,
                             allowed="one row per command")
        table[(v, w)] = (ev, ew)
    return TableMotorPrec(table)


def params_from_toml(text: str, source: str = "<params>") -> ICreateParams:
    """Parse a parameter file's text (see the module notes); ``source`` names it in errors."""
    return params_from_mapping(parse_toml(text, source, field="params", allowed=(
        "a TOML file as printed by `roscert params icreate`")), source)


def params_from_mapping(raw: Mapping[str, Any], source: str = "<params>") -> ICreateParams:
    """Parameters from a parsed parameter file (every key of :data:`KEYS`, nothing else)."""
    try:
        _keys(raw, KEYS, "")
        values: dict[str, Any] = {"del_res": _integer(raw["del_res"], "del_res"),
                                  "motor_prec": _motor_prec(raw["motor_prec"])}
        for k in KEYS:
            if k not in values:
                values[k] = _rational(raw[k], k)
        return ICreateParams(**values)
    except InputError as exc:
        # one line naming the file, the key and the allowed range; the class (e.g.
        # AssumptionError) is kept
        raise type(exc)(f"{source}: {exc}", field=exc.field, allowed=exc.allowed) from None


def load_params(path: str | Path) -> ICreateParams:
    """Read an iCreate parameter file (TOML, every key given; see the module notes)."""
    p = Path(path)
    text = read_input_text(p, field="params", allowed="a readable UTF-8 TOML file")
    return params_from_toml(text, str(p))


def _wheels(mp: AffineMotorPrec) -> tuple[Fraction, Fraction] | None:
    """``(wheel_base, rho)`` if ``mp`` is exactly ``AffineMotorPrec.from_wheels`` of them."""
    rho = mp.lin_per_lin
    if rho <= 0 or mp.ang_per_ang != rho or mp.lin_per_ang <= 0:
        return None
    b = 2 * mp.lin_per_ang / rho
    return (b, rho) if mp.ang_per_lin == 2 * rho / b else None


def _toml_str(q: Fraction | int) -> str:
    return f"\"{Fraction(q)}\""


def params_toml(params: ICreateParams = DEFAULT_PARAMS, *, header: bool = True) -> str:
    """The parameters as a commented TOML file that :func:`load_params` reads back to equal
    parameters (``motor_prec`` as ``wheels`` when it is a wheel model, else ``affine`` or
    ``table``; a ``motor_prec`` given as an arbitrary function cannot be written).
    ``header=False`` leaves out the file's opening comment (for files that embed these keys)."""
    lines = ["# roscert iCreate parameters (spec §2.3; docs/icreate-bounds.md justifies the "
             "defaults).",
             "# Every key is required. Numbers are exact: integers or strings like \"1/2\" or "
             "\"0.005\".", ""] if header else []
    for k, doc in KEYS.items():
        if k == "motor_prec":
            continue
        v = getattr(params, k)
        value = str(v) if k == "del_res" else _toml_str(v)
        lines.append(f"# {doc}")
        lines.append(f"{k} = {value}")
    mp = params.motor_prec
    kinds = "# the model: " + " | ".join(f'"{k}"' for k in MOTOR_PREC_KEYS)
    lines += ["", f"# motor_prec: {KEYS['motor_prec']}", "[motor_prec]", kinds]
    if isinstance(mp, AffineMotorPrec):
        wheels = _wheels(mp)
        kind = "wheels" if wheels is not None else "affine"
        lines.append(f"kind = \"{kind}\"")
        vals = dict(zip(MOTOR_PREC_KEYS["wheels"], wheels, strict=True)) if wheels else {
            k: getattr(mp, k) for k in MOTOR_PREC_KEYS["affine"]}
        for k, v in vals.items():
            lines.append(f"# {MOTOR_PREC_KEYS[kind][k]}")
            lines.append(f"{k} = {_toml_str(v)}")
    elif isinstance(mp, TableMotorPrec):
        lines.append("kind = \"table\"")
        lines.append(f"# {MOTOR_PREC_KEYS['table']['table']}")
        rows = ", ".join("[" + ", ".join(_toml_str(x) for x in (*cmd, *eps)) + "]"
                         for cmd, eps in mp.table.items())
        lines.append(f"table = [{rows}]")
    else:
        raise InputError(f"motor_prec {mp!r} is a function and cannot be written to TOML",
                         field="motor_prec", allowed="AffineMotorPrec or TableMotorPrec")
    return "\n".join(lines) + "\n"
