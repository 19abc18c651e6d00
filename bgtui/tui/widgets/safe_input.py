"""An Input that shows what it holds: a control character is drawn as ``\ufffd``.

Textual's Input draws its value as it is, so a path with an escape in it (a file's name, or
pasted text) was sent to the terminal, which obeyed it. The value itself is kept whole (a file
name must stay exact); only what is drawn changes, one character for one, so the cursor stays
where it is.

The Input's own keys (backspace, delete, the arrows, home and end, ctrl+k...) keep their place
among the characters typed with them. Textual 8.2.8's Input inserts a character at once but
lets a key it binds bubble up to the app, which runs the binding later: keys that came
together (typed fast, or sent in one packet by an SSH link) ran out of order, and 9,
backspace, 0.9 gave "90." (Textual's issue 6605). Here the Input runs its own bindings as it
takes the key, as Textual's proposed fix does. Keys bound further up (tab to the next field,
escape and enter back to the map) still bubble up and run when the app gets round to them, as
in Textual: characters typed right behind one of them, in the same burst, can still land in
the field it leaves. (Running those too as the Input takes them reorders other keys instead:
a review found a dropdown that looped, and a dialog that closed before it had opened.)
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

    async def _on_key(self, event: events.Key) -> None:
        # (Textual calls Input's own _on_key after this one, unless this one prevents it)
        if event.is_printable:
            return
        for binding in self._bindings.key_to_bindings.get(event.key, ()):
            if not binding.priority and await self.app.run_action(binding.action, self):
                event.stop()
                event.prevent_default()
                return
