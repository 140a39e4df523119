"""A safe parser from text to :class:`Real` (recursive descent over a token list; no ``eval``).

Grammar (``^`` and ``**`` are the same right-associative power; unary minus binds looser than
power, so ``-2^2 = -4`` and ``2^-1 = 1/2``)::

    expr  := term (("+" | "-") term)*
    term  := unary (("*" | "/") unary)*
    unary := ("-" | "+") unary | power
    power := atom (("^" | "**") unary)?
    atom  := NUMBER | "pi" | "e" | NAME "(" expr ("," expr)* ")" | "(" expr ")"

Numbers are exact: ``12``, ``0.125``, ``1.5e-3`` (ASCII digits only; decimal exponent
|k| ≤ 100000, at most :data:`_MAX_LITERAL_DIGITS` digits); ``3/7`` is a division of exact
rationals, hence exact.

Hard limits, checked on every operation (powers included) as the expression is built, so no
input exhausts the stack or the memory: nesting (parentheses, signs, chained powers
``2^2^…``) at most :data:`_MAX_DEPTH` levels, and every intermediate value at most
:data:`~roscert.reals._real.MAX_PRECISION_BITS` bits in magnitude (``|v| < 2^(2^22)``, about
1.26 million decimal digits: ``2^(2^40)``, ``16^6e9`` and ``2^(10^8)`` are refused at once).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Final

from flint import fmpz

from roscert.errors import ParseError
from roscert.reals import _real as R
from roscert.reals._real import Real

__all__ = ["FUNCTIONS", "parse_expr"]

_MAX_DEPTH: Final = 100  # ~5 Python frames per level: far below the recursion limit
_MAX_DECIMAL_EXPONENT: Final = 100000
_MAX_LITERAL_DIGITS: Final = 1_000_000  # ≈ MAX_PRECISION_BITS bits (2^22 ≈ 1.26 M digits)

_TOKEN: Final = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|[-+*/^(),]))", re.ASCII)  # \d alone also matches "١٢" (Arabic-Indic digits)

#: name -> (arity, builder); aliases follow the Many Digits problem statements (arctanh, …).
FUNCTIONS: Final[dict[str, tuple[int, Callable[..., Real]]]] = {
    "sqrt": (1, R.sqrt), "exp": (1, R.exp), "log": (1, R.log), "ln": (1, R.log),
    "sin": (1, R.sin), "cos": (1, R.cos), "tan": (1, R.tan),
    "atan": (1, R.atan), "arctan": (1, R.atan), "asin": (1, R.asin), "arcsin": (1, R.asin),
    "acos": (1, R.acos), "arccos": (1, R.acos), "sinh": (1, R.sinh), "cosh": (1, R.cosh),
    "tanh": (1, R.tanh), "asinh": (1, R.asinh), "arcsinh": (1, R.asinh),
    "atanh": (1, R.atanh), "arctanh": (1, R.atanh), "abs": (1, R.rabs),
    "atan2": (2, R.atan2), "arctan2": (2, R.atan2), "min": (2, R.rmin), "max": (2, R.rmax),
}
_CONSTANTS: Final[dict[str, Real]] = {"pi": R.pi, "e": R.e}


@dataclass(frozen=True, slots=True)
class _Tok:
    kind: str  # "num", "name", "op", "end"
    text: str
    pos: int


def _describe(tok: _Tok) -> str:
    return "end of input" if tok.kind == "end" else repr(tok.text)


def _tokenize(text: str) -> list[_Tok]:
    toks: list[_Tok] = []
    i, n = 0, len(text)
    while True:
        while i < n and text[i].isspace():
            i += 1
        if i >= n:
            toks.append(_Tok("end", "", n))
            return toks
        m = _TOKEN.match(text, i)
        if m is None or m.end() == i:
            raise ParseError(f"unexpected character {text[i]!r} at offset {i}", position=i,
                             field="expression")
        kind = m.lastgroup
        assert kind is not None
        start = m.start(kind)
        toks.append(_Tok(kind, m.group(kind), start))
        i = m.end()


def _number(tok: _Tok) -> Fraction:
    """Exact value of a decimal literal (digit strings go through fmpz: no 4300-digit limit)."""
    s = tok.text
    mant, _, expo = s.lower().partition("e")
    whole, _, frac = mant.partition(".")
    k = int(expo) if expo else 0
    if abs(k) > _MAX_DECIMAL_EXPONENT:
        raise ParseError(f"decimal exponent {k} at offset {tok.pos} is too large",
                         position=tok.pos, field="expression",
                         allowed=f"|exponent| ≤ {_MAX_DECIMAL_EXPONENT}")
    digits = (whole + frac).lstrip("0") or "0"
    if len(digits) > _MAX_LITERAL_DIGITS:
        raise ParseError(f"number at offset {tok.pos} has {len(digits)} digits",
                         position=tok.pos, field="expression",
                         allowed=f"at most {_MAX_LITERAL_DIGITS} digits")
    value = int(fmpz(digits))
    k -= len(frac)
    return Fraction(value * 10 ** k) if k >= 0 else Fraction(value, 10 ** -k)


def _log2_abs(v: Real) -> float | None:
    """An estimate of ``log2 |v|`` (within a few units in the last place; ``None`` for 0 or a
    ball that is not finite)."""
    q = v.exact_value
    if q is not None:
        if q == 0:
            return None
        return math.log2(abs(q.numerator)) - math.log2(q.denominator)
    b = v.ball(R.EAGER_BITS)
    if not b.is_finite():
        return None
    m = R._magnitude(b)  # noqa: SLF001 — bits of the eager enclosure
    if m > 1000:
        return float(m)
    upper = float(b.abs_upper())
    return math.log2(upper) if upper > 0 else None


class _Parser:
    def __init__(self, text: str) -> None:
        self.toks = _tokenize(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def error(self, tok: _Tok, what: str) -> ParseError:
        return ParseError(f"{what}, found {_describe(tok)} at offset {tok.pos}", position=tok.pos,
                          field="expression")

    def expect(self, text: str) -> _Tok:
        tok = self.take()
        if tok.kind != "op" or tok.text != text:
            raise self.error(tok, f"expected {text!r}")
        return tok

    def is_op(self, *texts: str) -> bool:
        t = self.peek()
        return t.kind == "op" and t.text in texts

    def deeper(self, what: str) -> None:
        """One more level of nesting; past :data:`_MAX_DEPTH` a :class:`ParseError`."""
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            tok = self.peek()
            raise ParseError(f"{what} at offset {tok.pos}", position=tok.pos,
                             field="expression", allowed=f"nesting ≤ {_MAX_DEPTH}")

    def expr(self) -> Real:
        self.deeper(f"expression nested deeper than {_MAX_DEPTH} levels")
        v = self.term()
        while self.is_op("+", "-"):
            tok = self.take()
            w = self.term()
            v = self.sized(tok, R.add(v, w) if tok.text == "+" else R.sub(v, w))
        self.depth -= 1
        return v

    def term(self) -> Real:
        v = self.unary()
        while self.is_op("*", "/"):
            tok = self.take()
            w = self.unary()
            v = self.sized(tok, R.mul(v, w) if tok.text == "*"
                           else self.guarded(tok, R.div, v, w))
        return v

    @staticmethod
    def sized(tok: _Tok, v: Real) -> Real:
        """``v`` if its magnitude (and, exact, its numerator and denominator) fit in
        :data:`~roscert.reals._real.MAX_PRECISION_BITS` bits, else a :class:`ParseError` at
        ``tok`` (the operation that made it)."""
        q = v.exact_value
        if q is not None:
            bits = max(q.numerator.bit_length(), q.denominator.bit_length())
        else:
            bits = R._magnitude(v.ball(R.EAGER_BITS))  # noqa: SLF001 — the eager enclosure
        if bits > R.MAX_PRECISION_BITS:
            raise ParseError(f"the value of {tok.text!r} at offset {tok.pos} has about {bits} "
                             f"bits, beyond the ceiling of {R.MAX_PRECISION_BITS} "
                             f"(≈ 1.26 million digits)", position=tok.pos, field="expression",
                             allowed=f"values below 2^{R.MAX_PRECISION_BITS}")
        return v

    def exponent_fits(self, tok: _Tok, base: Real, expo: Real) -> None:
        """Refuse ``base ^ expo`` before computing it when its magnitude, ``expo · log2|base|``
        bits, passes the ceiling (``2^(2^40)`` would otherwise be built first)."""
        e = expo.exact_value
        lg = _log2_abs(base)
        if e is None or lg is None:
            return
        if e * Fraction(lg) > R.MAX_PRECISION_BITS:
            raise ParseError(f"the power at offset {tok.pos} has more than "
                             f"{R.MAX_PRECISION_BITS} bits", position=tok.pos,
                             field="expression",
                             allowed=f"values below 2^{R.MAX_PRECISION_BITS} (≈ 1.26 million "
                                     f"digits)")

    def unary(self) -> Real:
        if self.is_op("-", "+"):
            op = self.take().text
            self.deeper("too many unary signs")
            v = self.unary()
            self.depth -= 1
            return R.neg(v) if op == "-" else v
        return self.power()

    def power(self) -> Real:
        base = self.atom()
        if self.is_op("^", "**"):
            tok = self.take()
            self.deeper(f"powers chained deeper than {_MAX_DEPTH} levels")
            expo = self.unary()
            self.depth -= 1
            self.exponent_fits(tok, base, expo)
            return self.sized(tok, self.guarded(tok, R.power, base, expo))
        return base

    def guarded(self, tok: _Tok, fn: Callable[..., Real], *args: Real) -> Real:
        """Apply ``fn``; a domain error on exact arguments (``1/0``) is reported at ``tok``."""
        from roscert.errors import DomainError

        try:
            return fn(*args)
        except DomainError as exc:
            raise DomainError(f"{exc} (at offset {tok.pos})", field=exc.field,
                              allowed=exc.allowed) from None

    def atom(self) -> Real:
        tok = self.take()
        if tok.kind == "num":
            return Real(_number(tok))
        if tok.kind == "op" and tok.text == "(":
            v = self.expr()
            self.expect(")")
            return v
        if tok.kind == "name":
            name = tok.text
            if name in _CONSTANTS:
                if self.is_op("("):
                    raise self.error(self.peek(), f"{name} is a constant, not a function")
                return _CONSTANTS[name]
            if name in FUNCTIONS:
                arity, fn = FUNCTIONS[name]
                if not self.is_op("("):
                    raise self.error(self.peek(), f"expected '(' after function {name}")
                self.take()
                args = [self.expr()]
                while self.is_op(","):
                    comma = self.take()
                    if len(args) >= arity:
                        raise ParseError(f"{name} takes {arity} argument"
                                         f"{'s' if arity > 1 else ''}, extra argument at offset "
                                         f"{comma.pos}", position=comma.pos, field="expression")
                    args.append(self.expr())
                if len(args) < arity:
                    tok2 = self.peek()
                    raise ParseError(f"{name} takes {arity} arguments, got {len(args)} "
                                     f"(at offset {tok2.pos})", position=tok2.pos,
                                     field="expression")
                self.expect(")")
                return self.sized(tok, self.guarded(tok, fn, *args))
            raise ParseError(f"unknown name {name!r} at offset {tok.pos}", position=tok.pos,
                             field="expression",
                             allowed="pi, e, " + ", ".join(sorted(FUNCTIONS)))
        raise self.error(tok, "expected a number, a name or '('")


def parse_expr(text: str) -> Real:
    """Parse an arithmetic expression into a :class:`Real` (exact where the text is rational).

    Raises :class:`~roscert.errors.ParseError` whose ``position`` is the 0-based offset of the
    bad token; a certain domain error on exact arguments (``1/0``, ``sqrt(-1)``) raises
    ``DomainError`` naming the offset."""
    if not isinstance(text, str):
        raise ParseError(f"expression must be a string, got {type(text).__name__}", position=0,
                         field="expression")
    p = _Parser(text)
    v = p.expr()
    tok = p.peek()
    if tok.kind != "end":
        raise p.error(tok, "expected an operator or end of input")
    return v
