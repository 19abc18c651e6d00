"""The status line: the run on the left, the cell under the cursor on the right."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.widgets import Static

from bgtui.core.model.grid import Grid


def cursor_text(grid: Grid, cell: tuple[int, int]) -> str:
    """``cell 18 (2,1) x 25 y 15``: the paper's cell number, col,row and the centre's x,y.

    Padded to the longest text on this map, so moving the cursor never changes the layout.
    """
    def text(col: int, row: int) -> str:
        x, y = grid.center(col, row)
        ox, oy = grid.origin
        return f"cell {grid.number(col, row)} ({col},{row}) x {x + ox:g} y {y + oy:g}"

    longest = max(len(text(c, r)) for c in (0, grid.width - 1) for r in (0, grid.height - 1))
    return text(*cell).ljust(longest + 2)


class StatusLine(Horizontal):
    DEFAULT_CSS = """
    StatusLine {
        height: 1;
        background: $panel;
        & > #run-status { width: 1fr; padding: 0 1; }
        & > #cursor-status { width: auto; padding: 0 1; color: $text-muted; }
    }
    """

    def compose(self) -> ComposeResult:
        yield Static("", id="run-status", markup=False)
        yield Static("", id="cursor-status", markup=False)

    _cursor = ""

    def set_run(self, text: str) -> None:
        # 1fr wide: new text never needs a new layout
        self.query_one("#run-status", Static).update(text, layout=False)

    def set_cursor(self, text: str) -> None:
        # auto wide: lay out again only when the length changes
        if text != self._cursor:
            relayout = len(text) != len(self._cursor)
            self._cursor = text
            self.query_one("#cursor-status", Static).update(text, layout=relayout)
