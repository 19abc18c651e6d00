"""The command palette (ctrl+p): Textual's, dismissed once only."""

from __future__ import annotations

from typing import Any

from textual.await_complete import AwaitComplete
from textual.command import CommandPalette

__all__ = ["Palette"]


class Palette(CommandPalette):
    """Textual's command palette, dismissed once only. An escape and a pick that came
    together (typed fast, or sent in one packet by an SSH link) each dismissed it: the second
    found the map's screen alone on the stack, and the app ended in ScreenStackError, with
    the map's unsaved edits. (The pick's command still runs, as if it had come first.)"""

    def dismiss(self, result: Any = None) -> AwaitComplete:
        if self not in self.app.screen_stack:
            return AwaitComplete()
        return super().dismiss(result)
