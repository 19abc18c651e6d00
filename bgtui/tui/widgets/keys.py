"""Keys typed fast are handled in the order they were typed (a mixin of the map and the fields).

Textual 8.2.8 sends each key to the widget that has the focus when the key comes, and runs a
key's binding only once the key has bubbled back up to the app. Keys that come together (a
fast typist, or keystrokes an SSH link sent in one packet) then ran out of order:
- in a field, a character went in at once and a backspace or arrow before it ran later: 9,
  backspace, 0.9 gave "90." (Textual's issue 6605);
- the keys after a tab still went to the widget the tab was leaving: "2 tab 45" put 245 in
  the first field, and twelve tabs from the map reached only the first setting.

Here a bound key runs as the widget takes it, and a key that was on its way to the widget when
a key ahead of it moved the focus goes where the focus is now.
"""

from __future__ import annotations

from textual import events


class KeysInOrder:
    #: printable keys are text (a field), not bindings
    takes_text = False

    async def _on_key(self, event: events.Key) -> None:
        screen = self.screen
        if screen.focused is not self:
            # sent here while this widget had the focus, before a key ahead of it moved it on
            event.stop()
            event.prevent_default()
            if screen.focused is not None:
                screen.focused._forward_event(events.Key(event.key, event.character))
            return
        if not (self.takes_text and event.is_printable):
            # what the app does with a bound key that bubbles up to it, done here, in line
            if await self.app._check_bindings(event.key):
                event.stop()
                event.prevent_default()
                return
        await super()._on_key(event)
