"""The one number syntax of user input: ASCII only (flags, ranges, lists, ``--env``).

Python's ``float()`` also takes ``５``, ``٣``, ``1_000`` and surrounding
Unicode spaces; those are not numbers here. Light (no numpy): the CLI's
parsers and the library's text parsers both use it.
"""

from __future__ import annotations

import re

__all__ = ["NUMBER_RE", "INTEGER_RE", "NUMBER_PATTERN", "parse_float", "parse_int"]

#: A finite decimal number, ASCII: ``[-+]digits[.digits][e[-+]digits]`` (``.5``, ``5.`` too).
NUMBER_PATTERN = r"[-+]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)"

#: A number on the command line: ASCII only, ``[-+]digits[.digits][e[-+]digits]``
#: (``.5`` and ``5.`` too), or a name of inf/nan (refused as non-finite where a
#: finite number is due). Python's float() also takes ``５``, ``٣``, ``1_000``
#: and surrounding Unicode spaces: those are not numbers here.
NUMBER_RE = re.compile(rf"{NUMBER_PATTERN}|[-+]?(?:inf|infinity|nan)", re.IGNORECASE)
#: An integer on the command line: ASCII digits with an optional sign.
INTEGER_RE = re.compile(r"[-+]?[0-9]+")


def parse_float(text: str) -> float:
    """``float(text)`` for the ASCII forms of :data:`NUMBER_RE` only; else ValueError.

    The one number syntax of the command line (flags, ``START:STOP[:N]``
    ranges, ``KEY=VALUE`` lists).
    """
    if not isinstance(text, str) or NUMBER_RE.fullmatch(text) is None:
        raise ValueError(f"not a number: {text!r}")
    return float(text)


def parse_int(text: str) -> int:
    """``int(text)`` for ASCII digits with an optional sign only; else ValueError."""
    if not isinstance(text, str) or INTEGER_RE.fullmatch(text) is None:
        raise ValueError(f"not an integer: {text!r}")
    return int(text)
