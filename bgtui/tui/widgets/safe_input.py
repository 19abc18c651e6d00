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
(and a paste) goes up to the app too, and the app types it into the field that has the focus
when its turn comes (:meth:`bgtui.tui.app.BgtuiApp._on_key`): every key is then taken in the
order it came, by whatever has the focus by then. (Running the bound keys in the field instead, as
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

    # Taking the focus selects the value (select_on_focus), but Textual does it when the field
    # hears of its focus, from a Focus message in the field's own queue; the keys behind the tab
    # that moved the focus can run first, as the app takes them. So the selection is made at
    # the first key after the focus came, if the Focus message has not come by then, and that
    # message then leaves the selection alone. (Made at the first character instead, an arrow
    # before it was undone: "tab right 5" gave 5, not 165; and a field the focus left and came
    # back to, whose Blur was still on its way, took "5 6" behind its old value.)
    _unheard = 0           # focus-ins whose Focus message has not come yet
    _selected_early = False  # the latest one's selection is made already

    def on_mount(self) -> None:
        self.watch(self.screen, "focused", self._focus_moved, init=False)

    def _focus_moved(self, focused: object) -> None:
        if focused is self:      # (as the app moves the focus: Screen.set_focus)
            self._unheard += 1
            self._selected_early = False

    def before_key(self) -> None:
        """A key is about to act on this field, which has the focus: make the selection its
        taking the focus makes, if the field has not heard of it yet."""
        if self._unheard and not self._selected_early:
            self._selected_early = True
            if self.select_on_focus:
                self.select_all()

    def _on_focus(self, event: events.Focus) -> None:
        # (Input's own runs after this one, and selects the value unless from_app_focus)
        self._unheard = max(0, self._unheard - 1)
        if self._unheard or self._selected_early:
            # an older focus-in's message (the focus came back since), or one whose selection
            # is made already: Input's own must not select what has been typed since
            event.from_app_focus = True
        if not self._unheard:
            self._selected_early = False

    def _on_paste(self, event: events.Paste) -> None:
        event.prevent_default()   # (pasted by the app in its turn, as a character is typed)

    def type_character(self, character: str) -> None:
        """What Textual's Input does with a printable key: over the selection, or at the
        cursor."""
        self._restart_blink()
        self._put(character)

    def paste_text(self, text: str) -> None:
        """What Textual's Input does with a paste: its first line, as if typed."""
        if text:
            self._put(text.splitlines()[0])

    def _put(self, text: str) -> None:
        selection = self.selection
        if selection.is_empty:
            self.insert_text_at_cursor(text)
        else:
            self.replace(text, *selection)
