"""The public face of roscert's input checks and file helpers, for robot examples and tools
built on the public API (design §2: ``robots/<name>/`` reach into no private module).

* :func:`exact_rational` — an ``int``/``Fraction`` argument (never a float or a bool) as a
  ``Fraction``, else the named error with the field; :func:`parse_rational` — ``"p/q"`` or a
  decimal string (bounded exponent) as a ``Fraction``;
* :func:`read_input_text` / :func:`read_input_bytes` — a user's file, every way it can fail to be
  read as one :class:`~roscert.errors.InputError` naming the option; :func:`parse_toml` — TOML
  text with roscert's bounds (nesting, size), errors naming the file;
* :func:`output_dir`, :func:`atomic_write_bytes`, :func:`atomic_write_text` — check where output
  goes before the work, and write it so that a reader sees the old file or the whole new one.
"""

from roscert._checks import exact_rational, parse_rational
from roscert._io import (
    atomic_write_bytes,
    atomic_write_text,
    output_dir,
    parse_toml,
    read_input_bytes,
    read_input_text,
)

__all__ = ["atomic_write_bytes", "atomic_write_text", "exact_rational", "output_dir",
           "parse_rational", "parse_toml", "read_input_bytes", "read_input_text"]
