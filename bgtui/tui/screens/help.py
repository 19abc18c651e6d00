"""The help screen: how to close it first, then every key, the glyphs and the words used."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from bgtui.tui.widgets.footer import RankedFooter

CLOSE_HINT = "escape, q or ? closes this help; arrows, pgup/pgdn, home/end scroll it"

KEYS: tuple[tuple[str, str], ...] = (
    ("arrows", "move the cursor (shift: 8 cells; pgup/pgdn: a page; home/end: row ends); "
               "in the overview a step is one character's block of cells"),
    ("space", "toggle the cell under the cursor (free/occupied)"),
    ("mouse", "click toggles a cell; drag paints (from a free cell) or erases; in the "
              "overview a click moves the cursor there"),
    ("s / g", "put the start / the goal on the cursor's cell"),
    ("u", "undo"),
    ("U, ctrl+r", "redo"),
    ("c", "clear every obstacle"),
    ("n", "new empty map (asks the size)"),
    ("o", "open a map: a file browser, or type a path (right arrow completes it)"),
    ("w", "save the map (.json keeps start and goal; .map the walls only)"),
    ("r", "run the planner (a new run cancels the running one)"),
    ("escape", "cancel the run (the best path so far is kept); in a setting: back to the map"),
    ("e", "export the result as bgtui.path/1 JSON"),
    ("v", "export SVGs: map + path + hull, convergence, curvature"),
    ("z", "overview (the whole map, several cells a character) / back to the detail view"),
    ("+ or = / -", "zoom in / out (the detail view zooms to fit until you do)"),
    ("h", "show/hide the control points' convex hull"),
    ("p", "show/hide the control points"),
    ("t", "next side panel: settings, result, plots (below 120x34)"),
    ("tab", "from the map to the settings; next setting; then the result, when it scrolls "
            "(below 120x34: shift+tab from the map, with the result in front)"),
    ("ctrl+p", "command palette: every action by name, and the themes (light ones too)"),
    ("?", "this help"),
    ("q, ctrl+q", "quit (asks first if there are unsaved edits)"),
)

GLYPHS: tuple[tuple[str, str], ...] = (
    ("· ", "free cell"),
    ("██", "occupied cell"),
    ("S  G", "start, goal"),
    ("S→ G↖", "their headings, to the nearest eighth (the settings' start hdg and goal hdg)"),
    ("[·", "the cursor (in reverse video), before the cell's glyph"),
    ("⠉⠒", "the planned curve (braille dots: 4 x 4 per cell at zoom 1); in reverse video "
           "where it crosses an occupied cell"),
    ("o", "a control point (p hides them); h adds their convex hull (dashed)"),
    ("⣿⡇", "overview: a dot is a block of m x m cells holding a wall's worth (m) of "
           "occupied cells; the curve is in reverse video (underlined over a wall)"),
)

WORDS: tuple[tuple[str, str], ...] = (
    ("u, 1/u", "map units (a MovingAI or JSON map; the paper's cells are 10 u) and their "
               "inverse, for curvature; a ROS map is in metres: m, 1/m"),
    ("samples", "while the GA runs, its best curve is checked at sampled points: 'in walls' "
                "(paper GA) or 'over a limit' (bgtui: clearance or curvature). The best so "
                "far is the shortest curve whose samples are clear, once there is one, so its "
                "length can rise when the first clear one appears; bgtui counts samples a hair "
                "over (a summed squared excess of 1e-4 or less) as clear, so its best may "
                "show a few over a limit"),
    ("verdict", "the exact certifiers' word on the final curve: collision and curvature "
                "separately; FEASIBLE needs both"),
)


def _table(rows: tuple[tuple[str, str], ...], key_style: str) -> Table:
    table = Table.grid(padding=(0, 2))
    table.add_column(style=key_style, no_wrap=True)
    table.add_column()
    for key, what in rows:
        table.add_row(key, what)
    return table


class HelpScreen(ModalScreen[None]):
    BINDINGS = [Binding("escape,q,question_mark,f1", "close", "Close")]

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help-body"):
            yield Static(Text.assemble(("bgtui help", "bold"), "  ", (CLOSE_HINT, "italic")),
                         id="help-title")
            yield Static(_table(KEYS, "bold"))
            yield Static(Text("\nOn the map", style="bold"))
            yield Static(_table(GLYPHS, "bold"))
            yield Static(Text("\nWords", style="bold"))
            yield Static(_table(WORDS, "bold"))
        yield RankedFooter(compact=True)

    def on_mount(self) -> None:
        # (so held arrows and pgdn scroll it; none is there when the app quit as this opened,
        # a "q" and a "?" typed together: the query failed, and the app ended in a traceback)
        for body in self.query("#help-body"):
            body.focus()

    def action_close(self) -> None:
        self.dismiss(None)
