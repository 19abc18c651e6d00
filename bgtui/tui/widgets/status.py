"""The status line: the run on the left, its elapsed time, and the cell under the cursor.

The elapsed time has its own place, so a long run text is cut before the clock is; the cursor
part is never cut (toasts are kept above the status line, see ``app.tcss``).
"""

from __future__ import annotations

import functools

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
    col, row = cell
    text = _where(grid.cell_size, grid.origin, col, row, units.length)
    text = f"({col},{row}) {text}"
    if not short:
        text = f"cell {grid.number(col, row)} {text}"
    return text.ljust(_longest(grid.width, grid.height, grid.cell_size, grid.origin,
                               units.length, short))


def _x(cell_size: float, origin: tuple[float, float], col: int) -> str:
    return coordinate_text((col + 0.5) * cell_size + origin[0], cell_size, origin)


def _y(cell_size: float, origin: tuple[float, float], row: int) -> str:
    return coordinate_text((row + 0.5) * cell_size + origin[1], cell_size, origin)


def _where(cell_size: float, origin: tuple[float, float], col: int, row: int,
           unit: str) -> str:
    # (col + 0.5) * size, as Grid.center has it, then the origin
    return f"x {_x(cell_size, origin, col)} y {_y(cell_size, origin, row)} {unit}"


@functools.lru_cache(maxsize=16)
def _longest(width: int, height: int, cell_size: float, origin: tuple[float, float],
             unit: str, short: bool) -> int:
    """The longest :func:`cursor_text` on a map of this size and frame: the longest of each
    part, as a middle cell can have a longer text than every corner (two minus signs:
    ``x -4.975 y -4.975`` on the TurtleBot3 map was longer than each corner's). A
    coordinate's text grows with its magnitude and its sign, so the longest of an axis is at
    one of its ends (over every column, a 16,000,000 x 1 map took 40 s to open)."""
    xs = max(len(_x(cell_size, origin, c)) for c in (0, width - 1))
    ys = max(len(_y(cell_size, origin, r)) for r in (0, height - 1))
    cols, rows = len(str(width - 1)), len(str(height - 1))
    number = len(str(width * height - 1))
    where = len("x  y  ") + xs + ys + len(unit)
    return where + len("(,) ") + cols + rows + (0 if short else len("cell  ") + number)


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
