"""The help screen: every key, and what the map glyphs mean."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

KEYS: tuple[tuple[str, str], ...] = (
    ("arrows", "move the cursor (shift: 8 cells; pgup/pgdn: a page; home/end: row ends)"),
    ("space", "toggle the cell under the cursor (free/occupied)"),
    ("mouse", "click toggles a cell; drag paints (from a free cell) or erases"),
    ("s / g", "put the start / the goal on the cursor's cell"),
    ("u", "undo"),
    ("U, ctrl+r", "redo"),
    ("c", "clear every obstacle"),
    ("n", "new empty map (asks the size)"),
    ("o / w", "open a map / save it (.json keeps start and goal; .map)"),
    ("r", "run the planner (a new run cancels the running one)"),
    ("escape", "cancel the run (the best path so far is kept), stop waiting for a map being "
               "opened, or back to the map"),
    ("e", "export the result as bgtui.path/1 JSON"),
    ("v", "export SVGs: map + path + hull, convergence, curvature"),
    ("h", "show/hide the control points' convex hull"),
    ("t", "next side panel: settings, result, plots (small terminals)"),
    ("tab", "move between the map and the settings"),
    ("?", "this help"),
    ("q, ctrl+q", "quit (asks first if there are unsaved edits)"),
)

GLYPHS: tuple[tuple[str, str], ...] = (
    ("· ", "free cell"),
    ("██", "occupied cell"),
    ("S  G", "start, goal"),
    ("[·", "the cursor (in reverse video), before the cell's glyph"),
    ("⠉⠒", "the planned curve (braille dots: 4 x 4 per cell)"),
    ("o", "a control point; h adds their convex hull (dashed)"),
)


class HelpScreen(ModalScreen[None]):
    BINDINGS = [Binding("escape,q,question_mark,f1", "close", "Close")]

    def compose(self) -> ComposeResult:
        keys = Table.grid(padding=(0, 2))
        keys.add_column(style="bold #ffb300", no_wrap=True)
        keys.add_column()
        for key, what in KEYS:
            keys.add_row(key, what)
        glyphs = Table.grid(padding=(0, 2))
        glyphs.add_column(style="bold", no_wrap=True)
        glyphs.add_column()
        for glyph, what in GLYPHS:
            glyphs.add_row(glyph, what)
        with VerticalScroll(id="help-body"):
            yield Static(Text("bgtui keys", style="bold"), classes="help-title")
            yield Static(keys)
            yield Static(Text("\nOn the map", style="bold"))
            yield Static(glyphs)
            yield Static(Text("\nescape or ? closes this screen", style="italic"))

    def action_close(self) -> None:
        self.dismiss(None)
