"""An Input that shows what it holds: a control character is drawn as ``\ufffd``.

Textual's Input draws its value as it is, so a path with an escape in it (a file's name, or
pasted text) was sent to the terminal, which obeyed it. The value itself is kept whole (a file
name must stay exact); only what is drawn changes, one character for one, so the cursor stays
where it is. Keys typed fast stay in the order they were typed (:mod:`bgtui.tui.widgets.keys`).
"""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Input

from bgtui.printable import masked
from bgtui.tui.widgets.keys import KeysInOrder


class SafeInput(KeysInOrder, Input):
    takes_text = True

    @property
    def _value(self) -> Text:
        # (Textual 8.2.8's own, on the value masked first: Rich's Text drops \r, \b, \a,
        # \v and \f before a highlighter could see them, and the cursor then stood off)
        if self.password:
            return super()._value
        text = Text(masked(self.value), no_wrap=True, overflow="ignore", end="")
        return self.highlighter(text) if self.highlighter is not None else text
