"""An Input that shows what it holds: a control character is drawn as ``\ufffd``.

Textual's Input draws its value as it is, so a path with an escape in it (a file's name, or
pasted text) was sent to the terminal, which obeyed it. The value itself is kept whole (a file
name must stay exact); only what is drawn changes, one character for one, so the cursor stays
where it is.

Keys typed fast keep their order. Textual 8.2.8's Input inserts a character as soon as the key
reaches it, but a key bound to something (backspace, an arrow, tab to the next field, escape
back to the map) goes on up to the app and runs when the app gets to it. Keys that came
together (typed fast, or sent in one packet by an SSH link) ran out of order: 9, backspace,
0.9 gave "90." (Textual's issue 6605), and "7 tab 45" put 745 in one field. Here a character
goes up to the app too, and the app types it into the field that has the focus when its turn
comes (:meth:`bgtui.tui.app.BgtuiApp._on_key`): every key is then taken in the order it
came, by whatever has the focus by then. (Running the bound keys in the field instead, as
Textual's proposed fix does, keeps them in order with the characters but not with the keys
that move the focus: "ctrl+u 8 enter" after a tab acted on the field the tab had left.)
"""

from __future__ import annotations

from rich.text import Text
from textual import events
from textual.widgets import Input

from bgtui.printable import masked


class SafeInput(Input):
    @property
    def _value(self) -> Text:
        # (Textual 8.2.8's own, on the value masked first: Rich's Text drops \r, \b, \a,
        # \v and \f before a highlighter could see them, and the cursor then stood off)
        if self.password:
            return super()._value
        text = Text(masked(self.value), no_wrap=True, overflow="ignore", end="")
        return self.highlighter(text) if self.highlighter is not None else text

    def _on_key(self, event: events.Key) -> None:
        if event.is_printable:
            event.prevent_default()   # (not typed here and now: the app types it in its turn)

    _typed_before_focus = False

    def _on_focus(self, event: events.Focus) -> None:
        # (Input's own runs after this one: a field that selects its value when it takes the
        # focus must not select what was typed into it already, see type_character)
        if self._typed_before_focus:
            self._typed_before_focus = False
            event.from_app_focus = True   # (which is what makes Input's own leave the selection)

    def type_character(self, character: str) -> None:
        """What Textual's Input does with a printable key: over the selection, or at the
        cursor. A key typed right behind the tab that brought the focus here can come before
        this field has heard of it: it then selects its value first, as it would have on
        taking the focus (the new-map dialog's "3 2 tab 8" gave a height of 168, not 8)."""
        self._restart_blink()
        if not self.has_focus and not self._typed_before_focus:
            self._typed_before_focus = True
            if self.select_on_focus:
                self.select_all()
        selection = self.selection
        if selection.is_empty:
            self.insert_text_at_cursor(character)
        else:
            self.replace(character, *selection)
