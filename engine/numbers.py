"""The one grammar for numbers typed by a user or read from a text file.

Python's `int()` and `float()` also accept `1_024`, fullwidth `２０４８`, Arabic-Indic
`١٠٢٤` and surrounding whitespace; a number here is an optional sign and ASCII digits
(`parse_int`), with one optional decimal point and exponent for `parse_float`. Every CLI
argument, `--set` value, config string and recording line goes through these two, so
one spelling means the same everywhere.
"""

from __future__ import annotations

import re

__all__ = ["parse_int", "parse_float"]

_INT = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)
MAX_DIGITS = 4300  # Python's own limit for int(str); longer text is refused, not parsed slowly


def parse_int(text: str) -> int:
    """`text` as an int: an optional sign and ASCII digits only; ValueError otherwise."""
    if len(text) > MAX_DIGITS or not _INT.fullmatch(text):
        raise ValueError(f"expected an integer, got {text[:40]!r}")
    return int(text, 10)


def parse_float(text: str, *, nonfinite: bool = False) -> float:
    """`text` as a float: sign, ASCII digits, one '.', an exponent; ValueError otherwise.

    `inf` and `nan` are accepted only with `nonfinite=True`, for callers that refuse or
    handle them with their own message.
    """
    if len(text) <= MAX_DIGITS and (_FLOAT.fullmatch(text)
                                    or (nonfinite and _NONFINITE.fullmatch(text))):
        return float(text)
    raise ValueError(f"expected a number, got {text[:40]!r}")
