"""Hostile input families (issue 15): what a stranger's file or argument can hold to make roscert
run code, read a file it should not, print something it should not, crash or hang. Each family
is a deterministic generator ``(rng) -> input`` for one fuzz surface of ``surfaces.py``:

* Unicode digits and spaces (Arabic-Indic, Devanagari, fullwidth, superscripts, NBSP, …) in every
  place a number is read; huge digit counts (around Python's 4,300-digit ``int``/``str``
  limit); huge and Unicode decimal exponents;
* ``eval`` power towers and powers past the 2^22-bit ceiling (``2^(2^40)``, ``16^6e9``),
  deep nesting;
* certificates with duplicate keys, record fields at depth, unknown fields, NaN/Infinity and
  out-of-range numbers, terminal escapes and lone surrogates in labels and keys, hand-made
  user-CPS origins and module lists naming absolute paths, ``..``, NUL bytes, stdlib modules;
* traces with locations nested deep, surrogates and escapes in names;
* TOML parameter files nested deep, with long integers and Unicode digits;
* command lines whose values start with a minus sign.

:func:`draw` picks one input of a surface (the fuzz strategies sample it); :func:`corpus` lists a
fixed number per family for ``tests/corpus/`` (written by ``python tests/fuzz/hostile.py``).
"""

from __future__ import annotations

import copy
import json
import random
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: digit characters that ``str.isdigit``/``int()``/``Fraction()`` accept but roscert must not
UNICODE_DIGITS = ["٠١٢٣٤٥٦٧٨٩", "۰۱۲۳۴۵۶۷۸۹", "०१२३४५६७८९", "০১২৩৪৫৬৭৮৯", "０１２３４５６７８９",
                  "๐๑๒๓๔๕๖๗๘๙", "߀߁߂߃߄߅߆߇߈߉", "᠐᠑᠒᠓᠔᠕᠖᠗᠘᠙", "𝟎𝟏𝟐𝟑𝟒𝟓𝟔𝟕𝟖𝟗"]
ODD_CHARS = ["²", "³", "¹", "½", "⁄", "∕", "−", "\u00a0", "\u2009", "\u3000", "\u200b", "\ufeff",
             "_", "\x00", "\x1b[2J", "\u2028", "\ud800", "e", "E", "ｅ"]
ESCAPES = ["\x1b[2J\x1b[H", "\x1b]0;pwned\x07", "\r", "\n", "\x08" * 8, "\u202e", "\x1b[31m",
           "\x9b", "\ud800", "\udfff", "\x00"]


def _udigits(rng: random.Random, n: int) -> str:
    table = rng.choice(UNICODE_DIGITS)
    return "".join(rng.choice(table) for _ in range(n))


def _digits(rng: random.Random, n: int) -> str:
    return str(rng.randint(1, 9)) + "".join(rng.choice("0123456789") for _ in range(n - 1))


def number_text(rng: random.Random) -> str:
    """A hostile rational-looking text."""
    k = rng.randrange(12)
    if k == 0:  # the issue's: a Unicode exponent
        return f"{rng.randint(1, 9)}e{rng.choice('+-')}{_udigits(rng, rng.randint(1, 7))}"
    if k == 1:  # Unicode digits anywhere
        parts = [_digits(rng, rng.randint(1, 4)), _udigits(rng, rng.randint(1, 4))]
        rng.shuffle(parts)
        return rng.choice(["", "-", "+"]) + rng.choice(["", ".", "/"]).join(parts)
    if k == 2:  # around the 4,300-digit limit and the 4,000-digit bound
        n = rng.choice([3999, 4000, 4001, 4299, 4300, 4301, 5000, 9000])
        return rng.choice(["{d}", "1/{d}", "{d}/3", "-{d}", "0.{d}", "{d}e-5", "{d}e5"]).format(
            d=_digits(rng, n))
    if k == 3:  # exponents near and past the bounds
        e = rng.choice([999, 1000, 1001, 4000, 99999, 100000, 100001, 10**8, 10**20])
        return f"{rng.choice(['1', '9.9', '0.1', '-1', '.5'])}e{rng.choice(['', '+', '-'])}{e}"
    if k == 4:  # odd characters spliced in
        base = rng.choice(["1/2", "0.005", "1e-3", "-3/4", "10"])
        i = rng.randrange(len(base) + 1)
        return base[:i] + rng.choice(ODD_CHARS) + base[i:]
    if k == 5:
        return rng.choice(["nan", "NaN", "inf", "-inf", "Infinity", "-Infinity", "1e", "e5",
                           ".", "", " ", "1//2", "1/-2", "--1", "+-1", "0x10", "0b1", "1j",
                           "1/0", "0/0", "-0", "1.2.3", "1e1e1", "١/٢", "½"])
    if k == 6:  # zeros: long but tiny
        return "0" * rng.choice([4300, 5000, 12000]) + rng.choice(["1", "/7", ".5"])
    if k == 7:
        return f"{_digits(rng, rng.randint(1, 30))}/{_digits(rng, rng.randint(1, 30))}"
    if k == 8:
        return f"{rng.choice(['', '-'])}{rng.randint(0, 999)}.{rng.randint(0, 999)}e{rng.randint(-1100, 1100)}"
    if k == 9:  # whitespace of every kind around a number
        w = rng.choice([" ", "\t", "\n", "\u00a0", "\u3000", "\u2003", "\x0b", "\x0c"])
        return f"{w}{rng.randint(1, 99)}/{rng.randint(1, 99)}{w}"
    if k == 10:
        return "1" + "e1" * rng.randint(2, 50)
    return "".join(rng.choice("0123456789/.eE+-") for _ in range(rng.randint(1, 12)))


def expr_text(rng: random.Random) -> str:
    """A hostile expression for ``eval``."""
    k = rng.randrange(10)
    if k == 0:  # power towers
        return rng.choice(["^", "**"]).join([str(rng.randint(2, 16))] * rng.randint(3, 1200))
    if k == 1:  # powers past the ceiling
        return rng.choice(["2^(2^{a})", "16^{b}e9", "2^(10^{c})", "(1/2)^(-(2^{a}))",
                           "3^3^3^{c}", "10^10^{c}", "sqrt(2)^(2^{a})", "exp(10^{c})",
                           "(2^4000000)*(2^{a}000)", "pi^(10^{c})", "2^-(2^{a})"]).format(
            a=rng.randint(20, 64), b=rng.randint(1, 9), c=rng.randint(6, 9))
    if k == 2:
        return number_text(rng)
    if k == 3:
        n = rng.choice([99, 100, 101, 1000, 3000])
        return rng.choice(["(" * n + "1" + ")" * n, "-" * n + "1", "+" * n + "1",
                           "sqrt(" * n + "2" + ")" * n])
    if k == 4:
        return f"{rng.choice(['-', '--', '---'])}{rng.choice(['1', 'pi', 'e', '2^3'])}"
    if k == 5:  # long expressions: errors must not echo them whole
        return "1+" * rng.randint(5_000, 12_000) + rng.choice(["x", "1", ")", "٩"])
    if k == 6:
        return f"{rng.randint(1, 9)}^{_udigits(rng, 3)}"
    if k == 7:
        return rng.choice(ESCAPES) + "1+1" + rng.choice(ESCAPES)
    if k == 8:
        return f"2^{_digits(rng, rng.randint(5, 12))}"
    return f"{_digits(rng, rng.choice([5000, 20_000]))}^2"


def _walk(obj: Any, path: tuple[Any, ...] = ()) -> list[tuple[tuple[Any, ...], Any]]:
    out = [(path, obj)]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _walk(v, (*path, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _walk(v, (*path, i))
    return out


def _set(obj: Any, path: tuple[Any, ...], value: Any) -> None:
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


THIS_PY = str(Path(json.__file__).parents[1] / "this.py")  # stdlib: prints on import


def cert_bytes(rng: random.Random, seed: dict[str, Any]) -> bytes:
    """A hostile edit of the valid certificate ``seed``."""
    c = copy.deepcopy(seed)
    nodes = _walk(c)
    dicts = [(p, v) for p, v in nodes if isinstance(v, dict)]
    strings = [(p, v) for p, v in nodes if isinstance(v, str) and p]
    k = rng.randrange(9)
    if k == 0:  # a duplicate key, at any depth: the text keeps both
        p, d = rng.choice([x for x in dicts if x[1]])
        key = rng.choice(sorted(d))
        text = json.dumps(c)
        needle = json.dumps(key) + ": "
        i = text.find(needle, len(json.dumps(p)) if p else 0)
        if i < 0:
            i = text.find(needle)
        dup = json.dumps(rng.choice(["proved", "refuted", ["-100", "100"], 0, None]))
        return (text[:i] + needle + dup + ", " + text[i:]).encode()
    if k == 1:  # record fields and unknown fields at depth
        p, d = rng.choice(dicts)
        d[rng.choice(["created", "seconds", "versions", "files", "note", "label", "x" * 200,
                      "\x1b[2J", "\ud800"])] = rng.choice(["attacker's text", {"a": 1}, [1], 0.5])
    elif k == 2:  # Unicode digits or huge counts in a number the certificate holds
        p, _ = rng.choice(strings)
        _set(c, p, number_text(rng))
    elif k == 3:  # terminal escapes and surrogates in a label or a key
        esc = rng.choice(ESCAPES)
        if rng.random() < 0.5:
            c["label"] = esc + "proved and SAFE" + rng.choice(ESCAPES)
        else:
            p, d = rng.choice(dicts)
            d[esc + "k"] = "v"
    elif k == 4:  # a hand-made user origin and module lists
        label = rng.choice([THIS_PY, "/etc/shadow", "/proc/kmsg", "/dev/zero", "../this.py",
                            "a/../../this.py", "./this.py", "this.py\x00.py", "thïs.py",
                            "C:\\this.py", "~/x.py", "/tmp", "x" * 300 + ".py", "roscert/../x",
                            "roscert..x", "roscert.__main__", "roscertevil", "this.py"])
        where = rng.choice(["origin", "program_modules", "specs_modules"])
        if where == "origin":
            c["schema"] = "roscert.system-certificate/1"
            c["origin"] = {"kind": "file", "path": label, "name": rng.choice(["SYSTEM", "x"]),
                           "sha256": rng.choice(["0" * 64, "f" * 64])}
        else:
            c[where] = [label] if rng.random() < 0.5 else [*c.get(where, []), label]
    elif k == 5:  # non-finite and out-of-range numbers as JSON tokens
        p, _ = rng.choice(nodes[1:])
        token = rng.choice(["NaN", "Infinity", "-Infinity", "1e999999", "-1e999999",
                            "1e-999999", "9" * 4301, "-0.0"])
        marker = "@@HOSTILE@@"
        _set(c, p, marker)
        return json.dumps(c).replace(json.dumps(marker), token).encode()
    elif k == 6:  # deep nesting in a field
        p, _ = rng.choice(nodes[1:])
        marker = "@@DEEP@@"
        _set(c, p, marker)
        n = rng.choice([100, 1000, 3000])
        return json.dumps(c).replace(json.dumps(marker), "[" * n + "]" * n).encode()
    elif k == 7:  # a widened final box (the check-trace tampering case)
        box = c.get("final_box")
        if isinstance(box, dict):
            for frame in box.values():
                if isinstance(frame, dict):
                    for key in frame:
                        frame[key] = ["-100", "100"]
        else:
            c["label"] = "proved"
    else:  # a long string anywhere
        p, _ = rng.choice(strings)
        _set(c, p, rng.choice(["x", "9", "\x1b"]) * rng.choice([5000, 20_000]))
    return json.dumps(c).encode()


def trace_bytes(rng: random.Random) -> bytes:
    """A hostile trace file."""
    ev = {"loc": "ctrl", "index": 0, "time": "1/2", "kind": "send", "start_index": 0,
          "cause": None, "topic": "cmd", "type": "fraction", "payload": "1/3", "delay": "1/10"}
    k = rng.randrange(5)
    if k == 0:
        loc: Any = rng.choice(["a", 1, True])
        for _ in range(rng.choice([15, 16, 17, 100, 500, 900])):
            loc = [loc]
        ev["loc"] = loc
    elif k == 1:
        ev[rng.choice(["loc", "topic"])] = rng.choice(ESCAPES) + "x" + rng.choice(ESCAPES)
    elif k == 2:
        ev[rng.choice(["time", "delay", "payload"])] = number_text(rng)
    elif k == 3:
        ev["cause"] = [rng.choice(ESCAPES), rng.choice([0, -1, 10**30, "1"])]
    else:
        ev["loc"] = [rng.choice(ESCAPES)] * rng.randint(1, 4)
    second = {**ev, "index": 1, "time": "1"}
    head = b'{"format": "roscert.trace", "version": 1}\n'
    return head + (json.dumps(ev) + "\n" + json.dumps(second) + "\n").encode("utf-8",
                                                                              "surrogatepass")


def toml_text(rng: random.Random, base: dict[str, str]) -> str:
    """A hostile train parameter file (the keys of ``base``)."""
    k = rng.randrange(4)
    lines = [f"{key} = {json.dumps(v)}" for key, v in base.items()]
    key = rng.choice(sorted(base))
    if k == 0:
        n = rng.choice([100, 1000, 3000])
        lines.append(f"deep = {'[' * n}{']' * n}" if rng.random() < 0.5
                     else f"deep = {'{a = ' * min(n, 5000)}1{'}' * min(n, 5000)}")
    elif k == 1:
        lines = [ln for ln in lines if not ln.startswith(f"{key} =")]
        lines.append(f"{key} = {_digits(rng, rng.choice([4299, 4300, 4301, 5000]))}")
    else:
        lines = [ln for ln in lines if not ln.startswith(f"{key} =")]
        lines.append(f"{key} = {json.dumps(number_text(rng))}")
    return "\n".join(lines) + "\n"


def cli_argv(rng: random.Random) -> list[str]:
    """A hostile command line (a light command: eval, check-trace on a missing file, params)."""
    k = rng.randrange(4)
    if k == 0:
        return ["eval", rng.choice(["--1", "-pi", "---1", "-d", "--", "-"]), "-d",
                str(rng.randint(0, 5))]
    if k == 1:
        return ["eval", expr_text(rng)[:2000]]
    if k == 2:
        return ["check-trace", "/nonexistent/t.jsonl", "--min-gap", number_text(rng)[:5000]]
    return ["certify", "icreate", "--target", f"{number_text(rng)[:200]},1", "--json",
            "--params", "/nonexistent/p.toml"]


#: surface -> (family generator taking rng (and what it needs), inputs per family in the corpus)
COUNTS = {"number": 450, "expr": 180, "cert": 300, "trace": 120, "params": 80, "cli": 60}


def draw(surface: str, rng: random.Random, seeds: Callable[[str], Any]) -> Any:
    """One hostile input of ``surface`` (``seeds(kind)`` gives the valid certificates and the
    train's default parameters the families edit)."""
    if surface == "number":
        return number_text(rng)
    if surface == "expr":
        return expr_text(rng)
    if surface == "cert":
        return cert_bytes(rng, seeds(rng.choice(["icreate", "region", "train", "pair", "user"])))
    if surface == "trace":
        return trace_bytes(rng)
    if surface == "params":
        return toml_text(rng, seeds("train-params"))
    if surface == "cli":
        return (cli_argv(rng), "")
    raise KeyError(surface)


def issue_inputs(seeds: Callable[[str], Any]) -> list[tuple[str, Any]]:
    """The inputs issue 15 reports, as they were found."""
    user, target = seeds("user"), seeds("icreate")
    this = copy.deepcopy(user)  # ~10 lines of JSON naming stdlib this.py
    this["origin"].update(path=THIS_PY, sha256="0" * 64)
    this["program_modules"] = this["specs_modules"] = [THIS_PY]
    shadow = copy.deepcopy(user)
    shadow["program_modules"] = ["/etc/shadow"]
    kmsg = copy.deepcopy(user)
    kmsg["origin"]["path"] = "/proc/kmsg"
    wide = copy.deepcopy(target)
    for frame in wide["final_box"].values():
        if isinstance(frame, dict):
            for key in frame:
                frame[key] = ["-100", "100"]
    text = json.dumps(target)
    dup_label = text.replace('"label": "proved"', '"label": "refuted", "label": "proved"', 1)
    box = json.dumps(target["final_box"])
    dup_box = text.replace('"final_box": ', '"final_box": ' + json.dumps(wide["final_box"]) +
                           ', "final_box": ', 1)
    assert box in dup_box
    escaped = copy.deepcopy(target)
    escaped["label"] = "\x1b[2J\x1b[Hproved and SAFE"
    surrogate = copy.deepcopy(target)
    surrogate["label"] = "\ud800"
    records = copy.deepcopy(target)
    records["final_box"]["created"] = "attacker's text"
    records["final_box"]["versions"] = {"z3": "anything"}
    inf = text.replace('"cps": ', '"x": 1e999999, "cps": ', 1)
    loc: Any = "a"
    for _ in range(500):
        loc = [loc]
    ev = {"loc": loc, "index": 0, "time": "1/2", "kind": "send", "start_index": 0, "cause": None,
          "topic": "cmd", "type": "fraction", "payload": "1/3", "delay": "1/10"}
    head = '{"format": "roscert.trace", "version": 1}\n'
    out: list[tuple[str, Any]] = [
        *[("cert", json.dumps(c).encode("utf-8", "surrogatepass"))
          for c in (this, shadow, kmsg, wide, escaped, surrogate, records)],
        ("cert", dup_label.encode()), ("cert", dup_box.encode()), ("cert", inf.encode()),
        ("number", "1e-٩٩٩٩٩٩"), ("number", "1/" + "9" * 4300), ("number", "9" * 4300),
        ("expr", "^".join(["2"] * 1000) + "^1"), ("expr", "2^(2^40)"), ("expr", "16^6e9"),
        ("expr", "2^(10^8)"), ("expr", "1+" * 65_000 + "x"),
        ("trace", (head + json.dumps(ev) + "\n").encode()),
        ("trace", (head + json.dumps({**ev, "loc": "ctrl", "topic": "\ud800"}) + "\n").encode(
            "utf-8", "surrogatepass")),
        ("params", "speed = " + "[" * 100_000 + "]" * 100_000 + "\n"),
        ("params", f"speed = \"1/{'9' * 4300}\"\n"),
        ("cli", (["certify", "icreate", "--target", "-inf,1"], "")),
        ("cli", (["eval", "--1"], "")), ("cli", (["eval", "1e-٩٩٩٩٩٩"], "")),
        ("cli", (["check-trace", "/nonexistent/t.jsonl", "--min-gap", "0.001"], "")),
        ("cli", (["check-trace", "/nonexistent/t.jsonl", "--min-gap", "-1/2"], "")),
    ]
    return out


def corpus(seeds: Callable[[str], Any], seed: int = 15) -> list[tuple[str, Any]]:
    """The hostile corpus: :data:`COUNTS` inputs per surface, deterministic in ``seed``."""
    rng = random.Random(seed)
    return [(s, draw(s, rng, seeds)) for s, n in COUNTS.items() for _ in range(n)]


if __name__ == "__main__":  # write the corpus: python tests/fuzz/hostile.py
    sys.path.insert(0, str(Path(__file__).parent))
    from surfaces import SURFACES, hostile_seeds, save_to_corpus

    written = {save_to_corpus(SURFACES[s], x, "hostile") for s, x in corpus(hostile_seeds)}
    issue = {save_to_corpus(SURFACES[s], x, "issue15") for s, x in issue_inputs(hostile_seeds)}
    print(f"{len(written)} hostile corpus files, {len(issue)} from issue 15")
