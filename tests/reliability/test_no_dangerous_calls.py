"""No code path in ``src/`` can execute text or unpickle bytes: ``eval(``, ``exec(``, ``pickle``,
``marshal.loads`` and ``yaml.load(`` are refused wherever they appear as *code*.

The scan tokenizes each file (``tokenize``), so the words inside comments and string literals —
docstrings that explain why there is no ``eval`` — do not count, while every spelling as code does
(``eval (``, ``builtins.eval(``, ``import pickle``, ``from pickle import loads``, ``_pickle``,
``marshal . loads``, ``yaml.load(`` but not ``yaml.safe_load(``). A plain substring grep runs too,
as a backstop: a hit there that the tokenizer did not explain fails the test as well.
"""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"

_RAW = re.compile(r"\beval\s*\(|\bexec\s*\(|pickle|marshal\s*\.\s*loads|yaml\s*\.\s*load\s*\(")


def dangerous_uses(text: str) -> list[tuple[int, str]]:
    """(line, what) for every dangerous use in Python source ``text``, comments and strings
    excluded."""
    toks = [t for t in tokenize.generate_tokens(io.StringIO(text).readline)
            if t.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                              tokenize.DEDENT)]
    hits: list[tuple[int, str]] = []
    for i, t in enumerate(toks):
        if t.type != tokenize.NAME:
            continue
        nxt = toks[i + 1].string if i + 1 < len(toks) else ""
        prev = toks[i - 1].string if i else ""
        if t.string in ("eval", "exec") and nxt == "(":
            hits.append((t.start[0], f"{t.string}("))
        elif "pickle" in t.string.lower():  # pickle, cPickle, _pickle, dill's pickle names
            hits.append((t.start[0], t.string))
        elif t.string == "loads" and prev == "." and i >= 2 and toks[i - 2].string == "marshal":
            hits.append((t.start[0], "marshal.loads"))
        elif (t.string == "load" and prev == "." and nxt == "(" and i >= 2
              and toks[i - 2].string == "yaml"):
            hits.append((t.start[0], "yaml.load("))
        elif t.string == "marshal" and prev == "import":
            hits.append((t.start[0], "import marshal"))
    return hits


def _code_lines(text: str) -> set[int]:
    """Lines whose raw-substring hits are inside comments or strings (allowed)."""
    inert: set[int] = set()
    for t in tokenize.generate_tokens(io.StringIO(text).readline):
        if t.type in (tokenize.COMMENT, tokenize.STRING) or t.type == getattr(
                tokenize, "FSTRING_MIDDLE", -1):
            inert.update(range(t.start[0], t.end[0] + 1))
    return inert


def test_the_scanner_finds_every_spelling() -> None:
    bad = ("x = eval('1')\ny = exec (code)\nimport pickle\nfrom _pickle import loads\n"
           "import marshal\nv = marshal.loads(b)\nd = yaml.load(f)\nz = builtins.eval(s)\n")
    assert dangerous_uses(bad) == [(1, "eval("), (2, "exec("), (3, "pickle"), (4, "_pickle"),
                                   (5, "import marshal"), (6, "marshal.loads"), (7, "yaml.load("),
                                   (8, "eval(")]
    ok = ('"""no eval( here, nor pickle"""\n# exec( in a comment\ns = "yaml.load("\n'
          "d = yaml.safe_load(f)\nr.evaluate(1)\nx.evaluation = 2\n")
    assert dangerous_uses(ok) == []


def _sources() -> list[Path]:
    files = sorted(SRC.rglob("*.py"))
    assert len(files) > 20, f"no sources under {SRC}?"
    return files


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_eval_exec_pickle_marshal_yaml_load_in_src(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    hits = dangerous_uses(text)
    assert not hits, f"{path.relative_to(SRC)}: " + ", ".join(f"line {n}: {w}" for n, w in hits)
    inert = _code_lines(text)
    raw = [n for n, line in enumerate(text.splitlines(), 1) if _RAW.search(line) and n not in inert]
    assert not raw, f"{path.relative_to(SRC)}: suspicious text on lines {raw} outside comments/strings"
