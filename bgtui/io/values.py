"""Number syntax shared by the map readers: one definition of a whole number, a decimal number
and a finite value, so every format accepts and refuses the same spellings."""

from __future__ import annotations

import math
import re

__all__ = ["FLOAT", "INT", "WHOLE", "is_finite", "quoted"]

# ASCII digits only: Python's int() and float() also take "1_0" and other scripts' digits
INT = re.compile(r"[-+]?[0-9]{1,18}")
#: a whole number as a setting is typed (a seed goes to 2^63 - 1, 19 digits); ASCII digits:
#: int() also takes "1_0" and Arabic-Indic digits
WHOLE = re.compile(r"[-+]?[0-9]{1,100}")
FLOAT = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


def is_finite(value: object) -> bool:
    """True for an int or float (not a bool) that is a finite float."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def quoted(text: str, limit: int = 40) -> str:
    """``repr(text)`` for a message, cut after ``limit`` characters (``'77777…' (2000000
    characters)``): a pasted value quoted whole filled the panel and a toast with 2 MB."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}… ({len(text)} characters)"
