"""A footer that keeps what matters when the terminal is narrow.

Textual's Footer shows the active bindings in order and cuts the ones that do not fit, so at
60 columns ``? Help`` and ``q Quit`` were the first to go. This one ranks them: the keys whose
actions are listed in :data:`KEEP` stay, in that order of importance, and the others are dropped
from the end until the rest fits (the command palette, ctrl+p, lists every action anyway).
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Footer
from textual.widgets._footer import FooterKey

# actions in order of importance (the first ones are kept longest)
KEEP = ("help", "quit", "leave", "close", "run", "cancel", "set_start", "set_goal", "toggle",
        "undo", "app.focus_next", "overview", "save", "open", "choose('save')",
        "choose('discard')", "choose('cancel')")


class RankedFooter(Footer):
    def compose(self) -> ComposeResult:
        if not self._bindings_ready:
            return
        active = self.screen.active_bindings
        shown = []
        seen: set[str] = set()
        for _, binding, enabled, tooltip in active.values():
            if binding.show and binding.action not in seen:
                seen.add(binding.action)
                shown.append((binding, enabled, tooltip))
        palette = None
        if self.show_command_palette and self.app.ENABLE_COMMAND_PALETTE:
            palette = active.get(self.app.COMMAND_PALETTE_BINDING)
        room = self.size.width or self.app.size.width

        def width(binding) -> int:  # compact: "key description" and a margin of one
            return len(self.app.get_key_display(binding)) + 1 + len(binding.description) + 1

        if palette is not None:
            room -= width(palette.binding) + 1
        rank = {action: i for i, action in enumerate(KEEP)}
        order = sorted(range(len(shown)),
                       key=lambda i: (rank.get(shown[i][0].action, len(KEEP)), i))
        total, kept = 0, set()
        for i in order:
            w = width(shown[i][0])
            if total + w <= room:
                kept.add(i)
                total += w
        for i, (binding, enabled, tooltip) in enumerate(shown):
            if i in kept:
                yield FooterKey(binding.key, self.app.get_key_display(binding),
                                binding.description, binding.action, disabled=not enabled,
                                tooltip=tooltip).data_bind(compact=Footer.compact)
        if palette is not None:
            _, binding, enabled, tooltip = palette
            yield FooterKey(binding.key, self.app.get_key_display(binding),
                            binding.description, binding.action, classes="-command-palette",
                            disabled=not enabled, tooltip=tooltip or binding.description)

    def on_resize(self) -> None:
        if self._bindings_ready:
            self.call_after_refresh(self.recompose)
