"""The ``roscert`` command: thin argument parsing over the library.

Each command group lives in its own module ``roscert.cli._<name>`` exposing
``register(subparsers)``; the module adds its sub-parser and sets ``func`` to a function
``(args) -> int``. Heavy imports happen inside those functions so that ``roscert --help`` is fast.

Exit codes: 0 success, 1 a claim failed (e.g. a certificate check), 2 bad input (including a
file that cannot be read or written: an ``OSError`` is printed as one line naming the file).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import re
import sys
from collections.abc import Sequence

from roscert.errors import InputError, RoscertError

# Command modules, in the order `roscert --help` lists them.
_COMMAND_MODULES: tuple[str, ...] = ("roscert.cli._dds", "roscert.cli._eval", "roscert.cli._run",
                                     "roscert.cli._certify", "roscert.cli._trace",
                                     "roscert.cli._demo", "roscert.cli._params",
                                     "roscert.cli._check_cert")

# Which module registers each command: `roscert eval …` builds only its own sub-parser (building
# all of them is most of the start-up); a test checks this against what the modules register.
COMMANDS: dict[str, str] = {
    "dds": "roscert.cli._dds", "eval": "roscert.cli._eval", "run": "roscert.cli._run",
    "certify": "roscert.cli._certify", "simulate": "roscert.cli._certify",
    "check-trace": "roscert.cli._trace", "trace": "roscert.cli._trace",
    "demo": "roscert.cli._demo", "params": "roscert.cli._params",
    "check-cert": "roscert.cli._check_cert"}


def one_line(message: str) -> str:
    """``message`` with every non-printable character (newlines, carriage returns, form feeds,
    U+2028, lone surrogates, … as they can come in from arguments and files) escaped, so an error
    is one line on the terminal."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)


_LONG_DIGITS = re.compile(r"[0-9]{41,}")


def short_numbers(message: str) -> str:
    """``message`` with every run of more than 40 digits shown as its first 12 and its length
    (``123456789012…(4000 digits)``): an error echoing an input never prints a number that
    long."""
    return _LONG_DIGITS.sub(lambda m: f"{m.group()[:12]}…({len(m.group())} digits)", message)


_RST_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_RST_LITERAL = re.compile(r"``([^`]+)``")


def plain_text(doc: str) -> str:
    """A docstring as terminal text: reST inline markup (````x````, ``:func:`x```) shown as plain
    ``x`` (command descriptions are the modules' docstrings)."""
    return _RST_LITERAL.sub(r"\1", _RST_ROLE.sub(r"\1", doc))


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one line and exit code 2 (its default too)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"roscert: error: {one_line(message)}\n")
        raise SystemExit(2)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``roscert`` parser: every command, or only the module registering ``command`` (the
    rest of the command line is then parsed exactly as by the full parser)."""
    parser = _Parser(prog="roscert", description="Certified robot programs (ROSCoq in Python).")
    from roscert import __version__

    parser.add_argument("--version", action="version", version=f"roscert {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    modules = (COMMANDS[command],) if command in COMMANDS else _COMMAND_MODULES
    for name in modules:
        importlib.import_module(name).register(sub)
    _plain_help(parser)
    return parser


def _plain_help(parser: argparse.ArgumentParser) -> None:
    """Every description and option help of ``parser`` and its sub-parsers in plain text."""
    if parser.description:
        parser.description = plain_text(parser.description)
    for action in parser._actions:
        if isinstance(action.help, str):
            action.help = plain_text(action.help)
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                if isinstance(choice.help, str):
                    choice.help = plain_text(choice.help)
            for sub in set(action.choices.values()):
                _plain_help(sub)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's flush at exit does not fail again."""
    import os

    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(words[0] if words else None)
    args = parser.parse_args(words)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except InputError as exc:
        sys.stderr.write(f"roscert: error: {short_numbers(one_line(str(exc)))}\n")
        return 2
    except RoscertError as exc:
        sys.stderr.write(f"roscert: {type(exc).__name__}: {short_numbers(one_line(str(exc)))}\n")
        return 1
    except BrokenPipeError:  # `roscert … | head`: the reader left; nothing more to say
        _quiet_stdout()
        return 0
    except OSError as exc:  # a path the checks could not foresee (disk full, a file vanishing)
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"roscert: error: {one_line(where + str(exc.strerror or exc))}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("roscert: interrupted\n")
        return 130
