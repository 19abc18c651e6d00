"""An Input that shows what it holds: a control character is drawn as ``\ufffd``.

Textual's Input draws its value as it is, so a path with an escape in it (a file's name, or
pasted text) was sent to the terminal, which obeyed it. The value itself is kept whole (a file
name must stay exact); only what is drawn changes, one character for one, so the cursor stays
where it is.
"""

from __future__ import annotations

from typing import Any

from rich.highlighter import Highlighter
from rich.text import Text
from textual.widgets import Input

from bgtui.printable import masked


class _Masked(Highlighter):
    def __call__(self, text: str | Text) -> Text:
        shown = Text(text) if isinstance(text, str) else text.copy()
        shown.plain = masked(shown.plain)
        return shown

    def highlight(self, text: Text) -> None:   # (what __call__ does is all of it)
        return None


_MASKED = _Masked()


class SafeInput(Input):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("highlighter", _MASKED)
        super().__init__(*args, **kwargs)
