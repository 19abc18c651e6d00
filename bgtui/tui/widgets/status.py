"""The status line: the run on the left, its elapsed time, and the cell under the cursor.

The elapsed time has its own place, so a long run text is cut before the clock is; the cursor
part is never cut (toasts are kept above the status line, see ``app.tcss``).
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.widgets import Static

from bgtui.core.model.grid import Grid, coordinate_text
from bgtui.printable import printable
from bgtui.tui.units import MAP_UNITS, Units


def cursor_text(grid: Grid, cell: tuple[int, int], units: Units = MAP_UNITS,
                short: bool = False) -> str:
    """``cell 18 (2,1) x 25 y 15 u``: the paper's cell number, col,row and the centre's x,y in
    the map's frame; ``short`` drops the cell number (a narrow terminal).

    Padded to the longest text on this map, so moving the cursor never changes the layout.
    """
    def text(col: int, row: int) -> str:
        x, y = grid.center(col, row)
        ox, oy = grid.origin
        at = grid.cell_size
        where = f"x {coordinate_text(x + ox, at)} y {coordinate_text(y + oy, at)} {units.length}"
        if short:
            return f"({col},{row}) {where}"
        return f"cell {grid.number(col, row)} ({col},{row}) {where}"

    longest = max(len(text(c, r)) for c in (0, grid.width - 1) for r in (0, grid.height - 1))
    return text(*cell).ljust(longest)


class StatusLine(Horizontal):
    DEFAULT_CSS = """
    StatusLine {
        height: 1;
        background: $panel;
        & > #run-status { width: 1fr; padding: 0 1; text-wrap: nowrap; text-overflow: ellipsis; }
        & > #run-clock { width: auto; padding: 0 1 0 0; color: $text; }
        & > #cursor-status { width: auto; padding: 0 1; color: $text-muted; }
    }
    """

    def compose(self) -> ComposeResult:
        yield Static("", id="run-status", markup=False)
        yield Static("", id="run-clock", markup=False)
        yield Static("", id="cursor-status", markup=False)

    _cursor = ""
    _clock = ""
    run_text = ""

    def set_run(self, text: str, clock: str | None = None) -> None:
        """The run's state; ``clock`` replaces the elapsed time ('' hides it, None keeps it)."""
        self.run_text = text
        # 1fr wide: new text never needs a new layout
        self.query_one("#run-status", Static).update(printable(text), layout=False)
        if clock is not None:
            self.set_clock(clock)

    def set_clock(self, text: str) -> None:
        if text != self._clock:
            relayout = len(text) != len(self._clock)
            self._clock = text
            self.query_one("#run-clock", Static).update(text, layout=relayout)

    @property
    def clock(self) -> str:
        return self._clock

    def set_cursor(self, text: str) -> None:
        # auto wide: lay out again only when the length changes
        if text != self._cursor:
            relayout = len(text) != len(self._cursor)
            self._cursor = text
            self.query_one("#cursor-status", Static).update(text, layout=relayout)
