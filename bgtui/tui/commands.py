"""The command palette's entries (ctrl+p): every action of the main screen, by name.

Each entry calls the screen's action method itself (not through its key binding), so it works
whatever has the focus; the key is shown in the help text. Textual's own entries stay, but its
Quit, which would not ask about unsaved edits, is replaced by ours.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

from textual.app import SystemCommand

if TYPE_CHECKING:
    from bgtui.tui.screens.main import MainScreen

# action -> (title, help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("Run the planner", "plan with the settings panel's values"),
    "cancel": ("Stop the run", "cancel, keeping the best path so far"),
    "toggle": ("Toggle the cell", "free <-> occupied, under the cursor"),
    "set_start": ("Put the start here", "on the cursor's cell"),
    "set_goal": ("Put the goal here", "on the cursor's cell"),
    "undo": ("Undo", "the last edit"),
    "redo": ("Redo", "the last undone edit"),
    "clear": ("Clear every obstacle", "start and goal stay"),
    "new": ("New map", "an empty map of a chosen size"),
    "open": ("Open a map", ".map, .json or ROS .yaml"),
    "save": ("Save the map", ".json keeps start and goal; .map the walls"),
    "export": ("Export the path (JSON)", "bgtui.path/1"),
    "export_svg": ("Export SVG pictures", "the plan, convergence and curvature"),
    "overview": ("Overview / detail view", "the whole map, several cells a character"),
    "zoom_in": ("Zoom in", "more characters a cell"),
    "zoom_out": ("Zoom out", "fewer characters a cell, then the overview"),
    "hull": ("Show or hide the convex hull", "of the control points (the paper's Fig. 3)"),
    "marks": ("Show or hide the control points", "the o marks over the map"),
    "next_pane": ("Next side panel", "settings, result, plots"),
    "focus_settings": ("Go to the settings", "the first field of the settings panel"),
    "help": ("Help", "every key and glyph"),
    "quit": ("Quit bgtui", "asks first if there are unsaved edits"),
}


def keys_of(screen: "MainScreen") -> dict[str, str]:
    """action -> the key(s) bound to it on the main screen, as the footer shows them."""
    out: dict[str, str] = {}
    for binding in screen.BINDINGS:
        keys = [screen.app.get_key_display(binding.__class__(k, binding.action))
                for k in binding.key.split(",")]
        out[binding.action] = " or ".join(keys)
    out.setdefault("focus_settings", "tab")
    return out


def main_commands(screen: "MainScreen") -> Iterable[SystemCommand]:
    keys = keys_of(screen)
    for action, (title, help_text) in COMMANDS.items():
        key = keys.get(action)
        yield SystemCommand(title, f"{help_text}" + (f" (key: {key})" if key else ""),
                            getattr(screen, f"action_{action}"))
