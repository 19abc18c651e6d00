"""Text that is safe to put on a terminal: what a file name holds, shown, never obeyed.

A file name may hold any character but ``/`` and NUL. Printed as it is, an escape
(``\\x1b[2J`` clears the screen, an OSC sequence sets the window title or the clipboard), a
carriage return or a backspace is obeyed by the terminal, a newline splits a one-line error
in two, and a bidirectional override shows the name reversed. Every front end passes the
text it shows through :func:`printable` where a name can be in it: those characters come
out as their Python escapes (``\\x1b``, ``\\n``, ``\\u202e``), which say what is there.

A leaf module: it imports nothing of bgtui's, so the CLI, the batch driver, serve and the
app all use it.
"""

from __future__ import annotations

import re

__all__ = ["masked", "printable"]

#: besides the C0 controls: DEL, the C1 controls, the bidirectional marks, embeddings,
#: overrides and isolates, and lone surrogates (the bytes of a name that is not UTF-8)
_MARKS = "\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069\ud800-\udfff"
_UNSAFE = re.compile(f"[\x00-\x1f{_MARKS}]")
_UNSAFE_BUT_NEWLINE = re.compile(f"[\x00-\x09\x0b-\x1f{_MARKS}]")
_SHORT = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(match: re.Match[str]) -> str:
    ch = match.group()
    code = ord(ch)
    return _SHORT.get(ch) or (f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")


def printable(text: str, *, lines: bool = False) -> str:
    """``text`` with every control character, and every mark that reorders text, written as
    its escape. ``lines``: newlines are kept (a message of several lines that bgtui made);
    otherwise they are escaped too, so a one-line message stays one line."""
    return (_UNSAFE_BUT_NEWLINE if lines else _UNSAFE).sub(_escape, text)


def masked(text: str) -> str:
    """``text`` with each character :func:`printable` would escape replaced by ``\\ufffd``:
    as long as ``text`` (for a field whose cursor counts characters)."""
    return _UNSAFE.sub("\ufffd", text)
