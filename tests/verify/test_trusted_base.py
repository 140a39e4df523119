"""``docs/trusted-base.md`` stays true: it lists exactly the modules marked ``TRUSTED`` in their
docstrings, every listed file exists, each count is the file's number of code lines and the
total is their sum (issue 11)."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import roscert

SRC = Path(roscert.__file__).resolve().parent
ROOT = SRC.parents[1]
DOC = ROOT / "docs" / "trusted-base.md"
ROW = re.compile(r"^\| `(src/roscert/[^`]+\.py)` \| (\d+) \|", re.MULTILINE)
TOTAL = re.compile(r"^Total: (\d+) code lines\.$", re.MULTILINE)


def code_lines(text: str) -> int:
    """Lines holding a token that is neither a comment nor part of a docstring (or any other
    bare string statement)."""
    docs: set[int] = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and \
                isinstance(node.value.value, str):
            docs.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENDMARKER}
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type not in skip:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - docs)


def _marked() -> dict[str, int]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if "TRUSTED" in (ast.get_docstring(ast.parse(text)) or ""):
            out[str(path.relative_to(ROOT))] = code_lines(text)
    return out


def test_the_counter_counts_code_only() -> None:
    text = '"""doc\n\nmore"""\n\n# a comment\nx = 1  # trailing\n\n\ndef f():\n    """d"""\n' \
           '    return (1,\n            2)\n'
    assert code_lines(text) == 4


def test_the_doc_lists_exactly_the_trusted_modules_with_their_counts() -> None:
    text = DOC.read_text(encoding="utf-8")
    listed = {p: int(n) for p, n in ROW.findall(text)}
    marked = _marked()
    assert set(listed) == set(marked), (sorted(set(listed) - set(marked)),
                                        sorted(set(marked) - set(listed)))
    for p in listed:
        assert (ROOT / p).is_file(), p
    assert listed == marked
    (total,) = TOTAL.findall(text)
    assert int(total) == sum(marked.values())


def test_the_kernel_is_all_trusted() -> None:
    kernel = {str(p.relative_to(ROOT)) for p in (SRC / "verify" / "_kernel").glob("*.py")}
    assert kernel <= set(_marked())
