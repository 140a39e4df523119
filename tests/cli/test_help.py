"""Every command's --help is plain text: the docstrings it is made from carry no reST markup to
the terminal."""

from __future__ import annotations

import argparse

import pytest

from roscert.cli import build_parser, plain_text


def _all_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    out = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                out += _all_parsers(sub)
    return out


def test_plain_text_strips_inline_markup() -> None:
    assert plain_text("``roscert demo`` and :func:`roscert.reals.approx` or :class:`~a.B`") == \
        "roscert demo and roscert.reals.approx or a.B"
    assert plain_text("a ` lone backtick and 2**3") == "a ` lone backtick and 2**3"


@pytest.mark.parametrize("parser", _all_parsers(build_parser()), ids=lambda p: p.prog)
def test_help_has_no_rest_markup(parser: argparse.ArgumentParser) -> None:
    text = parser.format_help()
    assert "``" not in text and ":func:" not in text and ":class:" not in text, text


def test_eval_help_states_the_polar_angle_at_the_origin() -> None:
    (eval_parser,) = [p for p in _all_parsers(build_parser()) if p.prog == "roscert eval"]
    assert "atan2(0, 0) = pi/2" in " ".join(eval_parser.format_help().split())
