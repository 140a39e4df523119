"""Every input surface of roscert as a fuzz target: a hypothesis strategy of inputs, a function
feeding one input through the real code, and a corpus format.

The contract checked for every input (:func:`check_one`):

* the call returns normally, or raises a :class:`~roscert.errors.RoscertError` whose message is
  one non-empty line (for the CLI: exit code 0, 1 or 2, and a non-zero exit prints exactly one
  ``roscert: …`` line on stderr);
* anything else — ``KeyError``, ``RecursionError``, ``UnicodeDecodeError``, a library's own
  exception — is a **crash**;
* the answer comes within ``deadline`` seconds (a SIGALRM interrupts runaway Python code; time
  spent inside one C call is measured afterwards) — otherwise a **hang**.

Used by ``tests/fuzz/test_fuzz.py`` (a small sample in CI, and the corpus replay) and by
``benchmarks/fuzz_all.py`` (the 100,000-input campaign).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import random
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

from roscert._io import read_input_text
from roscert._timelimit import time_limit
from roscert.errors import RoscertError

CORPUS = Path(__file__).resolve().parents[1] / "corpus"
sys.path.insert(0, str(Path(__file__).resolve().parent))
import hostile  # noqa: E402 — the hostile families (issue 15), beside this file


class Hang(BaseException):
    """Raised when the time limit expires: a BaseException so no ``except Exception`` swallows
    it."""


@dataclass
class Outcome:
    kind: str  # "accepted", "rejected", "crash", "hang"
    seconds: float
    detail: str = ""


@dataclass
class Surface:
    """One input surface: ``strategy`` generates inputs, ``run`` feeds one (returning normally or
    raising ``RoscertError``), ``dump``/``load`` convert an input to corpus bytes and back,
    ``suffix`` is the corpus file extension."""

    name: str
    strategy: st.SearchStrategy[Any]
    run: Callable[[Any], None]
    dump: Callable[[Any], bytes]
    load: Callable[[bytes], Any]
    suffix: str
    deadline: float = 2.0


def one_line(msg: str) -> bool:
    return bool(msg.strip()) and "\n" not in msg.strip()


def check_one(surface: Surface, x: Any, *, slack: float = 1.0) -> Outcome:
    """Feed ``x`` to ``surface`` and classify the result (module docstring). ``slack``
    multiplies the surface's deadline: the test suite runs on loaded shared machines, where a
    re-run that takes 1.5 s alone takes several (a hang never answers at all); the campaigns of
    ``benchmarks/fuzz_all.py`` keep the deadlines as they are."""
    t0 = time.perf_counter()
    deadline = surface.deadline * slack
    try:
        limit = deadline * 1.5
        with time_limit(limit, lambda: Hang(f"no answer within {limit} s")):
            surface.run(x)
        kind, detail = "accepted", ""
    except RoscertError as exc:
        msg = str(exc)
        kind = "rejected" if one_line(msg) else "crash"
        detail = "" if kind == "rejected" else f"multi-line or empty error: {msg!r}"
    except Hang as exc:
        kind, detail = "hang", str(exc)
    except BaseException as exc:  # noqa: BLE001 — every other exception is what we hunt
        kind = "crash"
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        detail += "\n" + "".join(traceback.format_tb(exc.__traceback__)[-3:])
    dt = time.perf_counter() - t0
    if kind != "hang" and dt > deadline:
        kind, detail = "hang", f"answered after {dt:.2f} s > deadline {deadline} s"
    return Outcome(kind, dt, detail)


def save_to_corpus(surface: Surface, x: Any, tag: str, root: Path = CORPUS) -> Path:
    data = surface.dump(x)
    d = root / surface.name
    d.mkdir(parents=True, exist_ok=True)
    p = d / f"{tag}-{hashlib.sha256(data).hexdigest()[:12]}{surface.suffix}"
    p.write_bytes(data)
    return p


def corpus_files(name: str, root: Path = CORPUS) -> list[Path]:
    d = root / name
    return sorted(p for p in d.iterdir() if p.is_file()) if d.is_dir() else []


# ---------------------------------------------------------------------------------------------
# shared pieces

def _mutate(data: bytes, ops: list[tuple[int, int, int]]) -> bytes:
    """Apply byte-level mutations (op, position, value): flip, insert, delete, truncate, dup."""
    b = bytearray(data)
    for op, pos, val in ops:
        if not b:
            b.append(val)
            continue
        i = pos % len(b)
        if op == 0:
            b[i] ^= 1 << (val % 8)
        elif op == 1:
            b.insert(i, val)
        elif op == 2:
            del b[i:i + 1 + val % 8]
        elif op == 3:
            del b[i:]
        elif op == 4:
            b[i:i] = b[i:i + 1 + val % 32]
        else:
            b[i] = val
    return bytes(b)


_OPS = st.lists(st.tuples(st.integers(0, 5), st.integers(0, 10**6), st.integers(0, 255)),
                min_size=1, max_size=8)


def mutated(seeds: list[bytes]) -> st.SearchStrategy[bytes]:
    return st.tuples(st.sampled_from(seeds), _OPS).map(lambda t: _mutate(t[0], t[1]))


_TMP = Path(tempfile.mkdtemp(prefix="roscert-fuzz-"))


def _tmp(name: str) -> Path:
    return _TMP / f"{os.getpid()}-{threading.get_ident()}-{name}"


def _sometimes_mutated(draw: Any, text: str, one_in: int) -> str:
    """``text``, or (about one time in ``one_in``) its UTF-8 bytes mutated by :func:`_mutate`."""
    if draw(st.integers(0, one_in - 1)) == 0:
        text = _mutate(text.encode(), draw(_OPS)).decode("utf-8", "replace")
    return text


def _load_text(text: str, name: str, load: Callable[[Path], object]) -> None:
    """Feed ``text`` to a file loader: written to the scratch file ``name``, then ``load``ed."""
    p = _tmp(name)
    p.write_text(text, encoding="utf-8")
    load(p)


# JSON values of every shape, including the awkward ones
_json_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30),
                          st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=12),
                          st.sampled_from(["1/2", "-3/4", "0", "1/0", "p/q", "1e5", " 1/2",
                                           "9" * 5000, "-0/1", "+1/2"]))
_json_values = st.recursive(_json_scalars, lambda c: st.lists(c, max_size=3)
                            | st.dictionaries(st.text(max_size=6), c, max_size=3), max_leaves=6)


# ---------------------------------------------------------------------------------------------
# expressions: roscert.reals.parse_expr, evaluated to 6 digits

_FUNCS = ["sqrt", "exp", "log", "ln", "sin", "cos", "tan", "atan", "asin", "acos", "sinh", "cosh",
          "tanh", "asinh", "atanh", "abs", "atan2", "min", "max", "foo", "pi", "e", "sqrt2"]
_numbers = st.one_of(st.integers(0, 10**25).map(str),
                     st.tuples(st.integers(0, 999), st.integers(0, 999)).map(lambda t: f"{t[0]}.{t[1]}"),
                     st.tuples(st.integers(0, 99), st.integers(-400, 400)).map(lambda t: f"{t[0]}e{t[1]}"),
                     st.sampled_from(["0", "1e100000", "1e-100000", "1e100001", "1.", ".5", ".", "1e",
                                      "0.0000", "1E+3", "10"]))


def _extend(c: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    return st.one_of(
        st.tuples(c, st.sampled_from(["+", "-", "*", "/", "^", "**", " ", ",", "//"]), c)
        .map(lambda t: f"{t[0]}{t[1]}{t[2]}"),
        st.tuples(st.sampled_from(_FUNCS), st.lists(c, max_size=3))
        .map(lambda t: f"{t[0]}({','.join(t[1])})"),
        c.map(lambda s: f"({s})"), c.map(lambda s: f"-{s}"))


_grammar = st.recursive(_numbers | st.sampled_from(["pi", "e", "x", "inf", "nan"]), _extend,
                        max_leaves=10)
EXPRESSIONS: st.SearchStrategy[str] = st.one_of(
    _grammar, _grammar, _grammar,
    st.text(alphabet="0123456789.eE+-*/^(), \tpisqrtexplogcosan_\x00é∞", max_size=40),
    st.integers(1, 300).map(lambda n: "(" * n + "1" + ")" * n),
    st.integers(1, 300).map(lambda n: "-" * n + "2"),
    st.integers(1, 60).map(lambda n: "^".join(["2"] * n)),
)


def _run_expr(text: str) -> None:
    from roscert.reals import approx, parse_expr

    v = parse_expr(text)
    q = approx(v, Fraction(1, 10**6))
    assert isinstance(q, Fraction)


def _hostile(name: str) -> st.SearchStrategy[Any]:
    """Inputs of the hostile families of ``name`` (:mod:`hostile`), one per drawn seed."""
    return st.integers(0, 2**32).map(
        lambda s: hostile.draw(name, random.Random(s), hostile_seeds))


EXPR = Surface("expr", st.one_of(EXPRESSIONS, _hostile("expr")), _run_expr, lambda s: s.encode("utf-8", "surrogatepass"),
               lambda b: b.decode("utf-8", "surrogatepass"), ".txt", deadline=5.0)


# ---------------------------------------------------------------------------------------------
# traces: JSON Lines -> Trace -> event axioms, and a write/read round trip of what was accepted

_HEADER = b'{"format": "roscert.trace", "version": 1}\n'


def _event_obj(i: int, kind: str = "send") -> dict[str, Any]:
    return {"loc": "ctrl" if kind == "send" else "motor", "index": i, "time": f"{i + 1}/2",
            "kind": kind, "start_index": 0 if kind == "send" else None,
            "cause": None if kind == "send" else ["ctrl", i], "topic": "cmd",
            "type": "fraction", "payload": f"-{i}/3", "delay": "1/10"}


def _trace_bytes(objs: list[Any], header: bytes = _HEADER) -> bytes:
    return header + b"".join(json.dumps(o).encode() + b"\n" for o in objs)


TRACE_SEEDS = [
    _trace_bytes([_event_obj(i) for i in range(3)] + [_event_obj(i, "receive") for i in range(3)]),
    _trace_bytes([{**_event_obj(0), "type": "Cart2D", "payload": {"x": "1/2", "y": "-1"}},
                  {**_event_obj(1), "type": "Polar2D", "payload": {"rad": "1", "theta": "1/7"}},
                  {**_event_obj(2), "loc": ["a", 1, True], "type": "str", "payload": "hé"}]),
    _HEADER,
]
_KEYS = list(_event_obj(0))
_event_like = st.fixed_dictionaries(
    {k: st.one_of(st.just(v), _json_values) for k, v in _event_obj(1, "receive").items()})
TRACES: st.SearchStrategy[bytes] = st.one_of(
    mutated(TRACE_SEEDS), mutated(TRACE_SEEDS),
    st.lists(_event_like, max_size=5).map(_trace_bytes),
    st.lists(st.dictionaries(st.sampled_from(_KEYS + ["extra"]), _json_values, max_size=11),
             max_size=3).map(_trace_bytes),
    st.binary(max_size=200), st.binary(max_size=60).map(lambda b: _HEADER + b),
    st.integers(1, 5000).map(lambda n: _HEADER + b"[" * n + b"\n"),
)


def _run_trace(data: bytes) -> None:
    from roscert.loe import (
        Trace,
        check_event_axioms,
        event_to_json,
        iter_jsonl_lines,
    )

    trace = Trace(iter_jsonl_lines(io.BytesIO(data), "<fuzz>"))
    check_event_axioms(trace, Fraction(1, 1000))
    again = Trace(iter_jsonl_lines(io.BytesIO(
        _trace_bytes([event_to_json(e) for e in trace])), "<again>"))
    assert again == trace, "write/read round trip changed the trace"


TRACE = Surface("trace", st.one_of(TRACES, _hostile("trace")), _run_trace, lambda b: b, lambda b: b, ".jsonl")


# ---------------------------------------------------------------------------------------------
# bags: rosbag1 .bag and .mcap bytes, rosbag2 metadata

def _bag_seeds() -> dict[str, bytes]:
    from roscert.ros import BagMessage, write_bag

    msgs = [BagMessage("/cmd_vel", "geometry_msgs/Twist", 10 + i,
                       {"linear": {"x": i / 4, "y": 0.0, "z": 0.0},
                        "angular": {"x": 0.0, "y": 0.0, "z": -0.5}}) for i in range(3)]
    msgs.append(BagMessage("/goal", "geometry_msgs/PoseStamped", 20, {
        "header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "map"},
        "pose": {"position": {"x": 1.0, "y": 2.0, "z": 0.0},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}))
    out = {}
    d = Path(tempfile.mkdtemp(prefix="roscert-bagseed-"))
    for ext in (".bag", ".mcap"):
        write_bag(d / f"seed{ext}", msgs)
        out[ext] = (d / f"seed{ext}").read_bytes()
    write_bag(d / "seed2", msgs)
    out["metadata.yaml"] = (d / "seed2" / "metadata.yaml").read_bytes()
    out["db3"] = (d / "seed2" / "seed2.db3").read_bytes()
    return out


_BAG_SEEDS: dict[str, bytes] | None = None


def bag_seeds() -> dict[str, bytes]:
    global _BAG_SEEDS
    if _BAG_SEEDS is None:
        _BAG_SEEDS = _bag_seeds()
    return _BAG_SEEDS


@st.composite
def _bags(draw: st.DrawFn) -> tuple[str, bytes]:
    seeds = bag_seeds()
    kind = draw(st.sampled_from([".bag", ".mcap", "metadata.yaml"]))
    how = draw(st.integers(0, 9))
    if how == 0:
        return kind, draw(st.binary(max_size=300))
    return kind, _mutate(seeds[kind], draw(_OPS))


def _run_bag(x: tuple[str, bytes]) -> None:
    from roscert.ros import read_bag

    kind, data = x
    if kind == "metadata.yaml":
        d = _tmp("r2")
        d.mkdir(exist_ok=True)
        (d / "metadata.yaml").write_bytes(data)
        db = d / "seed2.db3"
        if not db.exists():
            db.write_bytes(bag_seeds()["db3"])
        read_bag(d)
        return
    p = _tmp("bag" + kind)
    p.write_bytes(data)
    read_bag(p)


def _dump_bag(x: tuple[str, bytes]) -> bytes:
    return x[0].encode() + b"\n" + x[1]


def _load_bag(b: bytes) -> tuple[str, bytes]:
    kind, _, data = b.partition(b"\n")
    return kind.decode(), data


BAG = Surface("bag", _bags(), _run_bag, _dump_bag, _load_bag, ".bin", deadline=3.0)


# ---------------------------------------------------------------------------------------------
# parameters: TOML files of the train (and of the iCreate when it provides load_params)

_BAD_VALUES = ["1/0", "-1", "1e999", "1e99999999", "nan", "", "abc", "1/3", "0.5", "-0",
               "1_000", " 2 ", "१२", "0x10", "inf", "1" * 5000]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if not (isinstance(v, float) and not math.isfinite(v)) else (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{}"


def _train_defaults() -> dict[str, str]:
    from roscert.robots.train import TrainParams

    return TrainParams().to_dict()


@st.composite
def _params_toml(draw: st.DrawFn) -> str:
    base: dict[str, Any] = dict(_train_defaults())
    for _ in range(draw(st.integers(0, 4))):
        key = draw(st.sampled_from([*base, "unknown_key", "train", ""]))
        val = draw(st.one_of(st.sampled_from(_BAD_VALUES), st.integers(-10**20, 10**20),
                             st.floats(), st.booleans(), st.fractions(max_denominator=10**6).map(str),
                             st.lists(st.integers(), max_size=2)))
        base[key] = val
    if draw(st.booleans()):
        base = {k: v for k, v in base.items() if draw(st.booleans())}
    table = "[train]\n" if draw(st.booleans()) else ""
    text = table + "".join(f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in base.items())
    return _sometimes_mutated(draw, text, 6)


def _run_params(text: str) -> None:
    from roscert.robots.train import load_params

    _load_text(text, "params.toml", load_params)


PARAMS = Surface("params", st.one_of(_params_toml(), _hostile("params")), _run_params, lambda s: s.encode(), lambda b: b.decode(),
                 ".toml")


# ---------------------------------------------------------------------------------------------
# CLI arguments: roscert.cli.main(argv) in-process

_TOKENS = ["eval", "certify", "simulate", "run", "dds", "check-cert", "check-trace", "trace",
           "check", "params", "demo", "pair", "train", "icreate", "--help", "--cert", "--target",
           "-h", "--version", "--digits", "-d", "--json", "--params", "--campaign", "--runs",
           "--plant", "--seed", "--out", "--ros1", "--duration", "--rate", "--odom-box", "pub",
           "echo", "", "-", "--", "1", "-1", "1e9", "nan", "pi", "1/0", "\x00", "é", "x" * 300]


@st.composite
def _argvs(draw: st.DrawFn) -> list[str]:
    how = draw(st.integers(0, 3))
    if how == 0:
        argv = ["eval", draw(EXPRESSIONS)]
        if draw(st.booleans()):
            argv += [draw(st.sampled_from(["--digits", "-d"])),
                     draw(st.one_of(st.integers(-5, 40).map(str), st.sampled_from(_TOKENS)))]
        if draw(st.booleans()):
            argv.append("--json")
        return argv
    if how == 1:
        return [draw(st.sampled_from(["certify", "simulate"])), "train", "--params",
                str(draw(st.sampled_from([_tmp("cli-params.toml"), Path("/nonexistent/x.toml"),
                                          Path("/"), _TMP])))] + draw(
            st.lists(st.sampled_from(_TOKENS), max_size=3))
    return draw(st.lists(st.one_of(st.sampled_from(_TOKENS), st.text(max_size=8)), max_size=6))


def _heavy(argv: list[str]) -> bool:
    """A *valid* invocation of a long-running command (a proof, a campaign, a live run, a DDS
    participant): not a fuzz input — those are exercised by their own tests."""
    from roscert.cli import build_parser

    try:
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            args = build_parser().parse_args(argv)
    except SystemExit:
        return False
    cmd = getattr(args, "command", None)
    if cmd in ("run", "dds", "demo"):
        return True
    if cmd in ("certify", "simulate"):
        params = getattr(args, "params", None)
        if params is None:
            return True
        try:
            _run_params(read_input_text(params, field="--params", allowed="a params file"))
        except RoscertError:
            return False
        return True
    return False


_CLI_PARAMS = st.one_of(_params_toml(), st.just("speed = 0\n"))


def _run_cli(x: tuple[list[str], str]) -> None:
    from roscert.cli import main

    argv, params_text = x
    _tmp("cli-params.toml").write_text(params_text, encoding="utf-8")
    if _heavy(argv):
        return
    err, out = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            code = main(argv)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    assert code in (0, 1, 2), f"exit code {code!r}"
    if code == 2 and not err.getvalue() and out.getvalue().startswith("usage:"):
        return  # no command given: the usage text, as `roscert` alone prints it
    if code != 0:
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("roscert"), f"stderr {err.getvalue()!r}"
        from roscert.errors import InputError

        raise InputError(f"exit {code}: {lines[0]}", field="argv")  # counted as a rejection


CLI = Surface("cli", st.one_of(st.tuples(_argvs(), _CLI_PARAMS), _hostile("cli")), _run_cli,
              lambda x: json.dumps(list(x)).encode(),
              lambda b: (lambda v: (list(v[0]), str(v[1])))(json.loads(b)), ".json", deadline=3.0)


# ---------------------------------------------------------------------------------------------
# ROS messages into the conversion layer (float64 fields: NaN, ±inf, huge, subnormal, -0)

_f64 = st.one_of(st.floats(), st.floats(allow_nan=False, allow_infinity=False, width=64),
                 st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308, -1e308,
                                  math.nan, math.inf, -math.inf, 1e-300, 0.1]),
                 st.integers(-10**400, 10**400))
_vec3 = st.fixed_dictionaries({"x": _f64, "y": _f64, "z": st.one_of(st.just(0.0), _f64)})
_quat = st.fixed_dictionaries({"x": _f64, "y": _f64, "z": _f64, "w": _f64})
_stamp = st.fixed_dictionaries({"sec": st.integers(-2**31, 2**32), "nanosec": st.integers(0, 2**32)})
_frames = st.one_of(st.sampled_from(["", "map", "/map", "odom", "base_link", "//map"]),
                    st.text(max_size=20))
ROS_DATA: dict[str, st.SearchStrategy[Any]] = {
    "vector3_cart2d": _vec3,
    "vector3_polar2d": _vec3,
    "twist_polar2d": st.fixed_dictionaries({
        "linear": st.fixed_dictionaries({"x": _f64, "y": st.one_of(st.just(0.0), _f64),
                                         "z": st.just(0.0)}),
        "angular": st.fixed_dictionaries({"x": st.just(0.0), "y": st.one_of(st.just(-0.0), _f64),
                                          "z": _f64})}),
    "pose_stamped_cart2d": st.fixed_dictionaries({
        "header": st.fixed_dictionaries({"stamp": _stamp, "frame_id": _frames}),
        "pose": st.fixed_dictionaries({"position": _vec3, "orientation": _quat})}),
    "odometry_sample": st.fixed_dictionaries({
        "header": st.fixed_dictionaries({"stamp": _stamp, "frame_id": _frames}),
        "child_frame_id": _frames,
        "pose": st.fixed_dictionaries({"pose": st.fixed_dictionaries(
            {"position": _vec3, "orientation": _quat}), "covariance": st.just([0.0] * 36)}),
        "twist": st.fixed_dictionaries({"twist": st.fixed_dictionaries(
            {"linear": _vec3, "angular": _vec3}), "covariance": st.just([0.0] * 36)})}),
}
ROSMSGS: st.SearchStrategy[tuple[str, int | None, Any]] = st.one_of(*[
    st.tuples(st.just(name), st.sampled_from([None, 1000, 10**6, 3]), s)
    for name, s in ROS_DATA.items()])


def _run_rosmsg(x: tuple[str, int | None, Any]) -> None:
    import roscert.ros as ros

    name, res, data = x
    codec = getattr(ros, name)(res)
    value = codec.from_ros(data)
    # what was accepted is exact and finite, and goes back to ROS and returns unchanged
    back = codec.from_ros(_as_wire(codec.to_ros(value)))
    if name != "odometry_sample":
        assert back == value, f"{value} -> {back}"
    else:  # yaw goes through a quaternion and atan2 in floats: equal to a few ulps (mod 2π)
        assert (back.x, back.y, back.v, back.omega) == (value.x, value.y, value.v, value.omega)
        tol = Fraction(1, res) + Fraction(1, 10**9) if res else Fraction(1, 10**9)
        d = abs(back.theta - value.theta)
        assert d <= tol or abs(d - Fraction(math.tau)) <= tol, f"yaw {value.theta} -> {back.theta}"


def _as_wire(d: Any) -> Any:
    """What a transport would hand back: every float field a binary64."""
    if isinstance(d, dict):
        return {k: _as_wire(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_as_wire(v) for v in d]
    return d


def _dump_rosmsg(x: tuple[str, int | None, Any]) -> bytes:
    return json.dumps([x[0], x[1], _json_safe(x[2])]).encode()


def _json_safe(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _json_safe(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_json_safe(v) for v in d]
    if isinstance(d, int) and not isinstance(d, bool) and abs(d) > 10**300:
        return {"__bigint__": str(d)}
    return d


def _unsafe(d: Any) -> Any:
    if isinstance(d, dict):
        if set(d) == {"__bigint__"}:
            return int(d["__bigint__"])
        return {k: _unsafe(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_unsafe(v) for v in d]
    return d


def _load_rosmsg(b: bytes) -> tuple[str, int | None, Any]:
    name, res, data = json.loads(b)
    return name, res, _unsafe(data)


ROSMSG = Surface("rosmsg", ROSMSGS, _run_rosmsg, _dump_rosmsg, _load_rosmsg, ".json")


# ---------------------------------------------------------------------------------------------
# ROS messages into a live NodeRunner (in-memory transport): a bad message stops the robot


def _goal_program(c: Any) -> list[tuple[Fraction, Any]]:
    from roscert.geometry import Polar2D

    return [(Fraction(0), Polar2D(c.x, c.y))]  # echo the target as a command: any value flows


def _run_runner(x: tuple[str, int | None, Any]) -> None:
    """Inject one goal into a NodeRunner whose failures stop a DriverAdapter; a rejected message
    must fail the runner with a RoscertError and leave the driver stopped (zero Twist sent)."""
    from roscert.agents import PureHandler, SoftwareAgent
    from roscert.geometry import Cart2D, Polar2D
    from roscert.loe import Topic
    from roscert.ros import (
        DriverAdapter,
        MemoryTransport,
        NodeRunner,
        ReceiveInfo,
        bind,
        pose_stamped_cart2d,
        vector3_polar2d,
    )

    _, res, data = x
    target, vel = Topic("TARGETPOS", Cart2D), Topic("VELOCITY", Polar2D)
    tr = MemoryTransport("/fuzz", keep_published=None)
    goal_b = bind(target, "/goal", pose_stamped_cart2d(res))
    vel_b = bind(vel, "/vel", vector3_polar2d(res))
    driver = DriverAdapter(tr, vel_b, timeout=None)
    agent = SoftwareAgent(PureHandler(target, vel, _goal_program), None, (target,), (vel,),
                          Fraction(0), Fraction(1, 100))
    runner = NodeRunner(agent, tr, [goal_b, vel_b], loc="SWNODE",
                        on_failure=driver.on_controller_failure)
    try:
        runner.inject(target, data, ReceiveInfo("/peer", 0, tr.now_ns()))
        deadline = time.monotonic() + 1.0
        while not runner.idle and runner.failed is None and time.monotonic() < deadline:
            time.sleep(0.0005)
        exc = runner.failed
        if exc is None:
            assert runner.idle, "runner neither finished nor failed"
            return
        if not isinstance(exc, RoscertError):
            raise exc
        while driver.stopped_reason is None and time.monotonic() < deadline + 1.0:
            time.sleep(0.0005)  # the runner records its failure just before it stops the driver
        assert driver.stopped_reason is not None, "the robot was not stopped"
        twists: list[Any] = []
        while not twists and time.monotonic() < deadline + 2.0:  # latched just before it is sent
            twists = [d for n, d, _ in list(tr.published) if n == "/cmd_vel"]
            time.sleep(0.0005)
        assert twists, "no zero Twist was sent"
        last = twists[-1]
        assert last["linear"]["x"] == 0.0 and last["angular"]["z"] == 0.0
        raise exc
    finally:
        runner.close()
        driver._sched.stop()


RUNNER = Surface("rosrunner", st.tuples(st.just("pose_stamped_cart2d"),
                                        st.sampled_from([None, 10**6]),
                                        ROS_DATA["pose_stamped_cart2d"]),
                 _run_runner, _dump_rosmsg, _load_rosmsg, ".json")


# ---------------------------------------------------------------------------------------------
# iCreate parameters (TOML) and certificates (JSON through roscert check-cert's checker)

_ICREATE_TOML: str | None = None


def _icreate_toml() -> str:
    global _ICREATE_TOML
    if _ICREATE_TOML is None:
        from roscert.robots.icreate import params_toml

        _ICREATE_TOML = params_toml()
    return _ICREATE_TOML


@st.composite
def _icreate_params(draw: st.DrawFn) -> str:
    lines = _icreate_toml().splitlines()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        line = lines[i]
        if "=" in line and not line.lstrip().startswith("#"):
            key = line.split("=", 1)[0]
            val = draw(st.one_of(st.sampled_from(_BAD_VALUES).map(json.dumps),
                                 st.integers(-10**20, 10**20).map(str), st.floats().map(_toml_value),
                                 st.sampled_from(["true", "[]", "{}", '"1/3"', '"0"', "1e5"])))
            lines[i] = f"{key}= {val}"
        elif draw(st.booleans()):
            del lines[i]
    return _sometimes_mutated(draw, "\n".join(lines) + "\n", 5)


def _run_icreate_params(text: str) -> None:
    from roscert.robots.icreate import load_params

    _load_text(text, "icreate.toml", load_params)


ICREATE_PARAMS = Surface("icreate_params", _icreate_params(), _run_icreate_params,
                         lambda t: t.encode(), lambda b: b.decode(), ".toml")

#: the certificate kinds fed to ``roscert check-cert`` (:func:`roscert.integrity.check_certificate`)
CERT_KINDS = ("icreate", "region", "train", "pair", "user")
_CERTS: dict[str, dict[str, Any]] = {}

#: the user CPS file (the tutorial's ``wall_robot.py``) a ``user`` certificate names; old corpus
#: files carry this token in place of its absolute path (:func:`_dump_cert`); certificates now
#: name it relative to its folder, so the token now gives an absolute path: malformed)
_USER_TOKEN = "@WALL_ROBOT_PY@"


def _user_file() -> Path:
    """The tutorial's user CPS written out once per process from its ``file:`` blocks."""
    import re

    path = _TMP / "wall_robot.py"
    if not path.exists():
        doc = (CORPUS.parents[1] / "docs" / "tutorial.md").read_text(encoding="utf-8")
        blocks = re.findall(r"<!-- file: wall_robot.py -->\n```python\n(.*?)```", doc, re.S)
        path.write_text("\n".join(blocks), encoding="utf-8")
    return path


def _cert(kind: str = "icreate") -> dict[str, Any]:
    """A valid certificate of ``kind`` (:data:`CERT_KINDS`), made once per process."""
    if kind not in _CERTS:
        if kind == "icreate":
            from roscert.robots.icreate import certify_target

            _CERTS[kind] = certify_target((Fraction(1), Fraction(1))).to_json()
        elif kind == "region":  # one sub-box and one split: its re-run is a 30 ms proof
            from roscert.robots.icreate import certify_region

            _CERTS[kind] = certify_region(Fraction(1), Fraction(11, 10), Fraction(1),
                                          Fraction(11, 10), splits=1, budget=2,
                                          batch=1).to_json()
        else:
            from roscert.cli import main

            robot = {"train": "train", "pair": "pair", "user": f"{_user_file()}:SYSTEM"}[kind]
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                assert main(["certify", robot, "--json"]) == 0
            _CERTS[kind] = json.loads(out.getvalue())
    return _CERTS[kind]


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    return out


_DEEP = "@DEEP@"   # replaced in the JSON text by lists nested deeper than json's recursion limit
_HUGE = st.sampled_from([10**400, -(10**400), 2**63, 1e308, -1e-308, float("nan"), float("inf"),
                         float("-inf"), "1e99999999", "-1e-99999999", "1e1000", "9" * 5000,
                         "1/" + "9" * 5000, "1" * 5000 + "/3", "0/0", _DEEP])
_SCHEMAS = ["roscert.icreate-certificate/1", "roscert.icreate-region-certificate/1",
            "roscert.train-certificate/2", "roscert.train-certificate/1",
            "roscert.system-certificate/1", "roscert.system-certificate/9", "roscert.", ""]


def _retyped(draw: st.DrawFn, old: Any) -> Any:
    """``old`` as another JSON type: wrapped in a list or object, as text, a number, null."""
    return draw(st.sampled_from([[old], {"value": old}, json.dumps(old), 1, 0.5, None, True,
                                 [], {}]))


def _field_of(cert: dict[str, Any], path: tuple[Any, ...]) -> Any:
    """The value at ``path`` in ``cert``, or its nearest ancestor that exists (at least the
    top-level field, else the schema)."""
    node: Any = cert.get(path[0], cert["schema"])
    for k in path[1:]:
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            break
    return node


@st.composite
def _certs(draw: st.DrawFn) -> bytes:
    """A certificate of a drawn kind, structurally mutated (``_paths`` picks any field): dropped,
    retyped, replaced by another JSON value, a huge or non-finite number, lists nested beyond
    the recursion limit, the same field of another kind's certificate, the wrong schema; now and
    then byte-mutated, and one time in 8 unchanged (then it must check)."""
    import copy

    kind = draw(st.sampled_from(CERT_KINDS))
    seed = _cert(kind)
    c = copy.deepcopy(seed)
    # deepest fields first: hypothesis leans to the first choice, and a leaf is the likeliest
    # to get past the schema check into the parsing of one field
    paths = sorted(_paths(c)[1:], key=len, reverse=True)
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 2, 3, 3, 0]))):
        path = draw(st.sampled_from(paths))
        node: Any = c
        try:
            for k in path[:-1]:
                node = node[k]
            old = node[path[-1]]
            op = draw(st.integers(0, 7))
            if op == 0 and isinstance(node, dict):
                node.pop(path[-1])
            elif op == 1:
                node[path[-1]] = _retyped(draw, old)
            elif op == 2:
                node[path[-1]] = draw(_HUGE)
            elif op == 3:
                node[path[-1]] = copy.deepcopy(_field_of(_cert(draw(st.sampled_from(CERT_KINDS))),
                                                         path))
            elif op == 4:
                c["schema"] = draw(st.sampled_from(_SCHEMAS))
            elif op == 5 and isinstance(old, str):  # a NUL inside, the rest kept (a path's
                node[path[-1]] = old[:1] + "\x00" + old[1:]  # ".py" end still passes)
            else:
                node[path[-1]] = draw(_json_values)
        except (KeyError, IndexError, TypeError):
            pass
    # a larger campaign, shrink budget or refinement budget is a longer re-run asked for, not
    # a hang (check-cert bounds each: 10^4 runs, 10^6 evaluations)
    budgets = {"train": ("settings", ("campaign_runs", "shrink_budget")),
               "region": ("refinement", ("budget",))}.get(kind)
    settings = c.get(budgets[0]) if budgets is not None else None
    if isinstance(settings, dict):
        assert budgets is not None
        for key in budgets[1]:
            v = settings.get(key)
            if type(v) is int and v > seed[budgets[0]][key]:
                settings[key] = seed[budgets[0]][key]
    text = json.dumps(c)   # NaN and Infinity appear as the bare tokens Python writes
    text = text.replace(json.dumps(_DEEP), "[" * 5000 + "]" * 5000)
    data = text.encode()
    if draw(st.integers(0, 7)) == 1:
        data = _mutate(data, draw(_OPS))
    return data


def _run_cert(data: bytes) -> None:
    """``roscert check-cert`` on ``data``, in-process: :func:`roscert.integrity.load_json` and
    :func:`~roscert.integrity.check_certificate` (the CLI prints a ``RoscertError`` as one line,
    exit 2 for an ``InputError``, else 1; a failed check is exit 1, one line per failure)."""
    from roscert.errors import InputError
    from roscert.integrity import check_certificate, load_json

    p = _tmp("cert.json")
    p.write_bytes(data)
    cert = load_json(str(p))
    # only the seeds made already (by the strategy) are compared: making them all takes seconds
    unchanged = any(k in _CERTS and cert == _CERTS[k] for k in CERT_KINDS)
    # a user's code runs (in a child process: about a second) for the unchanged certificate
    # and one mutated certificate in 8; the others are checked up to the point of running it
    lucky = hashlib.sha256(data).digest()[0] % 8 == 0
    trust = _user_file().parent if unchanged or lucky else None
    # a mutated one whose user code may run is bounded the way a stranger's certificate is
    # (NOT CHECKED after 4 s); roscert's own kinds re-run in-process, as without a limit
    user = isinstance(cert, dict) and isinstance(cert.get("origin"), dict) and \
        cert["origin"].get("kind") == "file"
    limit = 4 if trust is not None and user and not unchanged else None
    res = check_certificate(cert, trust_source=trust, max_seconds=limit)
    if unchanged:
        assert res.valid, res.failures
    elif not res.valid:
        for fld, why in res.failures:
            if not (fld and one_line(why)):
                raise InputError(f"unclear failure {fld!r}: {why!r}", field="cert")


def _dump_cert(data: bytes) -> bytes:
    return data.replace(str(_user_file()).encode(), _USER_TOKEN.encode())


def _load_cert(data: bytes) -> bytes:
    return data.replace(_USER_TOKEN.encode(), str(_user_file()).encode())


#: 5 s: a trusted user CPS is re-run in a child process (start-up and imports: 1 s idle, 3 s on
#: the loaded machine), bounded by --max-seconds 4
CERT = Surface("cert", st.one_of(_certs(), _hostile("cert")), _run_cert, _dump_cert, _load_cert,
               ".json", deadline=5.0)


def hostile_seeds(kind: str) -> Any:
    """What the hostile families edit: a valid certificate of ``kind`` (:data:`CERT_KINDS`),
    or the train's default parameters (``"train-params"``)."""
    return _train_defaults() if kind == "train-params" else _cert(kind)


# ---------------------------------------------------------------------------------------------
# numbers: the one rational reader (and the trace's "p/q" reader and eval) on the same text

def _run_number(text: str) -> None:
    """``text`` through :func:`roscert._checks.parse_rational`, :func:`roscert.loe.
    decode_rational` and :func:`roscert.reals.parse_expr`: each returns or raises a one-line
    ``RoscertError``; an accepted rational prints (``str`` and ``format_rational``) and reads
    back to itself."""
    from roscert._checks import format_rational, parse_rational
    from roscert.loe import decode_rational
    from roscert.reals import approx, parse_expr

    first: RoscertError | None = None
    for read in (lambda: parse_rational(text, "number", "a rational"),
                 lambda: decode_rational(text, "number")):
        try:
            q = read()
        except RoscertError as exc:
            first = first or exc
            continue
        assert parse_rational(str(q), "again", "a rational") == q, "round trip changed it"
        assert len(format_rational(q)) < 200
    try:
        approx(parse_expr(text), Fraction(1, 10**6))
    except RoscertError as exc:
        first = first or exc
    if first is not None:
        raise first


NUMBER = Surface("number", _hostile("number"), _run_number,
                 lambda s: s.encode("utf-8", "surrogatepass"),
                 lambda b: b.decode("utf-8", "surrogatepass"), ".txt", deadline=3.0)


SURFACES: dict[str, Surface] = {s.name: s for s in
                                (EXPR, TRACE, BAG, PARAMS, ICREATE_PARAMS, CERT, CLI, ROSMSG,
                                 RUNNER, NUMBER)}
